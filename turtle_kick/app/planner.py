"""
The shot planner: the latest sensor values + a target -> robot commands (paper section IV).

Pure Python and numpy, no ROS: the ``kick_planner`` node feeds it messages and publishes what it
answers. A shot takes two steps, as the hardware needs them (section V-B names the lever angle
error and the capacitor voltage as the two biggest error sources, which the paper could not
correct):

1. :meth:`Planner.plan` - for a target and a number of bounces, the lever angle to command and
   the duty cycle the map predicts for it, with the ball offset from the handler's
   potentiometers and the capacitor voltage measured now.
2. :meth:`Planner.refine` - once the measured lever angle has settled, the duty cycle re-solved
   for the lever angle and capacitor voltage actually measured. This is what is fired.

Every answer is a :class:`ShotPlan` with a status and a reason; only ``ok`` carries commands.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import functools
import math

import numpy as np
from turtle_kick.model.ball.aim import AimLimits
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.map.air_defects import AirDefects
from turtle_kick.model.map.inversion import Inverter, Solution
from turtle_kick.model.map.static_map import StaticMap
from turtle_kick.model.robot import Robot
from turtle_kick.model.robot.handling import (
    ball_from_potentiometers_one,
    HandlerError,
    nominal_ball_position,
)

OK = 'ok'
NO_BALL = 'no_ball'
STALE_SENSORS = 'stale_sensors'
OUT_OF_REACH = 'out_of_reach'
INVALID_TARGET = 'invalid_target'
LEVER_NOT_SETTLED = 'lever_not_settled'
CAPACITOR_CHARGING = 'capacitor_charging'


@dataclass(frozen=True)
class PlannerSettings:
    """How fresh sensors must be and when the lever counts as settled."""

    max_sensor_age: float = 0.2          # s
    settle_tolerance: float = 0.005      # rad: spread of the measured angle over settle_time
    settle_time: float = 0.05            # s
    max_bounces: int = 3
    max_predicted_miss: float = 0.02     # m: a plan the map says misses by more is not fired
    # The first step keeps this much duty cycle and lever angle in hand for the second, so a
    # lever that settles 2 degrees off and a capacitor 5 % low can still be made up for.
    duty_reserve: float = 0.08
    lever_reserve: float = 0.05          # rad
    route: str = 'direct'
    # True: plan with the measured capacitor voltage and re-solve the duty cycle for the
    # measured lever angle before firing; False: the paper's way, the nominal voltage and the
    # first step's duty cycle. The sensor checks before a fire are the same either way.
    compensate: bool = True
    # A reduced map is reused while the ball offset and voltage move less than this.
    offset_resolution: float = 2e-4      # m
    voltage_resolution: float = 0.5      # V
    # The grid start and the air's defect table are shared over offsets and voltages this
    # close (they only pick where Newton starts): a new reduced map then costs ~0.2 ms.
    start_offset_resolution: float = 5e-3    # m
    start_voltage_resolution: float = 10.0   # V


@dataclass(frozen=True)
class ShotPlan:
    """The planner's answer. Commands and predictions are None unless ``status`` is ok."""

    status: str
    reason: str
    target: tuple[float, float, float]
    bounces: int
    lever_angle: float | None = None
    duty_cycle: float | None = None
    aim_yaw: float | None = None
    ball_state: np.ndarray | None = None
    time_of_arrival: float | None = None
    predicted_miss: float | None = None
    on_bound: tuple[str, ...] = ()
    ball_offset: tuple[float, float] | None = None
    capacitor_voltage: float | None = None

    @property
    def reachable(self) -> bool:
        return self.status == OK


@dataclass
class _Reading:
    value: object = None
    stamp: float = -np.inf


