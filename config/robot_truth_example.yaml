# A robot as it really is: config/robot.yaml (the planner's model) with the errors real robots
# have and the paper could not measure (Table I missed by up to 60 cm). kicker_sim takes it as its
# truth (parameter robot_file: robot_truth_example.yaml) while kick_planner keeps robot.yaml, so
# the planner meets a world that differs from its model, as on a field. Every changed entry says
# "truth example:" in its source, with the size of the change and why it is plausible; all other
# entries are those of robot.yaml.

handler:
  hinge: {value: [0.106, 0.12, 0.25], unit: m, range: [-1.0, 1.0], source: "assumed (left lever hinge x, y, z; right one mirrored; puts a centred retracted ball 0.30 m ahead of the robot centre)"}
  yaw: {value: 0.5235987755982988, unit: rad, range: [0.0, 1.5708], source: "paper section III-A (levers at 30 degrees to the forward axis)"}
  arm_length: {value: 0.15, unit: m, range: [0.02, 0.5], source: "assumed (hinge to wheel centre)"}
  wheel_radius: {value: 0.04, unit: m, range: [0.005, 0.2], source: "assumed (rubber handler wheel)"}
  angle_range: {value: [-0.45, 0.25], unit: rad, range: [-1.5708, 1.5708], source: "assumed (calibrated mechanical range of the lever elevation, Fig. 16)"}
  no_ball_angle: {value: -0.40, unit: rad, range: [-1.5708, 1.5708], source: "assumed (a lever at or below this hangs free: no ball)"}
  retracted_angle: {value: 0.0, unit: rad, range: [-1.5708, 1.5708], source: "assumed (both levers with a centred, fully retracted ball: the nominal ball position)"}
  gain: {value: [0.26, -0.24], unit: rad/V, range: [-10.0, 10.0], source: "assumed (left, right potentiometer slope; Fig. 16 is linear, the right pot turns the other way)"}
  offset: {value: [-0.60, 0.35], unit: rad, range: [-10.0, 10.0], source: "assumed (left, right angle at 0 V; Fig. 16's two levers have different ranges)"}
  side_push: {value: 0.06, unit: m/s, range: [-1.0, 1.0], source: "truth example: the handler wheels still grip the ball as it leaves and one turns a little faster, pushing it 6 cm/s to the left (0.3-0.6 degrees of heading at 6-12 m/s, ~4 cm sideways at 6 m); the paper's conclusions name the handler during the shot as a likely model error"}

solenoid:
  capacitance: {value: 0.0047, unit: F, range: [0.0001, 0.1], source: "assumed (typical MSL kicker bank, 4.7 mF)"}
  nominal_voltage: {value: 400.0, unit: V, range: [1.0, 1000.0], source: "assumed (typical MSL kicker charge; 376 J stored)"}
  resistance: {value: 2.0, unit: ohm, range: [0.01, 100.0], source: "assumed (coil + IGBT + wiring; chosen so duty 1 at 400 V gives the paper's ~12 m/s)"}
  inductance_start: {value: 0.004, unit: H, range: [0.00001, 1.0], source: "assumed (coil with the plunger retracted; L/R = 2 ms current rise)"}
  inductance_rise: {value: 0.0076, unit: H, range: [0.0, 1.0], source: "truth example: 5 % below robot.yaml's 8 mH: the coil force F = i^2 dL/ds / 2 is 5 % weaker (a wider air gap round a worn plunger, or a few turns fewer than drawn)"}
  inductance_length: {value: 0.03, unit: m, range: [0.001, 1.0], source: "assumed (stroke over which dL/ds falls by 1/e: the force weakens along the stroke)"}

