"""
The shot sequence of kick_planner: target -> lever command -> fire -> cooldown (no ROS).

``idle`` --:meth:`ShotSequence.accept`--> ``aiming`` (a :class:`Command`: the lever to the
plan's angle). Each :meth:`ShotSequence.tick` then checks the sensors (a problem aborts at
once, naming it) and whether the measured lever angle is within ``lever_tolerance`` of the
command and has settled (:meth:`Planner.lever_settled`) ``settle_time`` after the command; then
the plan is refined for the lever angle and capacitor voltage measured then and fired (a
:class:`Fire`, exactly one per shot), else after ``settle_timeout`` the shot is aborted
(an :class:`Abort`). A fire starts ``cooldown`` s in which targets are rejected; its end is a
:class:`Ready`. A new target while aiming replaces the pending shot; a rejected one cancels it.

Time comes in as arguments (``now``, s); the sequence never publishes: it returns decisions,
which the node turns into messages and logs. Each tick while aiming first asks ``refresh()``
to hand over the readings that have arrived but not been delivered yet (an executor that fell
behind or missed them), so a decision sees every reading that came, each as old as it is: a
reading is too old only when its sensor fell silent, not when the node did.

With a ``moving`` planner (:class:`~turtle_kick.app.moving_shot.MovingPlanner`, doc/moving.md) the
plan and the refine at the fire go through it (the target in its frame and stamp, the robot's
odometry); the pending shot is then its standing plan from the fire frame. The fire of a
moving robot's plan comes no earlier than the kick it was made for (its ``fire_time``, the
motion settings' ``fire_delay`` after the target: the lever angle was chosen for the pose
then; the kick is ``fire_latency`` after the fire), and it is refined for the pose
``fire_latency`` after the decision (when the kicker will kick). A shot planned by
``plan_with`` (at a goal: the chooser plans for a standing robot) is refused, and its fire
aborted, unless the odometry says the robot stands still; it is fired as a standing robot's.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Callable

import numpy as np
from turtle_kick.app.planner import LEVER_NOT_SETTLED, Planner, rejection, ShotPlan, STALE_SENSORS

IDLE, AIMING, COOLDOWN = 'idle', 'aiming', 'cooldown'
SHUTDOWN = 'shutdown'


@dataclass(frozen=True)
class SequenceSettings:
    """When the lever counts as arrived, how long it may take, and the cooldown after a fire."""

    bounces: int = 0                   # before the ball reaches the target
    lever_tolerance: float = 0.05      # rad: measured - commanded, to count as arrived
    settle_time: float = 0.05          # s after the command before a fire
    settle_timeout: float = 1.0        # s after the command before the shot is aborted
    cooldown: float = 2.0              # s after a fire in which targets are rejected
    fire_latency: float = 0.0          # s from the fire to the kick (the moving planner's)


@dataclass(frozen=True)
class Command:
    """Aim: move the lever to ``plan.lever_angle`` (``replaces``: a pending shot is dropped)."""

    plan: ShotPlan
    replaces: bool


@dataclass(frozen=True)
class Fire:
    """Fire ``duty`` for the refined ``plan`` at ``time`` (the lever measured: ``lever_angle``)."""

    plan: ShotPlan
    duty: float
    lever_angle: float
    lever_angle_cmd: float
    time: float


@dataclass(frozen=True)
class Abort:
    """The pending shot at ``target`` is given up: ``code`` and ``reason``."""

    target: tuple
    code: str
    reason: str


@dataclass(frozen=True)
class Rejected:
    """A target is refused (``reason`` says if it cancelled the pending shot)."""

    target: tuple
    code: str
    reason: str


@dataclass(frozen=True)
class Ready:
    """The cooldown is over: the capacitor is recharged."""


class ShotSequence:
    """
    The state of one shot at a time and its decisions, driven by targets and ticks.

    ``blocked()`` is asked right before a fire: a (code, reason) that forbids it, or None.
    ``refresh()`` hands the planner the readings that have arrived but not been delivered (True
    if any): at each tick while aiming, and before a stale reading rejects a target.
    ``moving``: plan and refine from the moving robot (its ``planner`` is ``planner``).
    """

    def __init__(self, planner: Planner, settings: SequenceSettings = SequenceSettings(),
                 blocked: Callable[[], tuple[str, str] | None] = lambda: None,
                 refresh: Callable[[], bool] = lambda: False, moving=None):
        self.planner, self.settings = planner, settings
        self.blocked, self.refresh, self.moving = blocked, refresh, moving
        self.state, self.pending, self.moving_plan = IDLE, None, None
        self.commanded_at = self.ready_at = 0.0
        self.waited = False                 # the lever arrived, the fire waits for its kick

    def accept(self, target, now: float, refusal: tuple[str, str] | None = None,
               frame: str = 'base_link', stamp: float | None = None,
               plan_with: Callable[[float], ShotPlan] | None = None) -> Command | Rejected:
        """
        Plan a shot at ``target`` or reject it.

        ``refusal`` is the caller's (code, reason) against the target message (its frame, its
        stamp, a second publisher): it rejects the target unless the cooldown already does.
        ``frame`` and ``stamp`` (None: now) are the target's, for the moving planner.
        ``plan_with(now)`` plans the shot instead of :meth:`Planner.plan` at the configured
        bounces (a shot at a goal: :mod:`turtle_kick.app.goal_shot`).
        """
        if self.state == COOLDOWN:
            return self._reject(target, COOLDOWN, f'cooling down for {self.ready_at - now:.2f} '
                                's more (capacitor recharging)')
        if refusal is not None:
            return self._reject(target, *refusal)
        if plan_with is not None and self.moving is not None:
            problem = self.moving.standing_problem(now)
            if problem is not None:
                return self._reject(target, *problem)
        self.moving_plan = None                 # _plan's sets it; a plan_with shot has none
        if plan_with is None:
            def plan_with(now):
                return self._plan(target, now, frame, stamp)
        plan = plan_with(now)
        if plan.status == STALE_SENSORS and self.refresh():
            plan = plan_with(now)
        if not plan.reachable:
            return self._reject(target, plan.status, plan.reason)
        replaces = self.state == AIMING
        self.state, self.pending, self.commanded_at = AIMING, plan, now
        self.waited = False
        return Command(plan, replaces)

    def tick(self, now: float, lever_angle: float | None) -> Fire | Abort | Ready | None:
        """Decide what the measured ``lever_angle`` at ``now`` means for the pending shot."""
        if self.state == COOLDOWN:
            if now < self.ready_at:
                return None
            self._finish(IDLE)
            return Ready()
        if self.state != AIMING:
            return None
        plan = self.pending
        self.refresh()
        problem = self.planner.sensor_problem(plan.target, plan.bounces, now)
        if problem is not None:         # a sensor died or the ball went: say which, at once
            return self._abort(plan.target, problem.status, problem.reason)
        arrived = self._lever_arrived(plan, now, lever_angle)
        if arrived and self._fire_due(now):
            return self._fire(self._refine(plan, now), now, lever_angle)
        self.waited |= arrived
        if not arrived and now - self.commanded_at > self.settings.settle_timeout:
            if self.waited:
                return self._abort(plan.target, LEVER_NOT_SETTLED,
                                   f'the measured lever angle left {plan.lever_angle:.4f} rad '
                                   'while the fire waited for its planned kick')
            return self._abort(plan.target, LEVER_NOT_SETTLED,
                               f'the measured lever angle did not settle at '
                               f'{plan.lever_angle:.4f} rad within '
                               f'{self.settings.settle_timeout:g} s')
        return None

    def stop(self) -> Abort | None:
        """Cancel the pending shot, if any, because the node stops."""
        if self.state != AIMING:
            return None
        return self._abort(self.pending.target, SHUTDOWN,
                           'the node is stopping; the pending shot is cancelled')

    def cancel(self) -> None:
        """Drop whatever is in progress (after an internal error): idle."""
        self._finish(IDLE)

    def _plan(self, target, now: float, frame: str, stamp: float | None) -> ShotPlan:
        if self.moving is None:
            return self.planner.plan(target, self.settings.bounces, now)
        self.moving_plan = self.moving.plan(target, self.settings.bounces, now, frame, stamp)
        return self.moving_plan.shot

    def _refine(self, plan: ShotPlan, now: float) -> ShotPlan:
        if self.moving_plan is None:
            problem = None if self.moving is None else self.moving.standing_problem(now)
            if problem is not None:               # a standing robot's shot: still standing?
                return rejection(plan.target, plan.bounces, *problem)
            return self.planner.refine(plan, now)
        return self.moving.refine(self.moving_plan, now, self.settings.fire_latency).shot

    def _lever_arrived(self, plan: ShotPlan, now: float, lever_angle: float | None) -> bool:
        return (now - self.commanded_at >= self.settings.settle_time
                and lever_angle is not None
                and abs(lever_angle - plan.lever_angle) <= self.settings.lever_tolerance
                and self.planner.lever_settled(now))

    def _fire_due(self, now: float) -> bool:
        """
        Whether a fire now kicks no earlier than the kick a moving robot's plan was made for.

        Always for a standing robot's plan (no motion, or without compensation: no fire time).
        """
        planned = self.moving_plan
        if (planned is None or not math.isfinite(planned.fire_time)
                or planned.fire_twist is None or not any(planned.fire_twist.tolist())):
            return True
        return now + self.settings.fire_latency >= planned.fire_time - 1e-9

    def _fire(self, refined: ShotPlan, now: float, lever_angle: float) -> Fire | Abort:
        if not refined.reachable:
            return self._abort(refined.target, refined.status, refined.reason)
        blocked = self.blocked()
        if blocked is not None:
            return self._abort(refined.target, *blocked)
        fire = Fire(refined, float(np.clip(refined.duty_cycle, 0.0, 1.0)), lever_angle,
                    self.pending.lever_angle, now)
        self.ready_at = now + self.settings.cooldown
        self._finish(COOLDOWN)
        return fire

    def _abort(self, target, code: str, reason: str) -> Abort:
        self._finish(IDLE)
        return Abort(target, code, reason)

    def _reject(self, target, code: str, reason: str) -> Rejected:
        if self.state == AIMING:
            self._finish(IDLE)
            reason += '; the pending shot is cancelled'
        return Rejected(target, code, reason)

    def _finish(self, state: str) -> None:
        self.state, self.pending = state, None
