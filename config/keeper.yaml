# The opponents as vertical cylinders: the keeper with a reach model, the field
# players as plain obstacles. Each entry: value, unit, inclusive range, source. "MSL rules" is the
# RoboCup Middle Size Robot League Rules and Regulations (MSL Technical Committee; version 19.1 of
# 2017-12-31 for 2018 located by a search, its text was not readable here; the footprint and
# height are the project's requirements' quote of the current rules). A 52 x 52 cm square footprint is drawn as
# the cylinder around it (radius = half the diagonal, 0.368 m: conservative for the shooter) or
# inside it (0.26 m); the keeper's reach volume is the cylinder of its footprint grown by the
# frame it may raise.
keeper:
  body_radius: {value: 0.26, unit: m, range: [0.05, 1.0], source: "MSL rules, law 4 (robot footprint at most 52 x 52 cm), as quoted in the project's requirements: half the side, the inscribed cylinder"}
  body_height: {value: 0.8, unit: m, range: [0.1, 2.0], source: "MSL rules, law 4 (robot height at most 80 cm), as quoted in the project's requirements"}
  frame_extension: {value: 0.1, unit: m, range: [0.0, 1.0], source: "assumed (a goalkeeper that raises or extends a frame beyond its footprint for a save; the rules' exact allowance was not found: 10 cm sideways and up)"}
  reaction_time: {value: 0.22, unit: s, range: [0.0, 2.0], source: "assumed: the TIGERs (SSL) reach model's dead times, 0.12 s + 0.1 s, as the project's requirements name them"}
  top_speed: {value: 1.5, unit: m/s, range: [0.0, 10.0], source: "assumed: the TIGERs (SSL) reach model's maximum reaction speed 1.5 m/s, as the project's requirements name it"}
  acceleration: {value: 3.0, unit: m/s^2, range: [0.1, 50.0], source: "assumed (an MSL omni-wheel robot of ~35 kg; 3 m/s^2 is top speed after 0.5 s)"}
field_player:
  body_radius: {value: 0.26, unit: m, range: [0.05, 1.0], source: "MSL rules, law 4 (robot footprint at most 52 x 52 cm), as quoted in the project's requirements: half the side"}
  body_height: {value: 0.8, unit: m, range: [0.1, 2.0], source: "MSL rules, law 4 (robot height at most 80 cm), as quoted in the project's requirements"}
