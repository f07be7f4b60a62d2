"""
A shot at a goal for kick_planner: the opponents' readings, the choice, the plan (no ROS).

:class:`GoalShots` holds the latest keeper and obstacle readings with their stamps and answers
a goal request (its pose in base_link, at ``now``) with a
:class:`~turtle_kick.app.planner.ShotPlan`: the :class:`~turtle_kick.app.shooting.ShotChooser`
decides for the ball offset and capacitor voltage the planner measures now; when it shoots, the
plan is the planner's own first step of the chosen shot (:meth:`Planner.plan_at_lever
<turtle_kick.app.planner.Planner.plan_at_lever>` at the chosen lever angle, so the branch
stays and the planner's inverse, not the chooser's grid, sets the duty cycle and yaw), else a
rejection with the decision's code and reason. The shot sequence aims, refines and fires it
like any target (:meth:`ShotSequence.accept <turtle_kick.app.shot_sequence.ShotSequence.accept>`
``plan_with``); :meth:`GoalShots.values` gives the statuses of that shot the decision's chance,
branch and best alternative.

Refused, never shot: stale or missing sensors (the planner's own check), a non-finite goal or
opponent (a NaN keeper is a keeper somewhere, not no keeper), a goal behind the robot or facing
away, a keeper or obstacle reading older than ``max_age``, a best chance below ``min_chance``.
Right before the fire :meth:`GoalShots.stale` is asked again: a keeper or obstacle feed that
fell silent while the lever moved aborts the shot.
"""
from __future__ import annotations

import math

import numpy as np
from turtle_kick.app.planner import Planner, ShotPlan
from turtle_kick.app.shooting import Decision, Opponents, ShotChooser, STALE_OPPONENTS
from turtle_kick.model.shooting.goal import GoalPose

GOAL_REQUEST = 'goal'


def goal_target(pose: GoalPose) -> tuple[float, float, float]:
    """Return the goal mouth's centre on the floor: the target a refused request names."""
    return (float(pose.x), float(pose.y), 0.0)


class GoalShots:
    """The opponents seen and the shot choice of one kick_planner."""

    def __init__(self, planner: Planner, chooser: ShotChooser):
        self.planner, self.chooser = planner, chooser
        self.keeper: tuple[float, float] | None = None
        self.keeper_stamp = math.inf
        self.obstacles: tuple[tuple[float, float], ...] = ()
        self.obstacles_stamp = math.inf
        self.shot: tuple[tuple, dict] | None = None    # (target, status values) of the last
        self.decision: Decision | None = None           # the last request's decision
        self.requested = False                           # a goal shot was asked for

    def set_keeper(self, xy, stamp: float) -> None:
        """Take a keeper reading (x, y) [m] in base_link at ``stamp`` [s]; NaN is kept."""
        self.keeper, self.keeper_stamp = (float(xy[0]), float(xy[1])), float(stamp)

    def set_obstacles(self, xys, stamp: float) -> None:
        """Take the other robots' positions (K, 2) [m] at ``stamp`` [s] (K = 0: none)."""
        self.obstacles = tuple((float(x), float(y)) for x, y in xys)
        self.obstacles_stamp = float(stamp)

    def opponents(self) -> Opponents:
        return Opponents(self.keeper, self.keeper_stamp if self.keeper is not None else math.inf,
                         self.obstacles, self.obstacles_stamp if self.obstacles else math.inf)

    def stale(self, now: float) -> tuple[str, str] | None:
        """Return why the opponents' readings forbid a fire at ``now`` (code, reason), or None."""
        max_age = self.chooser.settings.max_age
        for seen, stamp, name in ((self.keeper is not None, self.keeper_stamp, 'keeper'),
                                  (bool(self.obstacles), self.obstacles_stamp, 'obstacles')):
            if seen and not now - stamp <= max_age:
                return STALE_OPPONENTS, (f'{name} reading {now - stamp:.2f} s old (older than '
                                         f'{max_age:g} s)')
        return None

    def request(self, pose: GoalPose, now: float, residuals=None, expected=()) -> ShotPlan:
        """
        Answer a goal request at ``pose`` (base_link) at ``now`` [s] with a plan or a rejection.

        ``expected`` names the readings ('keeper', 'obstacles') that someone publishes: one of
        them never received refuses the request (it is not "no keeper"). A rejection names the
        goal mouth's centre (:func:`goal_target`) as its target.
        """
        target = goal_target(pose)
        self.shot, self.decision, self.requested = None, None, True
        for name, stamp in (('keeper', self.keeper_stamp), ('obstacles', self.obstacles_stamp)):
            if name in expected and stamp == math.inf:
                return ShotPlan(STALE_OPPONENTS, f'no {name} reading received yet', target, 0)
        problem = self.planner.sensor_problem(target, 0, now)
        if problem is not None:
            return problem
        offset, voltage, problem = self.planner.measured_state()
        if problem is not None:
            return ShotPlan(*problem, target, 0)
        self.chooser.set_correction(self.planner.correction_terms)
        decision = self.decision = self.chooser.choose(pose, offset, voltage, self.opponents(),
                                                       now, residuals)
        if not decision.shoot:
            self.shot = (target, decision_values(decision))
            return ShotPlan(decision.status, decision.reason, target, 0)
        chosen = decision.chosen
        plan = self.planner.plan_at_lever(chosen.target, chosen.bounces, chosen.lever_angle,
                                          chosen.duty_cycle, now)
        self.shot = (plan.target if plan.reachable else target, decision_values(decision))
        return plan

    def prepare(self, offset, voltage: float) -> bool:
        """
        Fly the chooser's grid for a sensor state with the learned correction now.

        ``offset`` (x, y) [m] and ``voltage`` [V]: the state the next request is expected in
        (kick_planner: the last fired shot's, taken with the capacitor charged). Only where
        goal shots are asked for (a request came before): the first decision after a new
        correction then finds the grid ready (~0.1 s in air that it would take otherwise).
        Returns whether it flew one (or found it ready).
        """
        if not self.requested:
            return False
        self.chooser.set_correction(self.planner.correction_terms)
        self.chooser.grid((float(offset[0]), float(offset[1])), float(voltage))
        return True

    def values(self, target) -> dict:
        """Return the status values of the goal shot at ``target`` (empty for another target)."""
        if self.shot is None or target is None or not np.array_equal(
                np.asarray(self.shot[0], dtype=float), np.asarray(target, dtype=float)):
            return {}
        return self.shot[1]


def decision_values(decision: Decision) -> dict:
    """Return the flat status values of a decision: request, chance, branch, best alternative."""
    values = {'request': GOAL_REQUEST, 'best_chance': decision.best_chance,
              'spread': decision.spread_source}
    chosen = decision.chosen
    if chosen is not None:
        values.update(chosen_target=chosen.target, branch=chosen.branch, chance=chosen.chance,
                      chance_error=chosen.chance_error)
    if decision.alternatives:
        best = decision.alternatives[0]
        values['alternative'] = {'target': best.target, 'bounces': best.bounces,
                                 'branch': best.branch, 'chance': best.chance}
    return values