class Planner:
    """Holds the latest sensor values (with time stamps, in seconds) and the static map."""

    def __init__(self, static_map: StaticMap, robot: Robot = Robot(),
                 limits: AimLimits = AimLimits(), settings: PlannerSettings = PlannerSettings()):
        self.static_map, self.robot, self.limits, self.settings = (static_map, robot, limits,
                                                                   settings)
        self._potentiometers = _Reading()
        self._lever = _Reading()
        self._lever_history: deque = deque()   # (stamp, angle), the last settle_time of them
        # nominal until one arrives
        self._voltage = _Reading(robot.solenoid.nominal_voltage, np.inf)
        self._nominal = nominal_ball_position(robot.handler, robot.ball.radius)[:2].tolist()
        self._lower, self._upper = static_map.lower.tolist(), static_map.upper.tolist()
        self._inverters: dict = {}
        self._start_inverters: dict = {}           # the shared grid starts
        self._defect_tables: dict = {}             # their air defect tables, kept when learning
        self.correction_terms = np.zeros((3, 9))   # learned, added to the reduced map
        self._corrected = False                    # any term of it non-zero

    # -- sensors -------------------------------------------------------------------------------
    def set_potentiometers(self, left_volts: float, right_volts: float, stamp: float) -> None:
        self._potentiometers = _Reading((float(left_volts), float(right_volts)), stamp)

    def set_lever_angle(self, angle: float, stamp: float) -> None:
        self._lever = _Reading(float(angle), stamp)
        history = self._lever_history
        if history and stamp < history[-1][0]:
            history.clear()              # the clock went back (a restarted simulation, a bag)
        history.append((stamp, float(angle)))
        # Kept by time, not by count: any lever rate settles within any settle time.
        oldest = stamp - self.settings.settle_time
        while len(history) > 2 and history[1][0] <= oldest:
            history.popleft()

    def set_capacitor_voltage(self, volts: float, stamp: float) -> None:
        self._voltage = _Reading(float(volts), stamp)

    def lever_settled(self, now: float) -> bool:
        """Whether the measured lever angle stayed within the tolerance over the settle time."""
        window = [a for t, a in self._lever_history if now - self.settings.settle_time <= t <= now]
        if len(window) < 2 or self._age(self._lever, now) > self.settings.max_sensor_age:
            return False
        oldest = min(t for t, _ in self._lever_history if now - self.settings.settle_time <= t)
        covered = now - oldest >= 0.8 * self.settings.settle_time
        return covered and max(window) - min(window) <= self.settings.settle_tolerance

    def set_correction(self, terms) -> str:
        """
        Add a learned correction to the map's prediction in both steps (None: none).

        ``terms`` (3, 9): :meth:`OnlineCorrection.coefficients
        <turtle_kick.model.map.online_correction.OnlineCorrection.coefficients>`. A non-finite
        or misshapen one is refused (the previous one stays): returns why, or ''. A new one
        rebuilds the corrected map's grid start for the latest sensor values at once (~1 ms),
        so that the next target's plan finds it ready.
        """
        terms = np.zeros((3, 9)) if terms is None else np.asarray(terms, dtype=float)
        if terms.shape != (3, 9) or not np.all(np.isfinite(terms)):
            return 'a non-finite or misshapen correction was refused'
        if not np.array_equal(terms, self.correction_terms):
            self.correction_terms = terms.copy()
            self._corrected = bool(np.any(terms))
            self._inverters.clear()
            self._start_inverters.clear()
            if self._potentiometers.value is not None:
                self._prepare(*self.measured_state())
        return ''

    def _prepare(self, offset, voltage, problem) -> None:
        """Build the inverter of a measured state now, if the sensors allow a shot at all."""
        if problem is None:
            try:
                self._inverter(offset, voltage)
            except ValueError:           # e.g. a map below the floor: the next plan says so
                pass

    # -- planning ------------------------------------------------------------------------------
    def plan(self, target, bounces: int, now: float, start=None) -> ShotPlan:
        """
        Step 1: lever angle and duty cycle for ``target`` (base_link, m) after ``bounces``.

        ``start`` (duty cycle, lever angle): Newton's start instead of the grid's (the answer
        for a nearby target: :meth:`Inverter.solve <turtle_kick.model.map.inversion.Inverter.\
solve>`).
        """
        checked = self._target_and_sensors(target, bounces, now)
        if isinstance(checked, ShotPlan):
            return checked
        checked, offset, voltage = checked
        try:
            solution, reason = self._inverter(offset, voltage).solve(
                checked, bounces, self.settings.route, start=start)
        except ValueError as error:          # e.g. a corrected map that starts below the floor
            solution, reason = None, f'the map gives no valid ball state: {error}'
        return self._answer(checked, bounces, solution, reason, offset, voltage)

    def refine(self, plan: ShotPlan, now: float) -> ShotPlan:
        """
        Step 2, the last word before a fire: the sensor checks, then the duty cycle.

        Every fire passes the same checks, in either mode (:meth:`sensor_problem`, a settled
        lever within the map); with ``compensate`` the duty cycle is then re-solved for the
        lever angle and capacitor voltage measured now, without it the plan is fired as it is.
        """
        state = self._fire_state(plan, now)
        if isinstance(state, ShotPlan):
            return state
        offset, voltage, lever = state
        return self._solve_duty(plan.target, plan.bounces, lever, plan.duty_cycle, offset,
                                voltage, 'the measured lever angle')

    def refine_from_motion(self, plan: ShotPlan, now: float, target, launch, time: float,
                           tolerance: float) -> ShotPlan:
        """
        Step 2 of a shot from a moving robot: through ``target`` at the fire.

        Every check of :meth:`refine`, then the duty cycle, turn and time at which the path
        launched by ``launch`` (:meth:`plan_from_motion`) passes through ``target`` (the
        frame of the fire) at the measured lever angle, from ``plan``'s and ``time``
        (:meth:`Inverter.pass_from_motion <turtle_kick.model.map.inversion.Inverter.\
pass_from_motion>`). The answer's time of arrival is the pass's.
        """
        state = self._fire_state(plan, now)
        if isinstance(state, ShotPlan):
            return state
        offset, voltage, lever = state
        reason = 'no duty cycle reaches the target from the moving robot at the measured lever'
        try:
            solution = self._inverter(offset, voltage).pass_from_motion(
                lever, target, plan.bounces, launch, plan.duty_cycle, plan.aim_yaw, time,
                tolerance)
        except ValueError as error:
            solution, reason = None, f'the map gives no valid ball state: {error}'
        return self._answer(target, plan.bounces, solution, reason, offset, voltage)

    def first_step_at_lever(self, plan: ShotPlan, now: float, target, launch, time: float,
                            tolerance: float) -> ShotPlan | None:
        """
        Step 1 of a straight shot from a moving robot, at the lever angle of ``plan``.

        ``plan`` is the standing plan for a nearby target (where the robot's drift would carry
        ``target``); ``launch`` and ``time`` as for :meth:`plan_from_motion`. The path through
        ``target`` (the frame of the fire) from ``plan``'s inputs and turn, within
        ``tolerance`` [m] (:meth:`Inverter.first_step_at_lever <turtle_kick.model.map.\
inversion.Inverter.first_step_at_lever>`); the answer's time of arrival is the pass's. A
        rejection where the sensors forbid the shot, None where no such pass hits.
        """
        return self._step_from_motion(target, plan.bounces, now, lambda inverter, checked: (
            inverter.first_step_at_lever(plan.lever_angle, checked, launch, plan.duty_cycle,
                                         plan.aim_yaw, time, tolerance)))

    def _fire_state(self, plan: ShotPlan, now: float):
        """
        Return (ball offset, voltage, lever angle) for a fire now, or the ShotPlan instead.

        ``plan`` itself where it is not reachable or without ``compensate`` (fired as it is),
        a rejection where a check of :meth:`refine` fails.
        """
        if not plan.reachable:
            return plan
        problem = self.sensor_problem(plan.target, plan.bounces, now)
        if problem is not None:
            return problem
        if not self.lever_settled(now):
            return rejection(plan.target, plan.bounces, LEVER_NOT_SETTLED,
                             'the measured lever angle has not settled')
        offset, voltage = self._sensor_state(plan.target, plan.bounces, now)
        lever = self._lever.value
        low, high = self._lower[1], self._upper[1]
        if not low <= lever <= high:
            return rejection(plan.target, plan.bounces, OUT_OF_REACH,
                             f'measured lever angle {lever:.3f} rad is outside the map '
                             f'[{low:g}, {high:g}]')
        if not self.settings.compensate:
            return plan
        return offset, voltage, lever

    def desired_state(self, target, bounces: int):
        """
        Return the paper's q0* for ``target`` by the measured sensors, None if they forbid a shot.

        :meth:`Inverter.desired_state <turtle_kick.model.map.inversion.Inverter.desired_state>`:
        the airless aim from the ball turned to face the target, with its time of arrival.
        """
        offset, voltage, problem = self.measured_state()
        if problem is not None:
            return None
        return self._inverter(offset, voltage).desired_state(tuple(map(float, target)), bounces)

    def plan_at_lever(self, target, bounces: int, lever_angle: float, duty_cycle: float,
                      now: float) -> ShotPlan:
        """
        Step 1 for a lever angle given: the duty cycle (Newton from ``duty_cycle``) and yaw.

        The shot from a moving robot (:mod:`turtle_kick.app.moving_shot`) holds the lever where
        the standing rule's free variable would jump between two arcs.
        """
        checked = self._target_and_sensors(target, bounces, now)
        if isinstance(checked, ShotPlan):
            return checked
        return self._solve_duty(checked[0], bounces, lever_angle, duty_cycle, *checked[1:],
                                f'lever angle {lever_angle:.3f} rad')

    def plan_from_motion(self, target, bounces: int, now: float, launch, drift, time: float,
                         tolerance: float) -> ShotPlan | None:
        """
        Step 1 of a shot after a bounce from a moving robot, by the standing rule's arc.

        ``launch(kick) -> state`` adds the robot's motion to the kick (9 floats, after the
        turn); Newton starts from the grid start for T - ``drift`` t (the robot's straight
        drift, horizontal [m/s], over the flight's time t, first ``time``) and stops within
        ``tolerance`` [m] (:meth:`Inverter.first_step_from_motion <turtle_kick.model.map.\
inversion.Inverter.first_step_from_motion>`): the apex of arc k on the target, or the path
        through it at the lowest-speed launch's vertical velocity. The answer's time of arrival
        is the apex's (the pass's). None where it gives no answer (the caller's own solver
        decides).
        """
        return self._step_from_motion(target, bounces, now, lambda inverter, checked: (
            inverter.first_step_from_motion(checked, bounces, launch, tolerance, drift, time)))

    def _step_from_motion(self, target, bounces: int, now: float, solve) -> ShotPlan | None:
        """
        Return step 1 from a moving robot by ``solve(inverter, target) -> Solution | None``.

        The checks of :meth:`plan` first (their rejection is the answer); None where ``solve``
        has no answer.
        """
        checked = self._target_and_sensors(target, bounces, now)
        if isinstance(checked, ShotPlan):
            return checked
        target, offset, voltage = checked
        try:
            solution = solve(self._inverter(offset, voltage), target)
        except ValueError as error:
            return self._answer(target, bounces, None,
                                f'the map gives no valid ball state: {error}', offset, voltage)
        if solution is None:
            return None
        return self._answer(target, bounces, solution, '', offset, voltage)

    def _target_and_sensors(self, target, bounces: int, now: float):
        """Return (the checked target, ball offset, voltage), or the ShotPlan that rejects."""
        checked = self._check_target(target, bounces)
        if isinstance(checked, ShotPlan):
            return checked
        state = self._sensor_state(checked, bounces, now)
        return state if isinstance(state, ShotPlan) else (checked, *state)

    def _solve_duty(self, target, bounces, lever, duty, offset, voltage, which) -> ShotPlan:
        reason = f'no duty cycle reaches the target at {which}'
        try:
            solution = self._inverter(offset, voltage).solve_duty(
                lever, np.array(target), bounces, duty)
        except ValueError as error:
            solution, reason = None, f'the map gives no valid ball state: {error}'
        return self._answer(target, bounces, solution, reason, offset, voltage)

    def sensor_problem(self, target, bounces: int, now: float) -> ShotPlan | None:
        """
        Why the sensors forbid a shot now (a rejection naming the sensor), or None.

        The potentiometers and the capacitor voltage as for :meth:`plan`, and the measured
        lever angle, all no older than ``max_sensor_age``.
        """
        state = self._sensor_state(target, bounces, now)
        if isinstance(state, ShotPlan):
            return state
        return self._stale(self._lever, 'lever angle', target, bounces, now)

    # -- helpers -------------------------------------------------------------------------------
    @staticmethod
    def _age(reading: _Reading, now: float) -> float:
        return 0.0 if reading.stamp == np.inf else now - reading.stamp

    def _check_target(self, target, bounces):
        """Return the target as 3 floats, or a rejection (in floats: on every plan's path)."""
        values = target_coordinates(target)
        if len(values) != 3:
            return rejection((np.nan,) * 3, bounces, INVALID_TARGET,
                             'a target has 3 coordinates')
        if not all(map(math.isfinite, values)):
            return rejection(values, bounces, INVALID_TARGET,
                             'target coordinates must be finite')
        if (not isinstance(bounces, (int, np.integer))
                or not 0 <= bounces <= self.settings.max_bounces):
            return rejection(values, bounces, INVALID_TARGET,
                             'bounces must be a whole number in '
                             f'[0, {self.settings.max_bounces}]')
        if values[0] == values[1] == 0:
            return rejection(values, bounces, OUT_OF_REACH, 'target straight above the robot '
                             '(x = y = 0): no direction to kick in')
        if values[0] <= 0:
            return rejection(values, bounces, OUT_OF_REACH,
                             'target behind the robot' if values[0] < 0 else
                             'target beside the robot (x = 0), not in front of it')
        return values

    def _stale(self, reading: _Reading, name: str, target, bounces, now) -> ShotPlan | None:
        """Return a stale_sensors rejection naming the sensor and its age, None if fresh."""
        max_age = self.settings.max_sensor_age
        if reading.value is None:
            return rejection(target, bounces, STALE_SENSORS, f'no {name} reading received yet')
        age = self._age(reading, now)
        if age > max_age:
            return rejection(target, bounces, STALE_SENSORS,
                             f'{name} reading {age:.2f} s old (older than {max_age:g} s)')
        return None

    def _sensor_state(self, target, bounces, now):
        """(ball offset, capacitor voltage to plan with) from fresh sensors, or a rejection."""
        for reading, name in ((self._potentiometers, 'potentiometer'),
                              (self._voltage, 'capacitor voltage')):
            stale = self._stale(reading, name, target, bounces, now)
            if stale is not None:
                return stale
        offset, voltage, problem = self.measured_state()
        if problem is not None:
            return rejection(target, bounces, *problem)
        return offset, voltage

    def measured_state(self):
        """
        Return what the latest potentiometer and capacitor readings say to plan with.

        That is (ball offset, voltage, None), or (None, None, (status, reason)) if they forbid
        a shot.
        """
        offset = self._ball_offset(self._potentiometers.value)
        if isinstance(offset, str):
            return None, None, (NO_BALL, offset)
        lower, upper = self._lower, self._upper
        for index, name in ((2, 'ball offset x'), (3, 'ball offset y')):
            value = offset[index - 2]
            if not lower[index] - 1e-4 <= value <= upper[index] + 1e-4:
                return None, None, (OUT_OF_REACH, f'{name} {value * 1000:.1f} mm is outside '
                                    'the map')
        voltage = self._voltage.value
        if voltage < lower[4]:
            return None, None, (CAPACITOR_CHARGING, f'capacitor voltage {voltage:.1f} V is '
                                f'below the map {lower[4]:g} V: recharging, not ready yet')
        if voltage > upper[4]:
            return None, None, (OUT_OF_REACH, f'capacitor voltage {voltage:.1f} V is outside '
                                f'the map [{lower[4]:g}, {upper[4]:g}] V')
        if not self.settings.compensate:
            voltage = self.robot.solenoid.nominal_voltage
        offset = tuple(min(max(v, lo), hi) for v, lo, hi in zip(offset, lower[2:4], upper[2:4]))
        return offset, voltage, None

    @functools.lru_cache(maxsize=64)
    def _ball_offset(self, volts):
        """
        Return the ball offset (2 floats) from the nominal position for potentiometer volts.

        If there is no ball, return why instead (eq. 18).
        """
        try:
            centre = ball_from_potentiometers_one(self.robot.handler, self.robot.ball.radius,
                                                  *volts)
        except HandlerError as error:
            return str(error)
        return (centre[0] - self._nominal[0], centre[1] - self._nominal[1])

    def _inverter(self, offset, voltage) -> Inverter:
        s = self.settings
        key, snapped = _snap(offset, voltage, s.offset_resolution, s.voltage_resolution)
        inverter = self._inverters.get(key)
        if inverter is None:
            if len(self._inverters) > 64:
                self._inverters.clear()
            reduced = self.static_map.reduce(*snapped)
            if self._corrected:
                reduced = reduced.corrected(self.correction_terms)
            inverter = Inverter(reduced, self.robot.ball, self.limits,
                                reserve=(s.duty_reserve, s.lever_reserve),
                                start_from=self._start_inverter(offset, voltage))
            self._inverters[key] = inverter
        return inverter

    def _start_inverter(self, offset, voltage) -> Inverter:
        """
        Return the inverter whose grid start the reduced maps near (offset, voltage) share.

        Its grid follows the learned correction (a new correction rebuilds it, ~1 ms); its
        air defect table, the costly part (~25 ms), is the uncorrected map's and is kept.
        """
        s = self.settings
        key, snapped = _snap(offset, voltage, s.start_offset_resolution,
                             s.start_voltage_resolution)
        inverter = self._start_inverters.get(key)
        if inverter is None:
            for cache in (self._start_inverters, self._defect_tables):
                if len(cache) > 64:
                    cache.clear()
            reduced = self.static_map.reduce(*snapped)
            defects = self._defect_tables.get(key)
            if defects is None and self.robot.ball.in_air:
                defects = self._defect_tables[key] = AirDefects(reduced, self.robot.ball)
            if self._corrected:
                reduced = reduced.corrected(self.correction_terms)
            inverter = Inverter(reduced, self.robot.ball, self.limits,
                                reserve=(s.duty_reserve, s.lever_reserve), defects=defects)
            self._start_inverters[key] = inverter
        return inverter

    def _answer(self, target, bounces, solution: Solution | None, reason, offset,
                voltage) -> ShotPlan:
        base = {'target': tuple(float(v) for v in target), 'bounces': int(bounces),
                'ball_offset': (float(offset[0]), float(offset[1])),
                'capacitor_voltage': float(voltage)}
        learned = ' with the learned correction' if self._corrected else ''
        if solution is None:
            return ShotPlan(OUT_OF_REACH, reason + learned, **base)
        inputs = (solution.duty_cycle, solution.lever_angle)
        if not (all(lo <= v <= hi for v, lo, hi in zip(inputs, self._lower, self._upper))
                and all(map(math.isfinite, solution.ball_state.tolist()))):
            return ShotPlan(OUT_OF_REACH, f'no finite input in U reaches the target{learned}',
                            **base)
        if solution.miss > self.settings.max_predicted_miss:
            bound = f' ({", ".join(solution.on_bound)} at its limit)' if solution.on_bound else ''
            return ShotPlan(OUT_OF_REACH,
                            f'the best input in U misses by {100 * solution.miss:.1f} cm'
                            f'{bound}{learned}', **base)
        return ShotPlan(OK, '', lever_angle=solution.lever_angle, duty_cycle=solution.duty_cycle,
                        aim_yaw=solution.aim_yaw, ball_state=solution.ball_state,
                        time_of_arrival=solution.time_of_arrival,
                        predicted_miss=solution.miss, on_bound=solution.on_bound, **base)