lever:
  hinge: {value: [0.086, 0.32], unit: m, range: [-1.0, 1.0], source: "assumed (hinge 1 of Fig. 6, x and z)"}
  arm_length: {value: 0.05, unit: m, range: [0.001, 0.5], source: "assumed (hinge 1 to hinge 2, l_1 of Fig. 6)"}
  plunger_tip: {value: [0.145, 0.086], unit: m, range: [-1.0, 1.0], source: "assumed (plunger bearing at rest, x and z; it always touches the lever face)"}
  plunger_angle: {value: 0.0, unit: rad, range: [-1.5708, 1.5708], source: "assumed (theta_3 of Fig. 6: a horizontal plunger)"}
  stroke: {value: 0.12, unit: m, range: [0.005, 0.5], source: "assumed (plunger stroke to its rubber end stop; long enough that the ball leaves the lever before the stop at every input of the map box, so q0 is smooth in the inputs and the static map fits it to 0.1 %)"}
  tip_distance: {value: 0.265, unit: m, range: [0.01, 1.0], source: "assumed (hinge 2 to the tip)"}
  tip_angle: {value: 0.11, unit: rad, range: [-1.5708, 1.5708], source: "assumed (bend of the tip ahead of the face line, so the lever body clears the ball)"}
  plunger_mass: {value: 0.3, unit: kg, range: [0.01, 5.0], source: "assumed (iron plunger)"}
  lever_mass: {value: 0.25, unit: kg, range: [0.01, 5.0], source: "assumed (aluminium lever, point mass m_l of Fig. 6)"}
  lever_mass_distance: {value: 0.12, unit: m, range: [0.001, 1.0], source: "assumed (l_l of Fig. 6, hinge 2 to the lever's centre of mass)"}
  lever_inertia: {value: 0.0005, unit: kg m^2, range: [0.0, 1.0], source: "assumed (I_l of Fig. 6, about the centre of mass)"}
  angle_offset: {value: 0.026, unit: rad, range: [-0.2, 0.2], source: "truth example: the height arm sits 1.5 degrees above what its potentiometer says (a zero error of the appendix-B calibration, or a servo horn one spline off); the tip meets the ball higher, a flatter shot"}

contact:
  pressure: {value: 49033.25, unit: Pa, range: [0.0, 200000.0], source: "truth example: the ball is inflated to 0.5 kg/cm^2, not Table II's 0.6 (it lost pressure during a match), so it is softer: k_b of Fig. 8 falls with the pressure and the contact lasts longer"}
  pin_stiffness_slope: {value: 0.3, unit: N/m/Pa, range: [0.0, 10.0], source: "assumed (Fig. 8: k_b linear in pressure; pin below plate; values not legible)"}
  pin_stiffness_offset: {value: 12000.0, unit: N/m, range: [0.0, 1000000.0], source: "assumed (Fig. 8; with the slope ~30 kN/m at Table II pressure)"}
  plate_stiffness_slope: {value: 0.6, unit: N/m/Pa, range: [0.0, 10.0], source: "assumed (Fig. 8, plate above pin)"}
  plate_stiffness_offset: {value: 25000.0, unit: N/m, range: [0.0, 1000000.0], source: "assumed (Fig. 8; ~60 kN/m at Table II pressure: a floor bounce lasts ~8.5 ms, as a football's)"}
  pin_restitution: {value: 0.81, unit: "1", range: [0.01, 0.99], source: "truth example: the softer, under-inflated ball loses more energy against the tip (COR 0.81 instead of 0.84)"}
  friction: {value: 0.6, unit: "1", range: [0.0, 2.0], source: "assumed (mu of eq. 21, rubber-coated tip on a leather ball)"}

# The reachable input box U of eq. (23).
inputs:
  duty_cycle: {value: [0.0, 1.0], unit: "1", range: [0.0, 1.0], source: "paper section III-B (PWM duty cycle of the IGBT)"}
  lever_angle: {value: [-0.6, 1.1], unit: rad, range: [-1.5708, 1.5708], source: "assumed (height arm theta_1 above the horizontal; -0.6 lobs at ~45 deg, 1.1 shoots flat)"}
  ball_offset_x: {value: [0.0, 0.03], unit: m, range: [-0.2, 0.2], source: "assumed (forward of the fully retracted ball)"}
  ball_offset_y: {value: [-0.02, 0.02], unit: m, range: [-0.2, 0.2], source: "assumed (sideways shift the free levers allow)"}
  capacitor_voltage: {value: [0.0, 450.0], unit: V, range: [0.0, 1000.0], source: "assumed (charger maximum 450 V)"}
