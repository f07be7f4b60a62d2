"""
opponents_sim: the simulated keeper and defenders beside kicker_sim, and each shot's outcome.

The opponents themselves are :mod:`turtle_kick.app.opponents_world`; this node wires them:

* the goal stands at (``goal_x``, ``goal_y``) in ``frame_id`` (the shooter's base_link), facing
  ``goal_yaw``; the defenders stand still at ``defenders`` ("x,y;x,y" [m], empty: none);
* the keeper stands, before each shot, where its behaviour puts it (``keeper_behaviour``:
  centred, following the ball, advancing ``keeper_advance`` out), with a per-shot jitter of
  ``start_sd``, and draws its per-shot reaction time, top speed and acceleration (spreads
  ``reaction_time_sd``, ``top_speed_sd``, ``acceleration_sd`` about config ``keeper_file``);
  ``seed`` makes the draws repeatable;
* ``kick/keeper`` (its position, moving after the kick) and ``kick/obstacles`` (the defenders)
  at ``publish_rate``;
* the outcome: on each new ``kick/ball_path`` of kicker_sim (the true flight, stamped from the
  kick; 3 s long when kicker_sim has no plate, i.e. no ``kick/target``, as in a match) the
  truth keeper runs for the ball and ``kick/outcome`` (std_msgs/String) says ``goal``,
  ``saved``, ``blocked``, ``wide``, ``over``, ``post`` or ``short``; the next shot's keeper is
  drawn then and takes its place when the path ends.
"""
from __future__ import annotations

import math

from geometry_msgs.msg import Pose, PoseArray
import numpy as np
from rclpy.node import Node
from std_msgs.msg import Header, String
from turtle_kick.app.opponents_world import (
    BEHAVIOURS, draw_keeper, keeper_start, KeeperSpread, shot_outcome)
from turtle_kick.files.field_config import load_goal, load_opponents
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.shooting.goal import GoalPose
from turtle_kick.model.shooting.paths import sample_times
from turtle_kick.nodes import messages, topics
from turtle_kick.nodes.executors import PARAMETER as EXECUTOR
from turtle_kick.nodes.parameters import declare, NodeConfigError, Param
from turtle_kick.nodes.runner import run_node

PARAMETERS = (
    Param('frame_id', 'base_link', 'frame of the goal, the opponents and the ball path'),
    Param('ball_file', 'ball.yaml', 'ball parameter file of the simulated world (its radius)'),
    Param('field_file', 'field.yaml', 'goal parameter file'),
    Param('keeper_file', 'keeper.yaml', 'keeper and field player parameter file (the truth '
          "keeper's nominal values)"),
    Param('goal_x', 6.0, "the goal mouth's centre on the floor, forward", 'm', -50.0, 50.0),
    Param('goal_y', 0.0, "the goal mouth's centre on the floor, left", 'm', -50.0, 50.0),
    Param('goal_yaw', math.pi, 'the direction the goal faces (pi: towards the robot)', 'rad',
          -math.pi, math.pi),
    Param('keeper_behaviour', 'centred', 'where the keeper stands before a shot',
          choices=BEHAVIOURS),
    Param('keeper_advance', 1.5, 'how far an advancing keeper comes out towards the ball', 'm',
          0.0, 10.0),
    Param('defenders', '', 'the defenders standing still, "x,y;x,y" in frame_id [m] (empty: '
          'none)'),
    Param('reaction_time_sd', KeeperSpread.reaction_time_sd, "the truth keeper's reaction "
          'time spread per shot (assumed)', 's', 0.0, 1.0),
    Param('top_speed_sd', KeeperSpread.top_speed_sd, "the truth keeper's top speed spread per "
          'shot (assumed)', 'm/s', 0.0, 5.0),
    Param('acceleration_sd', KeeperSpread.acceleration_sd, "the truth keeper's acceleration "
          'spread per shot (assumed)', 'm/s^2', 0.0, 20.0),
    Param('start_sd', KeeperSpread.start_sd, "the keeper's start position spread per shot, per "
          'coordinate (assumed)', 'm', 0.0, 2.0),
    Param('publish_rate', 50.0, 'rate of kick/keeper and kick/obstacles', 'Hz', 1.0, 1000.0),
    Param('seed', 0, 'seed of the per-shot draws', '1', 0, 2 ** 31 - 1),
) + (EXECUTOR,)
#: Sample step [s] the ball path is resampled to for the outcome (kicker_sim's is ~30 ms).
OUTCOME_STEP = 0.005


