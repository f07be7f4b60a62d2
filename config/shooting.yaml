# The kick's spread the shot chooser assumes (turtle_kick/app/shooting.py) when too few shots
# have been observed for their residuals to say it. Each entry: value, unit, inclusive range,
# source. The planner re-solves the duty cycle for the lever angle and capacitor voltage measured
# just before the fire, so the spread that is left is what moves after that measurement and what
# the map does not know.
spread:
  lever_angle_sd: {value: 0.005, unit: rad, range: [0.0, 0.2], source: "assumed: the planner's settle tolerance (PlannerSettings.settle_tolerance, 0.005 rad): the lever may still move this much after the reading the duty cycle is solved for"}
  capacitor_voltage_sd: {value: 2.0, unit: V, range: [0.0, 100.0], source: "assumed: 0.5 % of the nominal 400 V; the reading the plan uses is snapped to 0.5 V and the bank sags while the coil fires"}
  launch_velocity_sd: {value: 0.2, unit: m/s, range: [0.0, 2.0], source: "measured in simulation: per component of the launch velocity, what an uncalibrated map does not know; the shipped map misses the example truth robot's launch velocity (config/robot_truth_example.yaml: a coil 5 % weaker, the lever 1.5 degrees off, a softer ball, the handler's side push) by 0.19, 0.06 and 0.22 m/s rms in vx, vy, vz (60 shots at the goal centre of the match demo's seed-0 scenarios). A robot whose map is calibrated (turtle-kick calibrate) or that learns should set its own, and its observed shots' residuals replace it after minimum_shots; 0.05 (5x the online correction's noise floor) was the value before, for a calibrated map"}
  minimum_shots: {value: 10, unit: "1", range: [2, 1000], source: "assumed: observed shots needed before their residuals' covariance replaces the three entries above"}
