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
  plate, nothing is published on ``kick/impact`` and a warning is logged;
* the camera: ``kick/ball_observations`` of the true flight, stamped with the capture times
  (:mod:`turtle_kick.nodes.observation_publisher`: rate, noise, latency, dropouts, outliers).

Noise and errors are off by default, except the camera's (1.5 cm, as a robot's vision sees);
``seed`` makes a noisy run repeatable (each noise source draws from its own stream: the n-th
lever sample and the n-th charge level do not depend on timing).
"""
from __future__ import annotations

from dataclasses import fields
import math

import numpy as np
from rclpy.node import Node
from std_msgs.msg import Header
from turtle_kick.app.simulated_robot import RobotErrors, SimulatedRobot
from turtle_kick.files.config import fingerprint
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.ball.geometry import plane_crossing
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.robot.handling import HandlerError
from turtle_kick.nodes import messages, observation_publisher, topics
from turtle_kick.nodes.diagnostics import Diagnostics, monitored, ShotCounter, sim_parts
from turtle_kick.nodes.executors import PARAMETER as EXECUTOR
from turtle_kick.nodes.parameters import declare, NodeConfigError, Param
from turtle_kick.nodes.runner import run_node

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
) + observation_publisher.PARAMETERS + (EXECUTOR,)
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
        self.plate = None
        self.camera = observation_publisher.ObservationPublisher(self, self.p, self.p['frame_id'],
                                                                 self.p['seed'])
        self.pub = {topic: topics.publisher(self, topic) for topic in (
            topics.LEVER_ANGLE, topics.LEFT_POTENTIOMETER, topics.RIGHT_POTENTIOMETER,
            topics.CAPACITOR_VOLTAGE, topics.BALL_VELOCITY, topics.BALL_PATH, topics.IMPACT)}
        self.sensors, self.pub = monitored(self, self.pub, SENSOR_NAMES)
        self.shots, self.robot_fingerprint = ShotCounter(), fingerprint(self.robot)
        self.diagnostics = Diagnostics(self, lambda now: sim_parts(self, now))
        # aim_yaw before duty_cycle_cmd: if both wait in one spin, the yaw is taken first.
        topics.subscription(self, topics.LEVER_ANGLE_CMD, self.on_lever_command)
        topics.subscription(self, topics.AIM_YAW, self.on_aim_yaw)
        topics.subscription(self, topics.TARGET, self.on_target)
        topics.subscription(self, topics.DUTY_CYCLE_CMD, self.on_duty_cycle)
        self.create_timer(1.0 / self.p['lever_rate'], self.publish_lever)
        self.create_timer(1.0 / self.p['sensor_rate'], self.publish_sensors)
        self.get_logger().info(
            f'ready: ball offset {self.sim.ball_offset} m, lever error '
            f'{self.p["lever_error"]:g} rad, capacitor {self.sim.charged:.1f} V')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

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
        target = np.array(xyz)
        if message.header.frame_id not in ('', self.p['frame_id']) or not (
                np.all(np.isfinite(target)) and np.hypot(*target[:2]) > 0):
            self.get_logger().warn(f'no plate for target {xyz} in frame '
                                   f"'{message.header.frame_id}'")
            return
        self.plate = target

    def on_duty_cycle(self, message) -> None:
        duty = message.data
        if not (math.isfinite(duty) and 0.0 <= duty <= 1.0):
            self.get_logger().warn(f'ignoring duty cycle {duty!r} (must be in [0, 1])')
            self.shots.count('rejected', 'invalid_duty_cycle')
            return
        try:
            shot = self.sim.kick(duty, self.now())
        except ValueError as error:
            self.get_logger().error(f'no kick: {error}')
            self.shots.count('rejected', 'no_kick')
            return
        self.shots.count('fired', 'ok')
        self.get_logger().info(f'kick: duty {duty:.4f}, lever {shot.lever_angle:.4f} rad, '
                               f'{shot.voltage:.1f} V, yaw {shot.aim_yaw:.4f} rad, '
                               f'speed {shot.speed:.2f} m/s')
        self._publish_shot(shot.ball_state)

    def _publish_shot(self, q0) -> None:
        kicked = self.get_clock().now()
        header = Header(stamp=kicked.to_msg(), frame_id=self.p['frame_id'])
        self.pub[topics.BALL_VELOCITY].publish(messages.twist_stamped(q0, header))
        trajectory = ball_path(q0, self.robot.ball)
        self.camera.on_shot(trajectory, kicked.nanoseconds)
        crossing = math.inf
        if self.plate is not None:
            normal = np.array([self.plate[0], self.plate[1], 0.0])
            crossing, state = plane_crossing(trajectory, self.plate, normal)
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
