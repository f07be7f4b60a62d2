# Parameters of the kicker_sim node (descriptions, units and ranges: `kicker_sim --help`).
#   ros2 run turtle_kick kicker_sim --ros-args --params-file config/kicker_sim.yaml
# "/**/kicker_sim" matches the node in any namespace. Noise and errors are off by default.
/**/kicker_sim:
  ros__parameters:
    robot_file: robot.yaml
    ball_file: ball.yaml            # the world's ball, air and field (ball_paper.yaml: the paper's)
    frame_id: base_link
    lever_rate: 200.0               # Hz: kicker/lever_angle
    sensor_rate: 100.0              # Hz: potentiometers and capacitor voltage
    lever_time_constant: 0.05       # s (assumed: a geared servo on the height arm)
    lever_error: 0.0                # rad: steady error, the lever settles at command + this
    lever_noise: 0.0                # rad: standard deviation of the measurement
    initial_lever_angle: 0.0        # rad
    ball_offset_x: 0.0              # m, from the centred, retracted ball
    ball_offset_y: 0.0              # m
    potentiometer_noise: 0.0        # V
    capacitor_voltage_error: 0.0    # relative: -0.05 charges 5 % low
    capacitor_spread: 0.0           # relative standard deviation per recharge
    recharge_time_constant: 0.5     # s (assumed; 2 s cooldown = 4 time constants, 98 %)
    seed: 0
    coil_drift: 0.0                 # relative per shot: -0.0006 is 3 % weaker after 50 shots
    coil_step: 0.0                  # relative, [-0.5, 0.5]: a sudden change of the coil (-0.1: 10 % weaker)
    coil_step_shot: 0               # the first shot (from 1) that sees coil_step; 0: none
    lever_drift: 0.0                # rad per shot added to lever_error
    lever_wander: 0.0               # rad: standard deviation per shot of a random walk
    # The robot's motion (doc/moving.md): with drive, odom, cmd_vel, the ball launched
    # from the moving robot and the world (plate, impact, camera) in odom_frame_id.
    drive: false                    # false: the robot stands, as in the paper
    odom_frame_id: odom             # REP 105
    odom_rate: 50.0                 # Hz, [1, 1000]: assumed, a wheel odometry's usual rate
    twist_x: 0.0                    # m/s, [-5, 5]: forward, until a cmd_vel comes
    twist_y: 0.0                    # m/s, [-5, 5]: leftward
    twist_yaw: 0.0                  # rad/s, [-6, 6]
    max_linear_acceleration: 3.0    # m/s^2, [0.01, 100]: assumed, an MSL robot's ~3 m/s^2
    max_angular_acceleration: 6.0   # rad/s^2, [0.01, 200]: assumed, as the linear one
    honour_fire_time: true          # kick at a kicker/fire_time that came just before the duty cycle
    max_fire_hold: 0.1              # s, [0, 1]: assumed, longest hold for a fire time (a kicker's timer)
    # The camera: kick/ball_observations after each kick (turtle_kick/nodes/observation_publisher.py).
    observation_rate: 50.0          # Hz (0: no camera)
    observation_noise: 0.015        # m, RMS per coordinate (1.06 cm across the ray, 2.12 along)
    observation_ray_ratio: 2.0      # noise along the viewing ray / across it
    observation_latency: 0.03       # s from capture to publication (stamps = capture times)
    observation_dropout: 0.0        # probability a frame sees no ball
    observation_outliers: 0.0       # probability a seen ball is a misdetection 1-4 m away
    observation_duration: 1.5       # s after the kick
    observation_blind_time: 0.0     # s after the kick before the camera sees the ball
    camera_height: 0.75             # m above the robot centre
    executor: events                # events (rclpy EventsExecutor) or single (SingleThreadedExecutor)
