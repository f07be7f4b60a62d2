# Parameters of the opponents_sim node (descriptions, units and ranges: `opponents_sim --help`).
#   ros2 run turtle_kick opponents_sim --ros-args --params-file config/opponents_sim.yaml
# The simulated keeper and defenders beside kicker_sim, and each shot's outcome on kick/outcome.
/**/opponents_sim:
  ros__parameters:
    frame_id: base_link       # frame of the goal, the opponents and the ball path
    ball_file: ball.yaml      # the simulated world's ball (its radius)
    field_file: field.yaml    # the goal
    keeper_file: keeper.yaml  # the truth keeper's nominal reach, the defenders' cylinders
    goal_x: 6.0               # m: the goal mouth's centre on the floor, forward
    goal_y: 0.0               # m: left
    goal_yaw: 3.141592653589793  # rad: the direction the goal faces (pi: towards the robot)
    keeper_behaviour: centred # centred | following | advancing
    keeper_advance: 1.5       # m: how far an advancing keeper comes out
    defenders: ""             # "x,y;x,y" [m] standing still; empty: none
    reaction_time_sd: 0.05    # s: the truth keeper's per-shot spread (assumed)
    top_speed_sd: 0.2         # m/s
    acceleration_sd: 0.5      # m/s^2
    start_sd: 0.05            # m per coordinate of where it stands
    publish_rate: 50.0        # Hz: kick/keeper and kick/obstacles
    seed: 0                   # the per-shot draws
    executor: events          # events (rclpy EventsExecutor, fastest) or single (SingleThreadedExecutor)
