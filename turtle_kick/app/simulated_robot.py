"""
The simulated robot of kicker_sim: lever, capacitor, coil, ball handler and the kick (no ROS).

* the lever: first order towards the commanded angle plus its error, time constant
  ``lever_time_constant``, kept within the robot's lever range; its error grows by
  ``lever_drift`` per shot plus a random walk of ``lever_wander`` per shot;
* the capacitor: charged to nominal * (1 + ``capacitor_voltage_error``) * (1 + spread), the
  spread drawn per recharge (standard deviation ``capacitor_spread``); a kick empties it and it
  recharges with ``recharge_time_constant``;
* the coil: it sees the capacitor voltage times (1 + ``coil_drift`` * shots) and
  (1 + ``coil_step``) from shot ``coil_step_shot`` on (:meth:`SimulatedRobot.coil_factor`);
* the ball handler: a ball at ``ball_offset`` from the centred, retracted position, read as
  the two potentiometer voltages (noise ``potentiometer_noise``);
* the robot's heading controller, as a stand-in: the latest aim yaw turns the next kick (once);
* the kick: :func:`turtle_kick.model.robot.kicker.kick` with the true lever angle and coil
  voltage of that instant;
* the robot's planar motion (:class:`RobotMotion`, doc/moving.md): a twist in ``base_link`` that
  follows its command within acceleration limits, the pose in ``odom``, and the ball launched
  from the moving robot (:func:`~turtle_kick.model.robot.motion.launch_state`).

Each noise source draws from its own stream seeded from ``seed``: the n-th lever sample and
the n-th charge level do not depend on how often, or when, the others are drawn.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.robot import Robot
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.robot.kicker import kick
from turtle_kick.model.robot.motion import launch_state, predict_pose, to_world_frame, \
    world_velocity

#: The noise sources, in the order their streams are spawned from the seed.
NOISE = ('lever_noise', 'potentiometer_noise', 'capacitor_spread', 'lever_wander')


@dataclass(frozen=True)
class RobotErrors:
    """What the simulated robot does differently from its model (kicker_sim's parameters)."""

    lever_time_constant: float = 0.05      # s (0: instant)
    lever_error: float = 0.0               # rad
    lever_noise: float = 0.0               # rad, standard deviation of a measurement
    initial_lever_angle: float = 0.0       # rad
    ball_offset_x: float = 0.0             # m, forward
    ball_offset_y: float = 0.0             # m, left
    potentiometer_noise: float = 0.0       # V, standard deviation
    capacitor_voltage_error: float = 0.0   # relative
    capacitor_spread: float = 0.0          # relative standard deviation per recharge
    recharge_time_constant: float = 0.5    # s
    seed: int = 0
    coil_drift: float = 0.0                # relative, per shot
    coil_step: float = 0.0                 # relative, from coil_step_shot on
    coil_step_shot: int = 0                # the first shot (from 1) with the step; 0: none
    lever_drift: float = 0.0               # rad per shot
    lever_wander: float = 0.0              # rad, standard deviation per shot


@dataclass(frozen=True)
class Kick:
    """A kick: the ball's initial state (turned by the aim yaw) and what made it."""

    ball_state: np.ndarray   # [9] x y z vx vy vz wx wy wz
    duty_cycle: float
    lever_angle: float       # rad, true
    voltage: float           # V, the capacitor's
    aim_yaw: float           # rad
    speed: float             # m/s


class SimulatedRobot:
    """
    The true robot as kicker_sim simulates it, at times ``now`` (s) given by the caller.

    Raises ValueError or :class:`~turtle_kick.model.robot.handling.HandlerError` for a ball
    offset the handler cannot hold.
    """

    def __init__(self, robot: Robot, errors: RobotErrors, now: float):
        self.robot, self.errors = robot, errors
        self.ball_offset = (errors.ball_offset_x, errors.ball_offset_y)
        robot.inputs.check(ball_offset_x=self.ball_offset[0], ball_offset_y=self.ball_offset[1])
        self.potentiometers = [float(v) for v in potentiometers_from_offset(
            robot.handler, robot.ball.radius, self.ball_offset)]
        self.rng = dict(zip(NOISE, (np.random.default_rng(s) for s in
                                    np.random.SeedSequence(errors.seed).spawn(len(NOISE)))))
        self.lever_range = robot.inputs.lever_angle
        self.lever = self.lever_command = float(np.clip(errors.initial_lever_angle,
                                                        *self.lever_range))
        self.charged = self._charge_level()
        self.kicked_at = None                 # a kick empties the capacitor
        self.updated = now
        self.aim_yaw = 0.0
        self.lever_walk = 0.0                 # drift: the lever's random walk over the shots
        self.kicks = 0

    def _charge_level(self) -> float:
        nominal = self.robot.solenoid.nominal_voltage * (1 + self.errors.capacitor_voltage_error)
        spread = self._noise('capacitor_spread')
        return float(np.clip(nominal * (1 + spread), *self.robot.inputs.capacitor_voltage))

    def _noise(self, name: str) -> float:
        """Return a normal draw of source ``name`` (0 if its standard deviation is 0)."""
        sigma = getattr(self.errors, name)
        return float(self.rng[name].normal(0.0, sigma)) if sigma else 0.0

    def advance(self, now: float) -> None:
        """Move the lever towards its command from the last update to ``now``."""
        errors = self.errors
        dt, self.updated = max(now - self.updated, 0.0), now
        error = errors.lever_error + errors.lever_drift * self.kicks + self.lever_walk
        goal = float(np.clip(self.lever_command + error, *self.lever_range))
        tau = errors.lever_time_constant
        self.lever = goal + (self.lever - goal) * (math.exp(-dt / tau) if tau > 0 else 0.0)

    def command_lever(self, angle: float, now: float) -> None:
        """Command the lever to ``angle`` [rad] (clipped to its range) from ``now`` on."""
        self.advance(now)
        self.lever_command = float(np.clip(angle, *self.lever_range))

    def lever_reading(self, now: float) -> float:
        """Return the measured lever angle at ``now`` (with its noise)."""
        self.advance(now)
        return self.lever + self._noise('lever_noise')

    def potentiometer_readings(self) -> list[float]:
        """Return the left and right potentiometer voltages (with their noise)."""
        return [volts + self._noise('potentiometer_noise') for volts in self.potentiometers]

    def capacitor_voltage(self, now: float) -> float:
        """Charged, or recharging from 0 V since the last kick."""
        if self.kicked_at is None:
            return self.charged
        elapsed = now - self.kicked_at
        return self.charged * -math.expm1(-elapsed / self.errors.recharge_time_constant)

    def coil_factor(self) -> float:
        """Return what the coil makes of the capacitor voltage at the next shot (drift, step)."""
        fired, step_shot = self.kicks, self.errors.coil_step_shot
        stepped = 0 < step_shot <= fired + 1
        return (1 + self.errors.coil_drift * fired) * (1 + (self.errors.coil_step if stepped
                                                            else 0))

    def kick(self, duty: float, now: float) -> Kick:
        """
        Kick with ``duty`` at ``now``: empty the capacitor, draw the next charge and lever walk.

        Raises ValueError (and no kick happens) when the model cannot kick with these inputs.
        """
        self.advance(now)
        voltage = self.capacitor_voltage(now)
        shot = kick(self.robot, duty, self.lever, *self.ball_offset, voltage * self.coil_factor())
        done = Kick(rotate(shot.ball_state, self.aim_yaw), duty, self.lever, voltage,
                    self.aim_yaw, float(shot.speed))
        self.kicks += 1
        self.aim_yaw = 0.0
        self.kicked_at, self.charged = now, self._charge_level()
        self.lever_walk += self._noise('lever_wander')
        return done


class RobotMotion:
    """
    The robot's pose (x, y, yaw) in odom and twist (v_x, v_y, omega) in base_link over time.

    The twist moves towards its command with the linear acceleration (the norm of the change
    of (v_x, v_y)) at most ``linear_acceleration`` [m/s^2] and the yaw acceleration at most
    ``angular_acceleration`` [rad/s^2]. A constant twist moves the pose exactly
    (:func:`~turtle_kick.model.robot.motion.predict_pose`, the planner's prediction; the planner
    runs its float twin, equal to rounding); while
    it ramps, in steps of at most ``step`` [s] with the mean twist of each step (exact for a
    straight ramp: the velocity is linear in time).
    """

    def __init__(self, twist, linear_acceleration: float, angular_acceleration: float,
                 now: float, step: float = 1e-3):
        self.pose = np.zeros(3)
        self.twist = np.array(twist, dtype=float).reshape(3)
        self.command = self.twist.copy()
        self.limits = (float(linear_acceleration), float(angular_acceleration))
        self.step, self.updated = step, now

    def command_twist(self, twist, now: float) -> None:
        """Drive towards ``twist`` (v_x, v_y, omega) in base_link from ``now`` on."""
        self.advance(now)
        self.command = np.array(twist, dtype=float).reshape(3)

    def advance(self, now: float) -> None:
        """Move the robot from the last update to ``now``."""
        dt, self.updated = max(now - self.updated, 0.0), max(now, self.updated)
        while dt > 0.0:
            if np.array_equal(self.twist, self.command):
                self.pose = predict_pose(self.pose, self.twist, dt)
                return
            h = min(dt, self.step)
            ramped = self._ramped(h)
            self.pose = predict_pose(self.pose, 0.5 * (self.twist + ramped), h)
            self.twist, dt = ramped, dt - h

    def _ramped(self, h: float) -> np.ndarray:
        """Return the twist after ``h`` s of ramping towards the command within the limits."""
        change = self.command - self.twist
        linear, angular = self.limits[0] * h, self.limits[1] * h
        size = math.hypot(change[0], change[1])
        if size > linear:
            change[:2] *= linear / size
        change[2] = float(np.clip(change[2], -angular, angular))
        ramped = self.twist + change
        return np.where(np.abs(self.command - ramped) < 1e-12, self.command, ramped)

    def state(self, now: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the pose and twist at ``now`` (copies)."""
        self.advance(now)
        return self.pose.copy(), self.twist.copy()

    def pose_at(self, time: float) -> np.ndarray:
        """Return the pose at ``time``, before the last update under the twist of that update."""
        return predict_pose(self.pose, self.twist, time - self.updated)

    def to_world(self, points, time: float) -> np.ndarray:
        """Return points (..., 3) given in base_link at ``time`` in odom."""
        return to_world_frame(points, self.pose_at(time))

    def launch(self, ball_state, now: float) -> np.ndarray:
        """Return the kick's ``ball_state`` (9,) (base_link, aim turn included) in odom."""
        pose, twist = self.state(now)
        return launch_state(ball_state, pose, world_velocity(pose, twist), twist[2])
