"""
kicker_sim: the robot's kicker and ball handler, simulated with the full interaction model.

The robot itself is :class:`turtle_kick.app.simulated_robot.SimulatedRobot`; this node wires
its topics, parameters and timers to it, and publishes the shot, the plate impact and the camera.
What it simulates (all in ``frame_id``, the base_link the target was given in):

* the lever: first order towards the commanded angle plus ``lever_error`` (a steady error),
  time constant ``lever_time_constant``, kept within the robot's lever range; published as
  ``kicker/lever_angle`` at ``lever_rate`` (with ``lever_noise`` added);
* drift over shots (seeded): the lever error grows by ``lever_drift`` per shot plus a random
  walk of ``lever_wander`` per shot, and the coil weakens by ``coil_drift`` per shot (it sees
  the capacitor voltage scaled by 1 + coil_drift * shots; the published voltage is the
  capacitor's own), and by 1 + ``coil_step`` from shot ``coil_step_shot`` on (a sudden change);
* the ball handler: a ball at (``ball_offset_x``, ``ball_offset_y``) from the centred,
  retracted position, published as the two potentiometer voltages at ``sensor_rate`` (with
  ``potentiometer_noise``); after a kick the next ball is in the handler at once;
* the capacitor: charged to nominal * (1 + ``capacitor_voltage_error``) * (1 + spread), the
  spread drawn per recharge (standard deviation ``capacitor_spread``, from ``seed``); a kick
  empties it and it recharges with ``recharge_time_constant``; published at ``sensor_rate``;
* the robot's heading controller, as a stand-in: the latest ``kick/aim_yaw`` turns the robot
  instantly before the next kick (the yaw is used once; one outside [-pi, pi] or not finite is
  ignored with a warning);
* the shot: on ``kicker/duty_cycle_cmd``, :func:`turtle_kick.model.robot.kicker.kick` with the true
  lever angle and capacitor voltage of that instant gives q0, published as
  ``kick/ball_velocity`` (the true initial state) and ``kick/ball_path``; ``kick/impact`` is
  where the ball centre crosses the vertical plate through the latest ``kick/target``, facing
  the robot (the paper's experiment). Without a target, or if the ball never reaches the
  plate, nothing is published on ``kick/impact`` and a warning is logged. The kick's instant
  is the command's arrival, or (``honour_fire_time``) the ``kicker/fire_time`` that came
  within 0.5 s before it: the command is held until then, at most ``max_fire_hold``; a fire
  time already past or further ahead kicks at once with a warning;
* the camera: ``kick/ball_observations`` of the true flight, stamped with the capture times
  (:mod:`turtle_kick.nodes.observation_publisher`: rate, noise, latency, dropouts, outliers).

* the robot's motion (with ``drive``, doc/moving.md; :class:`~turtle_kick.app.simulated_robot.\
RobotMotion`): a twist (``twist_x``, ``twist_y``, ``twist_yaw``) in ``frame_id`` until a
  ``cmd_vel`` replaces it, followed within ``max_linear_acceleration`` and
  ``max_angular_acceleration``; ``odom`` (the pose of ``frame_id`` in ``odom_frame_id``, the
  twist in ``frame_id``) at ``odom_rate``; the ball launched from the moving robot
  (:func:`~turtle_kick.model.robot.motion.launch_state`). The world is then ``odom_frame_id``:
  the plate (a target in ``frame_id`` is placed where that frame was at the target's stamp),
  ``kick/ball_velocity``, ``kick/ball_path``, ``kick/impact`` and the camera are in it; the
  plate faces where the robot was at the target.

Noise and errors are off by default, except the camera's (1.5 cm, as a robot's vision sees);
``seed`` makes a noisy run repeatable (each noise source draws from its own stream: the n-th
lever sample and the n-th charge level do not depend on timing).
"""
from __future__ import annotations

from dataclasses import fields
import math