def parse_defenders(text: str) -> tuple[tuple[float, float], ...]:
    """Return the defenders of a "x,y;x,y" parameter; ValueError names what is wrong."""
    defenders = []
    for item in filter(None, (part.strip() for part in text.split(';'))):
        numbers = [float(v) for v in item.split(',')]
        if len(numbers) != 2 or not all(map(math.isfinite, numbers)):
            raise ValueError(f'defender {item!r} is not "x,y" with finite numbers')
        defenders.append((numbers[0], numbers[1]))
    return tuple(defenders)


class OpponentsSim(Node):
    """The simulated keeper and defenders (turtle_kick.app.opponents_world)."""

    def __init__(self):
        super().__init__('opponents_sim')
        self.p = p = declare(self, PARAMETERS)
        try:
            self.defenders = parse_defenders(p['defenders'])
        except ValueError as error:
            raise NodeConfigError(f'parameter defenders: {error}') from None
        self.ball_radius = load_robot(ball_file=p['ball_file']).ball.radius
        self.goal = load_goal(p['field_file'])
        self.keeper, self.player = load_opponents(p['keeper_file'])
        self.pose = GoalPose(p['goal_x'], p['goal_y'], p['goal_yaw'])
        self.spread = KeeperSpread(p['reaction_time_sd'], p['top_speed_sd'],
                                   p['acceleration_sd'], p['start_sd'])
        self.rng = np.random.default_rng(p['seed'])
        self.started = self.get_clock().now().nanoseconds
        self.last_path = None
        self.flight = None              # (kick time [ns], times, keeper track) of the last shot
        self._next_shot()
        self.pub = {topic: topics.publisher(self, topic)
                    for topic in (topics.KEEPER, topics.OBSTACLES, topics.OUTCOME)}
        topics.subscription(self, topics.BALL_PATH, self.on_ball_path)
        self.create_timer(1.0 / p['publish_rate'], self.publish_opponents)
        self.get_logger().info(f'ready: goal at ({self.pose.x:g}, {self.pose.y:g}), keeper '
                               f'{p["keeper_behaviour"]}, {len(self.defenders)} defender(s)')

    def _next_shot(self) -> None:
        """Draw the next shot's keeper: where it stands and how fast it reacts and runs."""
        self.truth_keeper = draw_keeper(self.keeper, self.spread, self.rng)
        self.keeper_at = keeper_start(self.pose, (0.0, 0.0), self.p['keeper_behaviour'],
                                      self.p['keeper_advance'], self.spread, self.rng)

    def _header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=self.p['frame_id'])

    def publish_opponents(self) -> None:
        header, position = self._header(), self.keeper_at
        if self.flight is not None:          # the keeper runs for the ball of the last shot
            kicked, times, track = self.flight
            since = (self.get_clock().now().nanoseconds - kicked) * 1e-9
            if since <= times[-1]:
                position = track[np.searchsorted(times, since)]
            else:                            # the flight is over: the next shot's keeper
                self.flight = None
        self.pub[topics.KEEPER].publish(messages.point_stamped((*position, 0.0), header))
        obstacles = PoseArray(header=header)
        for x, y in self.defenders:
            pose = Pose()
            pose.position.x, pose.position.y = x, y
            pose.orientation.w = 1.0
            obstacles.poses.append(pose)
        self.pub[topics.OBSTACLES].publish(obstacles)

    def on_ball_path(self, message) -> None:
        kicked = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
        if not message.poses or kicked < self.started or kicked == self.last_path:
            return                         # a latched path of a shot before this node started
        self.last_path = kicked
        stamps = np.array([pose.header.stamp.sec + 1e-9 * pose.header.stamp.nanosec
                           for pose in message.poses]) - kicked * 1e-9
        points = np.array([messages.point_xyz(pose.pose.position) for pose in message.poses])
        times = sample_times(float(stamps[-1]), OUTCOME_STEP)
        dense = np.stack([np.interp(times, stamps, points[:, k]) for k in range(3)], axis=-1)
        result = shot_outcome(times, dense, self.pose, self.goal, self.ball_radius,
                              self.truth_keeper, self.keeper_at, self.player, self.defenders)
        self.flight = (kicked, times, result.keeper_track)
        self.pub[topics.OUTCOME].publish(String(data=result.outcome))
        self.get_logger().info(f'shot: {result.outcome} after {result.time:.2f} s (keeper '
                               f'reacting after {self.truth_keeper.reaction_time:.2f} s)')
        self._next_shot()


def main(args=None) -> int:
    return run_node(OpponentsSim, 'opponents_sim', PARAMETERS, args)


if __name__ == '__main__':
    raise SystemExit(main())
