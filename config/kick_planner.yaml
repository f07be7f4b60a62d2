# Parameters of the kick_planner node (descriptions, units and ranges: `kick_planner --help`).
#   ros2 run turtle_kick kick_planner --ros-args --params-file config/kick_planner.yaml
# "/**/kick_planner" matches the node in any namespace (-r __ns:=/robot2). Write floats with a
# decimal point: 1 is an integer and is refused for a float parameter.
/**/kick_planner:
  ros__parameters:
    map_file: ""              # empty: static_map.json in the config directory
    robot_file: robot.yaml    # the robot parameters the map must have been built from
    ball_file: ball.yaml      # the ball, air and field the planner flies (ball_paper.yaml: paper)
    frame_id: base_link       # frame of targets (an empty frame id means this one)
    bounces: 0                # bounces before the target, 0..3
    route: direct             # direct | paper (turtle_kick.model.inversion)
    compensate: true          # re-solve the duty cycle for the measured lever angle and voltage
    max_sensor_age: 0.2       # s: older potentiometer / voltage / lever readings reject a shot
    lever_tolerance: 0.05     # rad: measured vs commanded lever angle for "arrived"
    settle_tolerance: 0.002   # rad: spread of the measured lever angle over settle_time
    settle_time: 0.05         # s
    settle_timeout: 1.0       # s: abort the shot if the lever has not settled by then
    cooldown: 2.0             # s: targets rejected after a fire while the capacitor recharges
    check_rate: 250.0         # Hz: lever-settled check while a shot is pending
    max_target_age: 1.0       # s: older target stamps are rejected (a zero stamp means now)
    use_odometry: false       # plan and fire from the moving robot with odom (doc/moving.md)
    odom_frame_id: odom       # world-fixed frame of odom and of world targets (REP 105)
    max_odometry_age: 0.1     # s, [0.001, 10]: older odom rejects a shot and refuses the fire; assumed:
                              # odometry comes at 50-100 Hz, two periods and a margin
    fire_delay: 0.2           # s, [0, 2]: target to kick that the lever angle is planned for (with
                              # use_odometry; a moving robot fires no earlier); assumed: the lever's
                              # settling; 0 fires as soon as the lever settles
    fire_latency: 0.0         # s, [0, 0.1]: duty-cycle command to kick (with use_odometry); measure it:
                              # at a yaw rate w it costs w * range * latency (1 rad/s, 5 m, 10 ms: 5 cm)
    stamp_fire: false         # publish kicker/fire_time = fire + fire_latency before the duty cycle, for a
                              # kicker that kicks at that instant (then fire_latency is a chosen delay
                              # longer than the command's delivery, not a measured mean)
    shot_log_dir: ""          # directory for one rosbag2 (MCAP) bag per fired shot; empty: none
    shot_log_window: 1.5      # s after a fire of observations (and impact) in its shot log
    learn: true               # learn a correction of the map from each shot's observed flight
    learn_drift: 0.005        # m/s per shot, [0, 0.5]: how fast the world may drift from the map (the
                              # filter's process noise); assumed: a coil weakening 0.06 % per shot
                              # changes a 10 m/s kick by ~0.003 m/s per shot
    learn_significance: 0.99  # [0.5, 0.999999]: a learned component is applied beyond this chi^2
                              # quantile of its own uncertainty (1 % false corrections of a right map)
    learn_through_bounce: false  # learn across the track's first bounce too (in air ~0.6 x the error; needs a
                              # calibrated bounce model); false: the first arc only
    learn_window: 1.2         # s: observations this long after a fire belong to its shot
    observation_noise: 0.015  # m: RMS per coordinate of the observations learning fits
    observation_ray_ratio: 2.0  # their noise along the camera's viewing ray / across it
    camera_height: 0.75       # m: the camera above the robot centre (kicker_sim's camera)
    correction_file: ""       # empty: $ROS_HOME/turtle_kick/correction_<map>.json (~/.ros)
    field_file: field.yaml    # the goal of shots at a goal (kick/goal)
    keeper_file: keeper.yaml  # the keeper's and field players' cylinders and reach
    shooting_file: shooting.yaml  # the kick's spread the shot chooser assumes
    min_chance: 0.3           # [0, 1]: below this chance of a goal, a goal request is rejected
    max_opponent_age: 0.2     # s: older keeper / obstacle readings refuse a goal shot
    executor: events          # events (rclpy EventsExecutor, fastest) or single (SingleThreadedExecutor)