import numpy as np
from rclpy.node import Node
from rclpy.time import Time
from std_msgs.msg import Header
from turtle_kick.app.simulated_robot import RobotErrors, RobotMotion, SimulatedRobot
from turtle_kick.files.config import fingerprint
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.robot.handling import HandlerError
from turtle_kick.nodes import messages, observation_publisher, topics
from turtle_kick.nodes.diagnostics import Diagnostics, monitored, ShotCounter, sim_parts
from turtle_kick.nodes.executors import PARAMETER as EXECUTOR
from turtle_kick.nodes.parameters import declare, NodeConfigError, Param
from turtle_kick.nodes.runner import run_node
from turtle_kick.nodes.timers import OneShotTimer

PARAMETERS = (
    Param('robot_file', 'robot.yaml', 'robot parameter file (a path, or a name in the config '
          'directory)'),
    Param('ball_file', 'ball.yaml', 'ball, air and field parameter file of the simulated world '
          '(it may differ from the model the planner flies)'),
    Param('frame_id', 'base_link', 'frame of targets (empty means this one) and of the output'),
    Param('lever_rate', 200.0, 'rate of the lever angle measurement', 'Hz', 1.0, 2000.0),
    Param('sensor_rate', 100.0, 'rate of the potentiometer and capacitor voltage measurements',
          'Hz', 1.0, 2000.0),
    Param('lever_time_constant', 0.05, 'time constant of the lever moving to its command '
          '(0: instant)', 's', 0.0, 10.0),
    Param('lever_error', 0.0, 'steady error of the lever: it settles at the command plus this',
          'rad', -0.2, 0.2),
    Param('lever_noise', 0.0, 'standard deviation of the lever angle measurement', 'rad',
          0.0, 0.1),
    Param('initial_lever_angle', 0.0, 'lever angle at start-up', 'rad', -1.5708, 1.5708),
    Param('ball_offset_x', 0.0, 'ball offset from the centred, retracted position, forward',
          'm', -0.1, 0.1),
    Param('ball_offset_y', 0.0, 'ball offset from the centred, retracted position, left',
          'm', -0.1, 0.1),
    Param('potentiometer_noise', 0.0, 'standard deviation of each potentiometer voltage', 'V',
          0.0, 1.0),
    Param('capacitor_voltage_error', 0.0, 'relative error of the charged capacitor voltage '
          '(-0.05: 5 % low)', '1', -0.5, 0.5),
    Param('capacitor_spread', 0.0, 'relative standard deviation of the charged voltage, drawn '
          'per recharge', '1', 0.0, 0.2),
    Param('recharge_time_constant', 0.5, 'time constant of the capacitor recharge', 's',
          0.001, 60.0),
    Param('seed', 0, 'seed of the noise and spread', '1', 0, 2 ** 31 - 1),
    Param('coil_drift', 0.0, 'relative change of the coil per shot (-0.0006: 3 % weaker after '
          '50 shots); the coil sees the capacitor voltage times (1 + coil_drift * shots)', '1',
          -0.01, 0.01),
    Param('coil_step', 0.0, 'relative step of the coil from shot coil_step_shot on (-0.1: it '
          'loses 10 %, a broken winding or a worn plunger)', '1', -0.5, 0.5),
    Param('coil_step_shot', 0, 'the number of the first shot (from 1) that sees coil_step; 0: '
          'none', '1', 0, 1000000),
    Param('lever_drift', 0.0, 'change of the lever error per shot', 'rad', -0.01, 0.01),
    Param('lever_wander', 0.0, 'standard deviation per shot of a random walk added to the lever '
          'error (seeded)', 'rad', 0.0, 0.01),
    Param('drive', False, 'simulate the robot driving: publish odom, follow cmd_vel, launch the '
          'ball from the moving robot, the world in odom_frame_id (false: the robot stands)'),
    Param('odom_frame_id', 'odom', 'world-fixed frame of odom and, with drive, of the output'),
    Param('odom_rate', 50.0, 'rate of odom (with drive)', 'Hz', 1.0, 1000.0),
    Param('twist_x', 0.0, 'forward velocity until a cmd_vel comes (with drive)', 'm/s', -5.0,
          5.0),
    Param('twist_y', 0.0, 'leftward velocity until a cmd_vel comes (with drive)', 'm/s', -5.0,
          5.0),
    Param('twist_yaw', 0.0, 'yaw rate until a cmd_vel comes (with drive)', 'rad/s', -6.0, 6.0),
    Param('max_linear_acceleration', 3.0, 'largest change of the velocity towards cmd_vel',
          'm/s^2', 0.01, 100.0),
    Param('max_angular_acceleration', 6.0, 'largest change of the yaw rate towards cmd_vel',
          'rad/s^2', 0.01, 200.0),
    Param('honour_fire_time', True, 'kick at the instant of the kicker/fire_time that came '
          'just before a duty-cycle command (false: always when the command arrives)'),
    Param('max_fire_hold', 0.1, 'longest a duty-cycle command is held for its fire time; one '
          'further ahead, or already past, kicks at once (with a warning)', 's', 0.0, 1.0),
) + observation_publisher.PARAMETERS + (EXECUTOR,)
#: A fire time counts for the duty-cycle command that arrives within this long after it [s].
FIRE_TIME_FRESH = 0.5
SENSOR_NAMES = {topics.LEVER_ANGLE: 'lever angle', topics.LEFT_POTENTIOMETER: 'left potentiometer',
                topics.RIGHT_POTENTIOMETER: 'right potentiometer',
                topics.CAPACITOR_VOLTAGE: 'capacitor voltage'}
