"""
Shooting on the move (doc/moving.md): the standing planner's two steps, from a robot that drives.

:class:`MovingPlanner` wraps a :class:`~turtle_kick.app.planner.Planner` (which keeps the
kicker's sensors) and adds the robot's odometry (:meth:`MovingPlanner.set_odometry`: the pose
(x, y, yaw) of ``base_link`` in the world-fixed ``odom`` frame and the twist (v_x, v_y, omega)
in ``base_link``, as nav_msgs/Odometry carries them). A target is given in ``odom`` or, as for
the standing planner, in ``base_link`` at the target's stamp. The node wires it as: odometry
callback -> :meth:`~MovingPlanner.set_odometry`; target -> :meth:`~MovingPlanner.plan` (lever
command); lever settled -> :meth:`~MovingPlanner.refine` (aim yaw and fire); the commands are
those of :attr:`MovingPlan.shot`, and the target's plate in odom is :attr:`MovingPlan.target`
in the base_link of :attr:`MovingPlan.reference` (the world the simulated robot lives in
launches the ball with :func:`~turtle_kick.model.robot.motion.launch_state`).

The plan, in the frame F = base_link at the fire (before the aim turn; a fixed frame):

1. the pose at the fire under the constant twist (:func:`~turtle_kick.model.robot.motion.\
predict_pose_one`; step 1 at ``now + fire_delay``, step 2 at the fire), and the target T in F;
2. the ball leaves the moving robot with the kick plus the robot's velocity plus omega z x r
   (:func:`~turtle_kick.model.robot.motion.launch_state`), so its ground path G is the
   standing path S of the same kick moved by the drift D(t) = G(t) - S(t) (D = (v + omega z x
   r) t before the first bounce without air; after a bounce and in air the two paths are
   flown). The standing planner solved for a virtual target T' puts S(t') on T' at its time
   of arrival t'; the moving shot needs G(t') = T, that is the fixed point
   T' = T - D(t'(T')), solved by Broyden's method from the Jacobian I + a b^T (a = dD/dt at t',
   b = the standing path's horizontal velocity there / its square: a farther T' takes longer),
   in step 1 from the drift of the airless aim's kick for T (:meth:`MovingPlanner._aim_drift`).
   Where the standing rule's free variable jumps (the rising or the falling crossing, apex or
   fallback: t'(T') is discontinuous and the fixed point may lie in the jump), step 1 holds
   the lever angle of its best T' and solves for the duty cycle and heading alone
   (:meth:`Planner.plan_at_lever <turtle_kick.app.planner.Planner.plan_at_lever>`). A
   straight shot tries a shorter way first (:meth:`MovingPlanner._at_standing_lever`): one
   standing plan for the first T', then Newton on the duty cycle, the turn and the time
   through T at that plan's lever angle, as step 2 does at the measured one; the fixed point
   where that misses;
3. step 2, for the pose and twist measured now: Newton on the duty cycle, the turn and the
   time through T at the measured lever angle
   (:func:`~turtle_kick.model.map.moving_inverse.moving_pass`, from step 1's answer); where
   that has no answer, the same fixed point with the standing planner's second step for T'
   (the duty cycle and heading for the measured lever angle). A robot at rest (a zero twist)
   takes the standing second step itself.

Equivalently, the kick relative to the robot is the ground-frame state that reaches T minus
the robot's contribution, turned into the robot frame: the fixed point finds it through the
standing planner's direct route, so that it keeps that route's arc choice, spin coupling and
air model. A robot at rest has D = 0: T' = T, exactly the standing plan. Without
``compensate_motion`` the target is taken relative to the robot when planned and fired as the
standing planner would (the contrast of the accuracy check).

Guards (a rejection with the standing planner's ``stale_sensors`` / ``invalid_target`` /
``out_of_reach`` status and a reason naming the reading): no odometry yet, a pose or twist
that is not finite, odometry older than ``max_odometry_age`` at the plan or the fire, a twist
beyond ``max_speed`` / ``max_yaw_rate``, a target frame other than ``odom`` / ``base_link``, a
target stamped further than ``max_extrapolation`` from the odometry.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import functools
import math
from typing import NamedTuple

import numpy as np
from turtle_kick.app.planner import (
    INVALID_TARGET,
    OUT_OF_REACH,
    Planner,
    rejection,
    ShotPlan,
    STALE_SENSORS,
    target_coordinates,
)
from turtle_kick.model.air.path_point import flight_point, path_state
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.robot.motion import launch_state_from_origin, predict_pose_one, \
    relative_point

ODOM = 'odom'
BASE_LINK = 'base_link'
_ORIGIN = np.zeros(3)


@dataclass(frozen=True)
class MotionSettings:
    """The odometry's limits and the fixed point's (each value's source in doc/moving.md)."""

    max_odometry_age: float = 0.1        # s: odometry comes at 50-100 Hz (assumed)
    fire_delay: float = 0.2              # s: target to kick, the lever's settling (assumed)
    max_speed: float = 5.0               # m/s: faster than an MSL robot drives (assumed)
    max_yaw_rate: float = 6.0            # rad/s (assumed, as max_speed)
    max_extrapolation: float = 0.5       # s: target stamp to odometry stamp
    standing_speed: float = 0.02         # m/s: at most this counts as standing (assumed)
    standing_yaw_rate: float = 0.02      # rad/s: the same for the turn (assumed)
    tolerance: float = 5e-4              # m: |G(t') - T| that ends the fixed point
    first_step_tolerance: float = 0.01   # m: the same for step 1 of a straight shot
    max_iterations: int = 8
    compensate_motion: bool = True


@dataclass(frozen=True)
class Odometry:
    """One nav_msgs/Odometry: pose (x, y, yaw) in odom, twist (v_x, v_y, omega) in base_link."""

    pose: np.ndarray
    twist: np.ndarray
    stamp: float


@dataclass(frozen=True)
class MovingPlan:
    """
    The moving planner's answer: the standing plan fired and what the robot's motion does.

    ``shot`` carries the status, the reason and the commands; its target is the virtual target
    T' (F). ``target`` is the target in the reference frame ``reference`` (a pose in odom:
    zero for a target given in odom, the pose at the target's stamp for one in base_link).
    ``fire_pose`` and ``fire_twist`` are the robot's at ``fire_time`` (predicted in step 1,
    measured in step 2), ``launch_state`` the ball's initial state in F, ``time_of_arrival``
    and ``predicted_miss`` |G(t') - T| those of the ground path.
    """

    shot: ShotPlan
    target: tuple[float, float, float]
    reference: np.ndarray
    fire_time: float = math.nan
    fire_pose: np.ndarray | None = None
    fire_twist: np.ndarray | None = None
    launch_state: np.ndarray | None = None
    time_of_arrival: float | None = None
    predicted_miss: float | None = None
    iterations: int = 0

    @property
    def status(self) -> str:
        return self.shot.status

    @property
    def reason(self) -> str:
        return self.shot.reason

    @property
    def reachable(self) -> bool:
        return self.shot.reachable


class MovingPlanner:
    """The standing :class:`Planner` plus the robot's odometry."""

    def __init__(self, planner: Planner, settings: MotionSettings = MotionSettings()):
        self.planner, self.settings = planner, settings
        self._odometry: Odometry | None = None

    def set_odometry(self, pose, twist, stamp: float) -> None:
        """Keep the latest odometry (checked when used: a bad one refuses the next shot)."""
        self._odometry = Odometry(np.array(pose, dtype=float).reshape(3),
                                  np.array(twist, dtype=float).reshape(3), float(stamp))

    # -- the two steps -------------------------------------------------------------------------
    def plan(self, target, bounces: int, now: float, frame: str = BASE_LINK,
             stamp: float | None = None) -> MovingPlan:
        """
        Step 1: the lever angle for ``target`` (``frame``, stamped ``stamp``, default now).

        The pose is predicted ``fire_delay`` ahead; the duty cycle is the first step's.
        """
        values = target_coordinates(target)
        if frame not in (ODOM, BASE_LINK):
            return self._refused(values, bounces, INVALID_TARGET,
                                 f"target frame '{frame}' is neither '{ODOM}' nor "
                                 f"'{BASE_LINK}'")
        if len(values) != 3 or not all(map(math.isfinite, values)):
            return self._wrap(self.planner.plan(values, bounces, now), values, _ORIGIN)
        odometry = self._odometry
        problem = self._odometry_problem(now)
        if problem is None and frame == BASE_LINK:
            stamp = now if stamp is None else float(stamp)
            if not abs(stamp - odometry.stamp) <= self.settings.max_extrapolation:
                problem = (STALE_SENSORS, f'target stamped {stamp - odometry.stamp:+.2f} s from '
                           'the odometry (more than '
                           f'{self.settings.max_extrapolation:g} s apart)')
        if problem is not None:
            return self._refused(values, bounces, *problem)
        reference = _ORIGIN if frame == ODOM else self._pose_at(stamp)
        if not self.settings.compensate_motion:
            local = self._local(values, reference, self._pose_at(now))
            return self._wrap(self.planner.plan(local, bounces, now), values, reference)
        fire_time = now + self.settings.fire_delay
        # Step 1 sets the lever angle only, if step 2 re-solves the rest for T at the fire;
        # after a bounce step 2 has little room (the duty cycle barely moves the height at
        # the apex of arc k), so there step 1 solves as closely as step 2. A straight shot
        # first tries the lever of one standing plan; the fixed point where that misses.
        s = self.settings
        loose = self.planner.settings.compensate and bounces == 0
        tolerance = s.first_step_tolerance if loose else s.tolerance
        # From the lever's try: the allowance T - T' of the fixed point's first T', and that T'
        # with its standing answer (the fixed point starts from them, without a second plan).
        allowance, tried = None, (None, None)
        if loose and any(self._odometry.twist.tolist()):
            held, allowance, tried = self._at_standing_lever(values, reference, fire_time, now,
                                                             tolerance)
            if held is not None:
                return held

        def first_step(virtual, last):
            # Newton from the last T''s answer (the fixed point moves T' by less each time),
            # from the grid where that does not reach T'.
            if last is None and tuple(virtual) == tried[0]:
                return tried[1]
            if last is not None:
                answer = self.planner.plan(virtual, bounces, now,
                                           (last.duty_cycle, last.lever_angle))
                if answer.reachable:
                    return answer
            return self.planner.plan(virtual, bounces, now)

        def held_lever(virtual, lever, last):
            return self.planner.plan_at_lever(virtual, bounces, lever, last.duty_cycle, now)

        def direct(local, launch, drift, time, tolerance):
            return self.planner.plan_from_motion(local, bounces, now, launch, drift, time,
                                                 tolerance)
        return self._solve(first_step, values, bounces, reference, fire_time, None, tolerance,
                           allowance, hold_lever=held_lever, estimate=True,
                           direct=direct if bounces > 0 else None)

    def _at_standing_lever(self, target, reference, fire_time, now,
                           tolerance: float) -> tuple['MovingPlan | None', tuple | None, tuple]:
        """
        Step 1 of a straight shot: the standing plan's lever for T' = T - D(t*), then T.

        One standing plan for the first T' of the fixed point (:meth:`_aim_drift`), then the
        duty cycle, turn and time through T from the moving robot at its lever angle
        (:meth:`Planner.first_step_at_lever <turtle_kick.app.planner.Planner.\
first_step_at_lever>`, within ``tolerance``). Returns (the plan or None, the allowance
        D(t*) or None where the aim has none, (that T', its standing answer)): where the pass
        does not hit, the fixed point starts from them.
        """
        odometry = self._odometry
        pose = self._pose_at(fire_time)
        local = self._local(target, reference, pose)
        twist = odometry.twist.tolist()
        allowance = self._aim_drift(local, 0, twist)
        virtual = local if allowance is None else _combine(1.0, local, -1.0, allowance)
        standing = self.planner.plan(virtual, 0, now)
        if not standing.reachable:
            return None, allowance, (virtual, standing)
        launch = functools.partial(launch_state_from_origin, twist=twist)
        answer = self.planner.first_step_at_lever(standing, now, local, launch,
                                                  standing.time_of_arrival, tolerance)
        if answer is None or not answer.reachable:
            return None, allowance, (virtual, standing)
        kick, t = answer.ball_state.tolist(), answer.time_of_arrival
        state = path_state(kick, t, self.planner.robot.ball)
        if state is None:                      # the standing path rolls by t: no T' = S(t)
            return None, allowance, (virtual, standing)
        return (MovingPlan(replace(answer, target=state[0]), tuple(target), reference,
                           fire_time, pose, odometry.twist.copy(), np.array(launch(kick)), t,
                           answer.predicted_miss, 1), allowance, (virtual, standing))

    def refine(self, plan: MovingPlan, now: float, latency: float = 0.0) -> MovingPlan:
        """
        Step 2, at the fire: the duty cycle and heading for the measured pose and twist.

        The kick comes ``latency`` [s] after ``now`` (the command's way to the kicker): the pose
        is predicted for then; the readings are checked at ``now``. From a moving robot,
        Newton through T at the measured lever angle (:meth:`_pass_shot`: the nearest pass
        where none hits), the fixed point where that has no answer.
        """
        if not plan.reachable:
            return plan
        if not self.settings.compensate_motion or not self.planner.settings.compensate:
            # The standing way: its checks, then the first step's commands (or its own re-solve
            # for the lever, for the target where step 1 put it).
            problem = self._odometry_problem(now) if self.settings.compensate_motion else None
            if problem is not None:
                return self._refused(plan.target, plan.shot.bounces, *problem)
            return replace(plan, shot=self.planner.refine(plan.shot, now))
        problem = self._odometry_problem(now)
        if problem is not None:
            return self._refused(plan.target, plan.shot.bounces, *problem)
        passed = (self._pass_shot(plan, now, latency)
                  if any(self._odometry.twist.tolist()) else None)
        if passed is not None:
            return passed
        return self._fixed_point_refine(plan, now, latency)

    def _fixed_point_refine(self, plan: MovingPlan, now: float, latency: float) -> MovingPlan:
        """Step 2 by the fixed point with the standing planner's second step for T'."""
        def second_step(virtual, shot):
            return self.planner.refine(replace(shot, target=tuple(virtual)), now)

        # Start from step 1's allowance for the motion T - T' (in the robot's frame: the
        # same for the same twist and kick wherever the robot is), so that only the change of
        # the twist and of the lever angle since step 1 is left to the steps. Where that does
        # not reach (after a bounce the duty cycle has little room), from step 1's T' itself:
        # its kick, which the second step reaches at once.
        planned = self._local(plan.target, plan.reference, plan.fire_pose)
        allowance = _combine(1.0, planned, -1.0, plan.shot.target)
        fired = self._solve(second_step, plan.target, plan.shot.bounces, plan.reference,
                            now + latency, plan.shot, self.settings.tolerance, allowance)
        if fired.reachable:
            return fired
        return self._solve(second_step, plan.target, plan.shot.bounces, plan.reference,
                           now + latency, plan.shot, self.settings.tolerance,
                           start=plan.shot.target)

    def _pass_shot(self, plan: MovingPlan, now: float, latency: float) -> MovingPlan | None:
        """
        Return step 2 from a moving robot by Newton through T, None where the fixed point must.

        :meth:`Planner.refine_from_motion <turtle_kick.app.planner.Planner.refine_from_motion>`
        from step 1's answer and time, to ``tolerance``: a rejection of its checks is the
        answer; where it finds no pass within the planner's ``max_predicted_miss`` (out of
        reach), or the standing path of its kick rolls before its time (its T' = S(t)
        unknown), the fixed point of :meth:`refine` decides. Where no path at the held lever
        hits, the pass is the nearest one (Marquardt's steps at the fold,
        :func:`~turtle_kick.model.map.moving_inverse.moving_pass`), and it is fired.
        """
        odometry = self._odometry
        fire_time = now + latency
        pose = self._pose_at(fire_time)
        local = self._local(plan.target, plan.reference, pose)
        twist = odometry.twist.tolist()
        launch = functools.partial(launch_state_from_origin, twist=twist)
        answer = self.planner.refine_from_motion(plan.shot, now, local, launch,
                                                 plan.time_of_arrival, self.settings.tolerance)
        if answer.status == OUT_OF_REACH:
            return None
        if not answer.reachable:
            return self._wrap(answer, plan.target, plan.reference)
        kick, t = answer.ball_state.tolist(), answer.time_of_arrival
        standing = path_state(kick, t, self.planner.robot.ball)
        if standing is None:
            return None
        return MovingPlan(replace(answer, target=standing[0]), plan.target, plan.reference,
                          fire_time, pose, odometry.twist.copy(), np.array(launch(kick)), t,
                          answer.predicted_miss, 1)

    # -- the fixed point -----------------------------------------------------------------------
    def _solve(self, step, target, bounces, reference, fire_time, shot, tolerance,
               allowance=None, hold_lever=None, start=None, estimate=False,
               direct=None) -> MovingPlan:
        """
        Solve T' = T - D(t'(T')), ``step(T', last answer)`` the standing planner's answer for T'.

        From T' = ``start`` if given, else T - ``allowance`` (default: T), until |r| <
        ``tolerance`` [m]. ``estimate``: the allowance is the drift of the aim's kick for T at
        the aim's time of arrival (:meth:`_aim_drift`: without a plan, a median of 0.1 m off the
        fixed point where T itself is 1-2 m off it), and from T where the standing planner does
        not reach T - that.

        ``hold_lever(lever)``: the step with the lever held (Newton on the duty cycle from the
        last answer's), run from the best T' if ``step`` does not converge: the standing rule
        for the free variable may jump between the rising and the falling crossing of the
        target, or between its two strategies, and the fixed point then lies in the jump.

        ``direct(T, launch, w, t, tolerance)``: after a bounce, the shot from the moving robot
        by the standing rule's arc for T' = T - w t (:meth:`Planner.plan_from_motion
        <turtle_kick.app.planner.Planner.plan_from_motion>`, :meth:`_direct_shot`), tried
        first; the fixed point where it gives no answer. Its pass at an input's bound (where
        the arc needs a lever angle or duty cycle beyond it) is the answer, as the standing
        apex Newton's: a shot within ``max_predicted_miss``, else a refusal, without the fixed
        point.
        """
        odometry = self._odometry
        pose = self._pose_at(fire_time)
        local = self._local(target, reference, pose)
        twist = odometry.twist.tolist()
        best = (self._direct_shot(direct, local, bounces, twist, tolerance)
                if direct is not None and any(twist) else None)
        if isinstance(best, ShotPlan):           # refused: at an input's bound, or a sensor
            if best.status == OUT_OF_REACH:
                best = replace(best, reason=f'{best.reason}, from the moving robot')
            return self._wrap(best, target, reference)
        refusal = None
        if best is None:
            best, refusal = self._fixed_points(step, local, bounces, twist, shot, tolerance,
                                               allowance, hold_lever, start, estimate)
        if best is None:
            return self._wrap(refusal, target, reference)
        if best.miss > self.planner.settings.max_predicted_miss:
            why = f' ({refusal.reason})' if refusal is not None else ''
            return self._refused(target, bounces, OUT_OF_REACH,
                                 'the best shot found from the moving robot misses by '
                                 f'{100 * best.miss:.1f} cm{why}', reference)
        return MovingPlan(best.answer, tuple(target), reference, fire_time, pose,
                          odometry.twist.copy(), np.array(best.launched), best.time, best.miss,
                          best.iteration)

    def _fixed_points(self, step, local, bounces, twist, shot, tolerance, allowance,
                      hold_lever, start, estimate) -> tuple['_Iterate | None', ShotPlan | None]:
        """Return (best, refusal) of the fixed point from each start :meth:`_solve` names."""
        if estimate and allowance is None and start is None and any(twist):
            allowance = self._aim_drift(local, bounces, twist)
        virtual = (tuple(start) if start is not None else local if allowance is None
                   else _combine(1.0, local, -1.0, allowance))
        best, refusal = self._fixed_point(step, local, bounces, twist, virtual, shot, tolerance)
        if best is None and virtual != local and start is None:
            best, refusal = self._fixed_point(step, local, bounces, twist, local, shot,
                                              tolerance)
        if hold_lever is not None and best is not None and best.size >= tolerance:
            held = best.answer.lever_angle
            again, refusal = self._fixed_point(lambda v, last: hold_lever(v, held, last), local,
                                               bounces, twist, best.virtual, best.answer,
                                               tolerance)
            if again is not None and again.size < best.size:
                best = again
        return best, refusal

    def _direct_shot(self, direct, local, bounces: int, twist,
                     tolerance: float) -> '_Iterate | ShotPlan | None':
        """
        Return the shot at T after a bounce from the moving robot as an iterate, or a refusal.

        Newton on the inputs and the turn (``direct``, to ``tolerance``) from the grid start
        for T' = T - (v + omega z x r) t, the drift of the airless aim's kick for T as before a
        bounce without air (eq. 15: 8 us; the grid start is coarse), t first the aim's time of
        arrival, then the grid start's, by the standing rule's arc for that T': G(t) is then
        on arc ``bounces`` at its apex, or passes through T with the lowest-speed launch's
        vertical velocity, |G(t) - T| < ``tolerance``. The iterate's T' is S(t), where the
        standing path of the same kick is then (the second step's start). Where the arc needs
        an input beyond its bound, the pass at that bound decides (:meth:`Planner.plan_from_motion
        <turtle_kick.app.planner.Planner.plan_from_motion>`): a refusal (a ShotPlan) where it
        misses. None where the Newton has no answer or the standing path rolls before t: the
        fixed point decides.
        """
        desired = self.planner.desired_state(local, bounces)
        if desired is None or not desired.reachable:
            return None
        aimed = desired.ball_state.tolist()
        drift = _combine(1.0, launch_state_from_origin(aimed, twist)[3:6], -1.0, aimed[3:6])
        answer = direct(local, functools.partial(launch_state_from_origin, twist=twist),
                        drift[0:2], float(desired.time_of_arrival), tolerance)
        if answer is None or not answer.reachable:
            return answer
        kick = answer.ball_state.tolist()
        t = answer.time_of_arrival
        standing = path_state(kick, t, self.planner.robot.ball)
        if standing is None:
            return None
        miss, virtual = answer.predicted_miss, standing[0]
        return _Iterate(miss, miss, replace(answer, target=virtual),
                        launch_state_from_origin(kick, twist), t, 1, virtual)

    def _fixed_point(self, step, local, bounces, twist, virtual, shot,
                     tolerance) -> tuple['_Iterate | None', ShotPlan | None]:
        """
        Broyden's method on r(T') = T' + D - T from J = I + a b^T, in floats.

        Returns (best, refusal): the :class:`_Iterate` of the smallest |r| seen on arc
        ``bounces`` (None if none), and the ShotPlan that says why not. The inverse H = J^-1
        is kept and updated by Sherman-Morrison (the good Broyden update of J, rank one).
        """
        ball = self.planner.robot.ball
        local, virtual = tuple(local), tuple(virtual)
        best, inverse, previous, refusal = None, None, None, None
        for iteration in range(1, self.settings.max_iterations + 1):
            answer = step(virtual, shot)
            if answer.reachable:
                kick = answer.ball_state.tolist()
                launched = launch_state_from_origin(kick, twist)
                t = answer.time_of_arrival
                point, drift, rate, velocity, arc = drift_at(kick, launched, t, bounces, ball)
                if arc != bounces:
                    answer = replace(answer, status=OUT_OF_REACH, reason='the shot from the '
                                     f'moving robot reaches the target on arc {arc}, not '
                                     f'{bounces}')
            if not answer.reachable:
                refusal = replace(answer, reason=_moved(answer.reason, virtual, local))
                if previous is None:
                    break
                virtual = _combine(0.5, previous[0], 0.5, virtual)  # back to the last good T'
                continue
            residual = tuple(v + d - x for v, d, x in zip(virtual, drift, local))
            size = math.sqrt(_dot(residual, residual))
            if best is None or size < best.size:
                miss = math.dist([p + d for p, d in zip(point, drift)], local)
                best = _Iterate(size, miss, answer, launched, t, iteration, virtual)
            if size < tolerance:
                break
            if inverse is None:
                # J = I + a b^T: a = dD/dt at t', b = dt'/dT', the standing path's horizontal
                # velocity there over its square (a farther T' takes longer).
                a = rate
                speed_sq = velocity[0] * velocity[0] + velocity[1] * velocity[1]
                b = (velocity[0] / speed_sq, velocity[1] / speed_sq, 0.0)
                scale = 1.0 / (1.0 + _dot(b, a))
                inverse = [[float(i == j) - scale * a[i] * b[j] for j in range(3)]
                           for i in range(3)]
            else:
                dx = _combine(1.0, virtual, -1.0, previous[0])
                dr = _combine(1.0, residual, -1.0, previous[1])
                h_dr = _apply(inverse, dr)
                dx_h = [_dot(dx, [row[j] for row in inverse]) for j in range(3)]
                denominator = _dot(dx_h, dr)
                if denominator != 0:
                    gap = _combine(1.0, dx, -1.0, h_dr)
                    inverse = [[inverse[i][j] + gap[i] * dx_h[j] / denominator
                                for j in range(3)] for i in range(3)]
            previous, shot = (virtual, residual), answer
            virtual = _combine(1.0, virtual, -1.0, _apply(inverse, residual))
        return best, refusal

    def _aim_drift(self, local, bounces: int, twist) -> tuple | None:
        """
        Return D(t*) of the aim's kick for T (:meth:`Planner.desired_state`), None if none.

        The airless aim's initial state q0* and its time of arrival t* (8 us), launched from the
        moving robot (:func:`drift_at` in the planner's ball model): a first T' = T - D(t*) for
        the fixed point, in place of a standing plan at T itself.
        """
        desired = self.planner.desired_state(local, bounces)
        if desired is None or not desired.reachable:
            return None
        kick = desired.ball_state.tolist()
        return drift_at(kick, launch_state_from_origin(kick, twist),
                        float(desired.time_of_arrival), bounces, self.planner.robot.ball).drift

    # -- helpers -------------------------------------------------------------------------------
    def _pose_at(self, time: float) -> np.ndarray:
        odometry = self._odometry
        return np.array(predict_pose_one(odometry.pose.tolist(), odometry.twist.tolist(),
                                         time - odometry.stamp))

    @staticmethod
    def _local(target, reference, pose) -> tuple[float, float, float]:
        """Return the target (in the base_link of ``reference``) in the base_link of ``pose``."""
        return relative_point(target, reference.tolist(), pose.tolist())

    def standing_problem(self, now: float):
        """
        Return (status, reason) unless the odometry says the robot stands still now, else None.

        For a shot planned as a standing robot's (a shot at a goal: the chooser's plan is in
        base_link now): a robot that moves faster than ``standing_speed`` or turns faster than
        ``standing_yaw_rate`` (odometry at rest is rarely exactly zero), or whose odometry
        forbids a shot, refuses it.
        """
        problem = self._odometry_problem(now)
        if problem is not None:
            return problem
        twist, s = self._odometry.twist.tolist(), self.settings
        speed = math.hypot(twist[0], twist[1])
        if speed > s.standing_speed or abs(twist[2]) > s.standing_yaw_rate:
            return INVALID_TARGET, ('a shot at a goal is chosen for a standing robot, and the '
                                    'odometry says it moves (twist {:.2f}, {:.2f} m/s, {:.2f} '
                                    'rad/s): send the point on kick/target'.format(*twist))
        return None

    def _odometry_problem(self, now: float):
        """(status, reason) if the odometry forbids a shot now, else None."""
        odometry, s = self._odometry, self.settings
        if odometry is None:
            return STALE_SENSORS, 'no odometry reading received yet'
        twist = odometry.twist.tolist()
        for name, values in (('pose', odometry.pose.tolist()), ('twist', twist)):
            if not all(map(math.isfinite, values)):
                return STALE_SENSORS, f'odometry {name} is not finite'
        if not math.isfinite(odometry.stamp):
            return STALE_SENSORS, 'odometry stamp is not finite'
        age = now - odometry.stamp
        if abs(age) > s.max_odometry_age:
            return STALE_SENSORS, (f'odometry reading {age:.2f} s old (older than '
                                   f'{s.max_odometry_age:g} s)' if age > 0 else
                                   f'odometry stamped {-age:.2f} s in the future')
        speed = math.hypot(twist[0], twist[1])
        if speed > s.max_speed:
            return OUT_OF_REACH, (f'odometry twist {speed:.2f} m/s is faster than '
                                  f'{s.max_speed:g} m/s')
        if abs(twist[2]) > s.max_yaw_rate:
            return OUT_OF_REACH, (f'odometry twist yaw rate {twist[2]:.2f} rad/s is '
                                  f'beyond {s.max_yaw_rate:g} rad/s')
        return None

    def _refused(self, target, bounces, status, reason, reference=_ORIGIN) -> MovingPlan:
        return self._wrap(rejection(target, bounces, status, reason), target, reference)

    @staticmethod
    def _wrap(shot: ShotPlan, target, reference) -> MovingPlan:
        """Return a MovingPlan of a standing answer that adds nothing for the motion."""
        values = tuple(target) if len(target) == 3 else (math.nan,) * 3
        return MovingPlan(shot, values, reference, time_of_arrival=shot.time_of_arrival,
                          predicted_miss=shot.predicted_miss)


def drift_at(kick, launched, t: float, bounces: int, ball, fast: bool = True):
    """
    Where the standing path of ``kick`` (9) is at ``t``, and what the robot's motion adds.

    Returns a :class:`Drift` in floats: S(t), D(t) = G(t) - S(t) with G the ground path of
    ``launched``, its rate dD/dt, the standing path's horizontal velocity and the arc of G at
    t. Both paths are flown (:func:`~turtle_kick.model.ball.path.ball_path`); with ``fast``,
    before the first bounce (k = 0) without air in closed form (both fall alike, eq. 15: D =
    (v_G - v_S) t) and in air by the one-arc flight in floats
    (:func:`~turtle_kick.model.air.path_point.flight_point`, within 0.1 mm; tested equal);
    after bounces by the flight in floats through them
    (:func:`~turtle_kick.model.air.path_point.path_state`: tested equal), unless a ball
    rolls by t.
    """
    kick, launched = tuple(map(float, kick)), tuple(map(float, launched))
    if fast and bounces == 0:
        if ball.in_air:
            standing, velocity = flight_point(kick, t, ball)
            ground, ground_velocity = flight_point(launched, t, ball)
            above = min(standing[2], ground[2]) >= ball.radius     # concave: not yet landed
            return Drift(standing, _combine(1.0, ground, -1.0, standing),
                         _combine(1.0, ground_velocity, -1.0, velocity), velocity[0:2],
                         0 if above else 1)
        fall = 0.5 * ball.gravity * t * t
        standing = (kick[0] + kick[3] * t, kick[1] + kick[4] * t, kick[2] + kick[5] * t - fall)
        rate = (launched[3] - kick[3], launched[4] - kick[4], 0.0)
        return Drift(standing, (rate[0] * t, rate[1] * t, 0.0), rate, kick[3:5], 0)
    if fast:
        standing, ground = path_state(kick, t, ball), path_state(launched, t, ball)
        if standing is not None and ground is not None:          # neither rolls yet
            (position, velocity, _), (ground_position, ground_velocity, arc) = standing, ground
            return Drift(position, _combine(1.0, ground_position, -1.0, position),
                         _combine(1.0, ground_velocity, -1.0, velocity), velocity[0:2], arc)
    paths = ball_path(np.array([kick, launched]), ball)
    standing, ground = paths.state_at(t).tolist()
    return Drift(tuple(standing[0:3]), _combine(1.0, ground[0:3], -1.0, standing[0:3]),
                 _combine(1.0, ground[3:6], -1.0, standing[3:6]), tuple(standing[3:5]),
                 int(paths.arc_index(np.array([t, t]))[1]))


class Drift(NamedTuple):
    """What the robot's motion does to the ball at t (:func:`drift_at`), in floats [m, m/s]."""

    standing: tuple      # S(t): the standing path's position
    drift: tuple         # D(t) = G(t) - S(t)
    rate: tuple          # dD/dt
    velocity: tuple      # the standing path's horizontal velocity (2)
    arc: int             # of the ground path G at t


class _Iterate(NamedTuple):
    """One step of the fixed point: |r|, |G(t') - T|, the standing answer and where it led."""

    size: float
    miss: float
    answer: ShotPlan
    launched: tuple
    time: float
    iteration: int
    virtual: tuple


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _combine(alpha, a, beta, b) -> tuple:
    """Return alpha a + beta b of two 3-vectors."""
    return (alpha * a[0] + beta * b[0], alpha * a[1] + beta * b[1], alpha * a[2] + beta * b[2])


def _apply(matrix, vector) -> tuple:
    return tuple(_dot(row, vector) for row in matrix)


def _moved(reason: str, virtual, local) -> str:
    """Return the standing planner's reason, naming where the robot's motion moved the target."""
    if tuple(virtual) == tuple(local):
        return reason
    return (f'{reason} (aiming at ({virtual[0]:.2f}, {virtual[1]:.2f}, {virtual[2]:.2f}) m from '
            f'the robot at the fire, for the target at ({local[0]:.2f}, {local[1]:.2f}, '
            f'{local[2]:.2f}) m, to allow for its motion)')
