# The field's goal, in the frame of the goal: the goal line's plane x_g = 0 faces the
# field along -x_g, the mouth's centre on the floor is the origin. Each entry: value, unit,
# inclusive range, source. "MSL rules" is the RoboCup Middle Size Robot League Rules and
# Regulations (MSL Technical Committee; version 19.1 for 2018, of December 2017, located by a
# search, its text was not readable here): the numbers below are the ones the project's
# requirements quote from the current rules, not checked line by line against that text, so
# they say "as quoted".
# The ball's radius comes from the ball file (config/ball.yaml), not from here.
goal:
  inner_width: {value: 2.0, unit: m, range: [0.5, 10.0], source: "MSL rules, law 1 (the field of play, goals: 2.0 m between the inner faces of the posts), as quoted in the project's requirements"}
  inner_height: {value: 1.0, unit: m, range: [0.3, 5.0], source: "MSL rules, law 1 (goals: 1.0 m from the floor to the lower edge of the bar), as quoted in the project's requirements"}
  post_thickness: {value: 0.125, unit: m, range: [0.0, 0.5], source: "MSL rules, law 1 (goals: posts and bar 0.125 m thick), as quoted in the project's requirements"}
  depth: {value: 0.6, unit: m, range: [0.0, 3.0], source: "MSL rules, law 1 (goals: 0.6 m deep), as quoted in the project's requirements"}