def rejection(target, bounces, status: str, reason: str) -> ShotPlan:
    """Return the plan that rejects ``target`` at ``bounces`` with ``status`` and ``reason``."""
    shown = tuple(float(v) for v in target) if len(target) == 3 else (np.nan,) * 3
    return ShotPlan(status, reason, shown,
                    int(bounces) if isinstance(bounces, (int, np.integer)) else -1)


def target_coordinates(target) -> tuple[float, ...]:
    """
    Return the numbers of ``target`` as floats, () if it is not numbers.

    A flat tuple or list (the node's and the command line's) in floats; anything else, arrays
    and nested sequences, flattened by numpy. Other iterables (a string, a set) are not
    coordinates.
    """
    if type(target) in (tuple, list):
        try:
            return tuple(map(float, target))
        except (TypeError, ValueError):      # nested, or not numbers: numpy decides
            pass
    try:
        return tuple(np.asarray(target, dtype=float).ravel().tolist())
    except (TypeError, ValueError):
        return ()


def _snap(offset, voltage: float, offset_step: float, voltage_step: float):
    """Return the grid cell (3 ints) of (offset, voltage) and its centre (x, y, voltage)."""
    key = (round(offset[0] / offset_step), round(offset[1] / offset_step),
           round(voltage / voltage_step))
    return key, (key[0] * offset_step, key[1] * offset_step, key[2] * voltage_step)


def predicted_path(plan: ShotPlan, ball, samples: int = 120, after_target: float = 0.3):
    """
    Sample the path of a planned shot up to shortly after the target.

    Returns ``(times (M,), states (M, 9), bounces (B, 3))`` with the bounce positions before
    the end.
    """
    trajectory = ball_path(plan.ball_state, ball)
    end = plan.time_of_arrival + after_target
    times = np.linspace(0.0, end, samples)
    k = np.arange(1, plan.bounces + 2)
    bounce_times = trajectory.bounce_time(k)
    bounce_times = bounce_times[bounce_times <= end]
    bounces = trajectory.states_at(bounce_times)[:, :3] if bounce_times.size else np.zeros((0, 3))
    return times, trajectory.states_at(times), bounces