PATH_SAMPLES = 100
PATH_AFTER_IMPACT = 0.3   # s of path shown beyond the plate
PATH_WITHOUT_IMPACT = 3.0  # s of path shown when the ball never reaches a plate


class KickerSim(Node):
    """Simulated kicker, ball handler and capacitor (turtle_kick.model.robot.kicker)."""

    def __init__(self):
        super().__init__('kicker_sim')
        self.p = declare(self, PARAMETERS)
        self.robot = load_robot(self.p['robot_file'], self.p['ball_file'])
        try:
            self.sim = SimulatedRobot(self.robot, RobotErrors(**{
                field.name: self.p[field.name] for field in fields(RobotErrors)}), self.now())
        except (ValueError, HandlerError) as error:
            raise NodeConfigError(f'ball offset: {error}') from None
        self.plate = self.plate_normal = None
        self.motion = self._start_motion()
        self.world_frame = self.p['odom_frame_id'] if self.motion else self.p['frame_id']
        self.camera = observation_publisher.ObservationPublisher(self, self.p, self.world_frame,
                                                                 self.p['seed'])
        self.pub = {topic: topics.publisher(self, topic) for topic in (
            topics.LEVER_ANGLE, topics.LEFT_POTENTIOMETER, topics.RIGHT_POTENTIOMETER,
            topics.CAPACITOR_VOLTAGE, topics.BALL_VELOCITY, topics.BALL_PATH, topics.IMPACT)}
        self.sensors, self.pub = monitored(self, self.pub, SENSOR_NAMES)
        self.shots, self.robot_fingerprint = ShotCounter(), fingerprint(self.robot)
        self.diagnostics = Diagnostics(self, lambda now: sim_parts(self, now))
        self.fire_time = None      # (the instant to kick [ns], its receipt [s]), used once
        self._held = None          # a duty-cycle command held for its fire time (OneShotTimer)
        self._commanders = {}      # command topic -> its matched publishers, as last told
        # aim_yaw and fire_time before duty_cycle_cmd: if they wait in one spin, they come first.
        for topic, callback in ((topics.LEVER_ANGLE_CMD, self.on_lever_command),
                                (topics.AIM_YAW, self.on_aim_yaw),
                                (topics.TARGET, self.on_target),
                                (topics.FIRE_TIME, self.on_fire_time),
                                (topics.DUTY_CYCLE_CMD, self.on_duty_cycle)):
            topics.subscription(self, topic, callback, matched=lambda status, topic=topic:
                                self.on_command_matched(topic, status))
        self.create_timer(1.0 / self.p['lever_rate'], self.publish_lever)
        self.create_timer(1.0 / self.p['sensor_rate'], self.publish_sensors)
        self.get_logger().info(
            f'ready: ball offset {self.sim.ball_offset} m, lever error '
            f'{self.p["lever_error"]:g} rad, capacitor {self.sim.charged:.1f} V')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_command_matched(self, topic: str, status) -> None:
        """Log each publisher that starts or stops commanding (topics.COMMAND_MATCHED)."""
        before = self._commanders.get(topic, 0)
        self._commanders[topic] = status.current_count
        if status.current_count != before:     # (the event's own change count may read 0)
            change = 'matched' if status.current_count > before else 'left'
            self.get_logger().info(topics.COMMAND_MATCHED.format(topic=topic, change=change)
                                   + f' ({status.current_count} now)')

    # -- the robot's motion --------------------------------------------------------------------
    def _start_motion(self) -> RobotMotion | None:
        """With drive: the motion, odom at odom_rate and the cmd_vel subscription."""
        if not self.p['drive']:
            return None
        p = self.p
        motion = RobotMotion((p['twist_x'], p['twist_y'], p['twist_yaw']),
                             p['max_linear_acceleration'], p['max_angular_acceleration'],
                             self.now())
        self.odom = topics.publisher(self, topics.ODOM)
        topics.subscription(self, topics.CMD_VEL, self.on_cmd_vel)
        self.create_timer(1.0 / p['odom_rate'], self.publish_odometry)
        return motion

    def publish_odometry(self) -> None:
        stamp = self.get_clock().now()
        pose, twist = self.motion.state(stamp.nanoseconds * 1e-9)
        header = Header(stamp=stamp.to_msg(), frame_id=self.p['odom_frame_id'])
        self.odom.publish(messages.odometry(pose, twist, header, self.p['frame_id']))

    def on_cmd_vel(self, message) -> None:
        values = (message.linear.x, message.linear.y, message.angular.z)
        if not all(map(math.isfinite, values)):
            self.get_logger().warn('ignoring a non-finite cmd_vel')
            return
        self.motion.command_twist(values, self.now())

    def _in_world(self, target, header) -> np.ndarray | None:
        """Return the target in the world frame, or None if its frame is neither."""
        if header.frame_id == self.world_frame and self.motion is not None:
            return target
        if header.frame_id not in ('', self.p['frame_id']):
            return None
        if self.motion is None:
            return target
        stamped = header.stamp.sec + 1e-9 * header.stamp.nanosec
        self.motion.advance(self.now())
        return self.motion.to_world(target, stamped or self.now())

    # -- sensors -------------------------------------------------------------------------------
    def publish_lever(self) -> None:
        self.pub[topics.LEVER_ANGLE].publish(messages.float64(self.sim.lever_reading(self.now())))

    def publish_sensors(self) -> None:
        for topic, volts in zip((topics.LEFT_POTENTIOMETER, topics.RIGHT_POTENTIOMETER),
                                self.sim.potentiometer_readings()):
            self.pub[topic].publish(messages.float64(volts))
        voltage = self.sim.capacitor_voltage(self.now())
        self.pub[topics.CAPACITOR_VOLTAGE].publish(messages.float64(voltage))

    # -- commands ------------------------------------------------------------------------------
    def on_lever_command(self, message) -> None:
        if not math.isfinite(message.data):
            self.get_logger().warn('ignoring a non-finite lever angle command')
            return
        self.sim.command_lever(message.data, self.now())

    def on_aim_yaw(self, message) -> None:
        # A heading change is at most half a turn either way: more is a mistake, not an aim.
        if abs(message.data) <= math.pi:
            self.sim.aim_yaw = message.data
        else:
            self.get_logger().warn(f'ignoring aim yaw {message.data:g} rad (must be in [-pi, pi])')

    def on_target(self, message) -> None:
        xyz = messages.point_xyz(message.point)
        target = self._in_world(np.array(xyz), message.header)
        robot = self.motion.pose[:2] if self.motion is not None else np.zeros(2)
        if target is None or not (np.all(np.isfinite(target))
                                  and np.hypot(*(target[:2] - robot)) > 0):
            self.get_logger().warn(f'no plate for target {xyz} in frame '
                                   f"'{message.header.frame_id}'")
            return
        self.plate = target
        self.plate_normal = np.array([target[0] - robot[0], target[1] - robot[1], 0.0])

    def on_fire_time(self, message) -> None:
        if self.p['honour_fire_time']:       # (the instant [ns], its receipt [s])
            self.fire_time = (message.sec * 1_000_000_000 + message.nanosec, self.now())

    def on_duty_cycle(self, message) -> None:
        duty = message.data
        if not (math.isfinite(duty) and 0.0 <= duty <= 1.0):
            self.get_logger().warn(f'ignoring duty cycle {duty!r} (must be in [0, 1])')
            self.shots.count('rejected', 'invalid_duty_cycle')
            return
        if self._held is not None and self._held.pending:
            self.get_logger().warn(f'ignoring duty cycle {duty:.4f}: a kick is already held for '
                                   'its fire time')
            self.shots.count('rejected', 'kick_held')
            return
        now = self.get_clock().now()
        fire_time, self.fire_time = self.fire_time, None
        if fire_time is None or now.nanoseconds * 1e-9 - fire_time[1] > FIRE_TIME_FRESH:
            self._kick(duty, now)           # the kick's instant: the command's arrival
            return
        wait = (fire_time[0] - now.nanoseconds) * 1e-9
        if not 0.0 <= wait <= self.p['max_fire_hold']:
            self.get_logger().warn(f'fire time {1000 * wait:+.1f} ms from the duty-cycle '
                                   f'command (hold 0 to {self.p["max_fire_hold"]:g} s): kicking '
                                   'now')
            self._kick(duty, now)
            return
        at = Time(nanoseconds=fire_time[0], clock_type=now.clock_type)
        self._held = OneShotTimer(self, wait, lambda: self._kick(duty, at))

    def _kick(self, duty: float, kicked) -> None:
        """Kick with ``duty`` at the instant ``kicked`` (rclpy Time) and publish the shot."""
        try:
            shot = self.sim.kick(duty, kicked.nanoseconds * 1e-9)
        except ValueError as error:
            self.get_logger().error(f'no kick: {error}')
            self.shots.count('rejected', 'no_kick')
            return
        self.shots.count('fired', 'ok')
        self.get_logger().info(f'kick: duty {duty:.4f}, lever {shot.lever_angle:.4f} rad, '
                               f'{shot.voltage:.1f} V, yaw {shot.aim_yaw:.4f} rad, '
                               f'speed {shot.speed:.2f} m/s')
        self._publish_shot(shot.ball_state, kicked)

    def _publish_shot(self, q0, kicked) -> None:
        if self.motion is not None:
            q0 = self.motion.launch(q0, kicked.nanoseconds * 1e-9)
        header = Header(stamp=kicked.to_msg(), frame_id=self.world_frame)
        self.pub[topics.BALL_VELOCITY].publish(messages.twist_stamped(q0, header))
        trajectory = ball_path(q0, self.robot.ball)
        self.camera.on_shot(trajectory, kicked.nanoseconds)
        crossing = math.inf
        if self.plate is not None:
            crossing, state = trajectory.plane_crossing(self.plate, self.plate_normal)
            crossing = float(crossing)
        end = crossing + PATH_AFTER_IMPACT if math.isfinite(crossing) else PATH_WITHOUT_IMPACT
        times = np.linspace(0.0, end, PATH_SAMPLES)
        self.pub[topics.BALL_PATH].publish(
            messages.path(times, trajectory.states_at(times), header))
        if math.isfinite(crossing):
            self.pub[topics.IMPACT].publish(messages.point_stamped(state[:3], header))
        else:
            self.get_logger().warn('the ball does not reach the plate' if self.plate is not None
                                   else 'no target received: no plate, no impact')


def main(args=None) -> int:
    return run_node(KickerSim, 'kicker_sim', PARAMETERS, args)


if __name__ == '__main__':
    raise SystemExit(main())
