"""
The map's inverse for a shot from a moving robot, in floats (doc/moving.md).

A robot that drives and turns adds its own velocity and yaw rate to the kick (``launch``, e.g.
:func:`~turtle_kick.model.robot.motion.launch_state_from_origin`): its kick turns with the
robot, its velocity does not. That breaks the symmetry that lets the standing planner solve
for the inputs alone and turn the whole path onto the target afterwards, so the turn psi is an
unknown beside the inputs. With q0(d, theta) the reduced static map (eq. 25), R(psi) the turn,
G the launched path and T the target in the frame of the fire, step 1 after a bounce keeps the
standing rule's choice of arc (the aim, eq. 15-18):

* :func:`moving_apex`, where the rule is the apex shot: the apex of arc k on the target (the
  real apex, as :meth:`AirLayer.apex <turtle_kick.model.map.inversion.AirLayer.apex>` for a
  standing robot: there the height barely changes along the path),
  r(d, theta, psi) = A_k(launch(R(psi) q0(d, theta))) - T, A_k the apex of arc k
  (:func:`~turtle_kick.model.air.path_point.arc_apex`);
* :func:`moving_lowest_speed`, where the rule is the lowest-speed launch: the path through the
  target with the aim's vertical launch velocity v_z0*, as the standing direct route's
  condition, r(d, theta, psi, t) = (G(t) - T, W (v_z0(d, theta) - v_z0*));

step 2 of every shot, :func:`moving_pass`: at the fire the lever angle theta is measured, and
the path passes through the target at some time t, r(d, psi, t) = G(t) - T, G(t) on arc k
(:func:`~turtle_kick.model.air.path_point.path_state`).

All by Newton's method (:func:`_newton`): the slopes by one-sided differences (along the map's
dq0/du, as :func:`~turtle_kick.model.map.inversion._slopes_along`, and the turn; dG/dt is the
ball's velocity), then Broyden's rank-one updates (one path a step), measured again where an
updated step gains less than half; each step limited in size and halved (twice at most) until
|r| falls. Each path is flown in floats through the bounces (eq. 12-14 at each).
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from turtle_kick.model.air.path_point import arc_apex, path_state
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.geometry import wrap_angle
from turtle_kick.model.ball.state import turned

#: Step of the one-sided differences [duty cycle and rad along the map's dq0/du; rad of the
#: turn]: ~1 mm at the target, far above the scheme's jumps where its step count changes.
_STEP = 1e-4
#: The longest step: a share of the box's span of each input, of the turn [rad] and of the
#: time [s].
_SPAN_SHARE, _MAX_TURN, _MAX_TIME = 0.2, 0.3, 0.2
_ITERATIONS = 8
#: A step that brings |r| down by less than this [m] ends Newton where it stands: the nearest
#: it gets where no input hits (as the standing second step's closest approach).
_CREEP = 1e-5


class MovingShot(NamedTuple):
    """The inputs and the turn of a shot from a moving robot, and the path they make."""

    duty_cycle: float
    lever_angle: float
    yaw: float           # the robot's turn [rad], in [-pi, pi)
    kick: tuple          # q0 (9) in base_link at the fire, after the turn
    launched: tuple      # the ball's initial state (9) in the frame of the fire
    time: float          # when the ball is nearest the target [s], since the kick
    miss: float          # |G - T| there [m]


class _Point(NamedTuple):
    x: tuple             # the unknowns
    r: tuple             # the residual: G - T first
    size: float          # |r|
    kick: tuple
    launched: tuple
    time: float
    velocity: tuple      # of the ball at ``time``


def moving_apex(map_point: Callable, bounds, u, yaw: float, target, bounces: int,
                launch: Callable, ball: Ball, tolerance: float) -> MovingShot | None:
    """
    Return the inputs and turn whose launched path has its arc-k apex at ``target``, or None.

    Step 1. ``map_point(u) -> [q0, dq0/d duty, dq0/d lever]`` (9 floats each) is the reduced
    map at u = (duty cycle, lever angle), inside ``bounds`` ((low duty, low lever), (high duty,
    high lever)); Newton starts from ``u`` and ``yaw`` and stops at |r| < ``tolerance`` [m].
    ``launch(kick) -> state``: the ball's initial state (9 floats) in the target's frame from
    the kick after the turn. Where r stops falling on measured slopes (the apex cannot reach
    the target inside the box), the point there or, where the full step ran into the box,
    the bound it ran into; after eight steps the point there; its miss ``tolerance`` or more.
    None where arc k does not exist or the slopes are singular.
    """
    tx, ty, tz = map(float, target)

    def flown(x, q) -> _Point | None:
        kick = turned(q, x[2])
        launched = launch(kick)
        apex = arc_apex(launched, bounces, ball)
        if apex is None:
            return None
        return _point(x, (apex.x - tx, apex.y - ty, apex.height - tz), kick, launched,
                      apex.time, (0.0, 0.0, 0.0))

    def at(x) -> _Point | None:
        x = _boxed(x, bounds)
        return flown(x, map_point(x[0:2])[0])

    def slopes(point: _Point):
        q, d_duty, d_lever = map_point(point.x[0:2])
        return [_slope(lambda step: flown(point.x, _along(q, d_duty, step, ball)), point),
                _slope(lambda step: flown(point.x, _along(q, d_lever, step, ball)), point),
                _slope(lambda step: flown((*point.x[0:2], point.x[2] + step), q), point)]

    found, _ = _newton(at, slopes, (float(u[0]), float(u[1]), float(yaw)),
                       (*_input_steps(bounds), _MAX_TURN), tolerance, to_bound=True)
    return None if found is None else _shot(found, *found.x[0:3])


def moving_lowest_speed(map_point: Callable, bounds, u, yaw: float, time: float, target,
                        bounces: int, launch: Callable, ball: Ball, vertical_velocity: float,
                        weight: float, tolerance: float) -> MovingShot | None:
    """
    Return the inputs, turn and time of the path through ``target`` at the aim's v_z0*, or None.

    Step 1 where the standing rule is the lowest-speed launch: Newton on (d, theta, psi, t)
    from ``u``, ``yaw`` and ``time`` (the aim's time of arrival) on r = (G(t) - T, ``weight``
    (v_z0 - ``vertical_velocity``)), t on arc ``bounces``, until |r| < ``tolerance``, as
    :func:`moving_apex` (its arguments, its stall). The robot's motion leaves the vertical
    launch velocity as the kick's, so v_z0 keeps the standing rule's arc: the standing direct
    route zeroes the same two conditions at the target's range (``weight`` its T = 0.1 s).
    """
    target = tuple(map(float, target))

    def flown(x, q) -> _Point | None:
        return _passing(x, q, x[2], x[3], target, bounces, launch, ball,
                        weight * (q[5] - vertical_velocity))

    def at(x) -> _Point | None:
        x = _boxed(x, bounds)
        return flown(x, map_point(x[0:2])[0])

    def slopes(point: _Point):
        q, d_duty, d_lever = map_point(point.x[0:2])
        return [_slope(lambda step: flown(point.x, _along(q, d_duty, step, ball)), point),
                _slope(lambda step: flown(point.x, _along(q, d_lever, step, ball)), point),
                _slope(lambda step: flown((*point.x[0:2], point.x[2] + step, point.x[3]), q),
                       point),
                point.velocity]

    found, _ = _newton(at, slopes, (float(u[0]), float(u[1]), float(yaw), float(time)),
                       (*_input_steps(bounds), _MAX_TURN, _MAX_TIME), tolerance, to_bound=True)
    return None if found is None else _shot(found, *found.x[0:3])


def moving_pass(map_point: Callable, bounds, u, yaw: float, time: float, target, bounces: int,
                launch: Callable, ball: Ball, tolerance: float,
                free: int = 0, nearest: bool = True) -> MovingShot | None:
    """
    Return the input, turn and time at which the launched path passes through ``target``.

    One input held at its value in u = (duty cycle, lever angle), the other (index ``free``,
    the duty cycle by default) inside ``bounds`` (as :func:`moving_apex`): Newton on (u_free,
    psi, t) from u, ``yaw`` and ``time``, until |G(t) - T| < ``tolerance`` [m] with t on arc
    ``bounces``. Step 2 holds the measured lever angle; step 1 holds the input that its
    Newton ran into the bound of, or a standing plan's lever angle. Where no pass hits, with
    ``nearest`` the nearest (Newton, then Marquardt's damped steps where it stalls at the
    fold: at a held lever the target may be above every path's arc k, as the standing second
    step's closest approach), without it where Newton stalls; its miss says how near. None
    where arc k is lost.
    """
    low, high = bounds[0][free], bounds[1][free]
    held = [float(u[0]), float(u[1])]
    target = tuple(map(float, target))

    def inputs(value):
        both = list(held)
        both[free] = min(max(value, low), high)
        return both

    def flown(x, q) -> _Point | None:
        return _passing(x, q, x[1], x[2], target, bounces, launch, ball)

    def at(x) -> _Point | None:
        both = inputs(x[0])
        return flown((both[free], x[1], x[2]), map_point(both)[0])

    def slopes(point: _Point):
        found = map_point(inputs(point.x[0]))
        q, direction = found[0], found[1 + free]
        return [_slope(lambda step: flown(point.x, _along(q, direction, step, ball)), point),
                _slope(lambda step: flown((point.x[0], point.x[1] + step, point.x[2]), q),
                       point),
                point.velocity]

    longest = (_SPAN_SHARE * (high - low), _MAX_TURN, _MAX_TIME)
    found, _ = _newton(at, slopes, (held[free], float(yaw), float(time)), longest, tolerance,
                       closest=nearest)
    if found is None:
        return None
    duty, lever = inputs(found.x[0])
    return _shot(found, duty, lever, found.x[1])


def _passing(x, q, yaw: float, time: float, target, bounces: int, launch: Callable, ball: Ball,
             *extra: float) -> _Point | None:
    """
    Return the point of the path of kick q turned by ``yaw`` at ``time``: r = (G(t) - T, extra).

    None where the ball is not on arc ``bounces`` then (or rolls). The velocity is dr/dt.
    """
    kick = turned(q, yaw)
    launched = launch(kick)
    state = path_state(launched, time, ball) if time > 0 else None
    if state is None or state[2] != bounces:
        return None
    (px, py, pz), velocity, _ = state
    tx, ty, tz = target
    return _point(x, (px - tx, py - ty, pz - tz, *extra), kick, launched, time,
                  (*velocity, *(0.0 for _ in extra)))


def _boxed(x, bounds) -> tuple:
    """Return the unknowns x with the first two, (duty cycle, lever angle), inside ``bounds``."""
    (low_duty, low_lever), (high_duty, high_lever) = bounds
    return (min(max(x[0], low_duty), high_duty), min(max(x[1], low_lever), high_lever), *x[2:])


def _input_steps(bounds) -> tuple:
    """Return the longest step of the duty cycle and the lever angle in ``bounds``' box."""
    (low_duty, low_lever), (high_duty, high_lever) = bounds
    return _SPAN_SHARE * (high_duty - low_duty), _SPAN_SHARE * (high_lever - low_lever)


def _point(x, r, kick, launched, time, velocity) -> _Point:
    return _Point(x, r, math.sqrt(sum(v * v for v in r)), kick, launched, time, velocity)


def _shot(found: _Point, duty: float, lever: float, yaw: float) -> MovingShot:
    """Return the answer of a Newton: its miss |G - T| (the residual's first three)."""
    (dx, dy, dz) = found.r[0:3]
    return MovingShot(duty, lever, wrap_angle(yaw), found.kick, found.launched, found.time,
                      math.sqrt(dx * dx + dy * dy + dz * dz))


def _along(q, direction, step: float, ball: Ball) -> list:
    """Return q moved by ``step`` along the map's ``direction`` (dq0/du), not below the floor."""
    moved = [a + step * b for a, b in zip(q, direction)]
    moved[2] = max(moved[2], ball.radius)
    return moved


def _slope(moved: Callable, point: _Point):
    """Return dr/dx of one unknown by a one-sided difference (backwards where forward fails)."""
    for step in (_STEP, -_STEP):
        other = moved(step)
        if other is not None:
            return tuple((a - b) / step for a, b in zip(other.r, point.r))
    return None


def _newton(at: Callable, slopes: Callable, x, longest, tolerance: float,
            to_bound: bool = False, closest: bool = False) -> tuple[_Point | None, bool]:
    """
    Zero r(x) (as many unknowns as equations) by Newton's method from x: (point, converged).

    ``at(x) -> _Point | None`` (the box applied), ``slopes(point)`` the Jacobian's columns
    (None in one where no difference exists). Each step at most ``longest`` per unknown (the
    whole step scaled down), then halved until |r| falls; measured slopes first, then
    Broyden's updates while a step gains at least half. Not converged: the point where r
    stopped falling on measured slopes (``to_bound``: where the full step ran into the box,
    the bound it ran into, as the standing apex Newton), fell by less than ``_CREEP`` in a
    step, or after the last step; None where a path fails or the measured slopes do
    (missing, or singular without ``closest``; singular updated ones are measured again).
    ``closest``: where no root is near, r stalls at the fold of the paths the inputs reach
    (the target above every arc); Marquardt's damped steps (:func:`_damped_step`) then go on
    towards the nearest point before it stops.
    """
    point = at(x)
    columns, measured = None, False
    for _ in range(_ITERATIONS):
        if point is None:
            return None, False
        if point.size < tolerance:
            return point, True
        if columns is None:
            columns, measured = slopes(point), True
            if any(column is None for column in columns):
                return None, False
        step = _newton_step(columns, point.r)
        if step is None and not measured:
            columns = None                         # Broyden's slopes went singular
            continue
        if step is None and not closest:
            return None, False
        trial = bound = None
        for halving in range(0 if step is None else 3):   # the step, half, a quarter
            step = _limited(step, longest) if halving == 0 else tuple(s / 2 for s in step)
            wanted = tuple(a + s for a, s in zip(point.x, step))
            candidate = at(wanted)
            if candidate is not None and candidate.size < point.size:
                trial = candidate
                break
            if halving == 0 and candidate is not None and candidate.x != wanted:
                bound = candidate                  # the full step ran into the box
        if closest and measured and (trial is None or point.size - trial.size < _CREEP):
            nearer = _damped_step(at, columns, point, longest)      # stalls or creeps
            if nearer is not None and (trial is None or nearer.size < trial.size):
                trial = nearer
        if trial is None:
            if measured:                           # stalls on measured slopes
                return (bound if to_bound and bound is not None else point), False
            columns = None
            continue
        if point.size - trial.size < _CREEP:
            return trial, trial.size < tolerance             # the nearest it gets
        if not measured and trial.size > 0.5 * point.size:
            columns = None                         # the updated slopes gain too little
        else:
            columns = _broyden(columns, tuple(a - b for a, b in zip(trial.x, point.x)),
                               tuple(a - b for a, b in zip(trial.r, point.r)))
            measured = False
        point = trial
    return point, point is not None and point.size < tolerance


def _limited(step, longest):
    """Return ``step`` scaled down (the whole of it) to at most ``longest`` per unknown."""
    scale = min([1.0] + [limit / abs(s) for s, limit in zip(step, longest) if abs(s) > limit])
    return tuple(scale * s for s in step)


def _damped_step(at: Callable, columns, point: _Point, longest) -> _Point | None:
    """
    Return the point of Marquardt's step from ``point`` where |r| falls, None if none does.

    s = -(J^T J + mu D)^-1 J^T r for mu = 0.001, 0.01, 0.1 and 1 in turn (one path each), D
    the diagonal of J^T J (at least 1e-9 of its largest entry, so that an unknown r does not
    move still gets a finite step): a descent direction for |r|^2 where J is singular, the
    Gauss-Newton step where mu is small.
    """
    n, r = len(columns), point.r
    normal = [[sum(a * b for a, b in zip(columns[i], columns[j])) for j in range(n)]
              for i in range(n)]
    floor = 1e-9 * max(normal[i][i] for i in range(n))
    scale = [max(normal[i][i], floor) for i in range(n)]
    gradient = tuple(sum(a * b for a, b in zip(column, r)) for column in columns)
    for mu in (1e-3, 1e-2, 1e-1, 1.0):
        damped = [tuple(normal[i][j] + (mu * scale[i] if i == j else 0.0) for i in range(n))
                  for j in range(n)]
        step = _newton_step(damped, gradient)
        if step is None:
            continue
        candidate = at(tuple(a + s for a, s in zip(point.x, _limited(step, longest))))
        if candidate is not None and candidate.size < point.size:
            return candidate
    return None


def _newton_step(columns, r):
    """
    Return -J^-1 r of the square Jacobian J of ``columns``, None if it is singular.

    Singular where |det J| <= 1e-12 max|J_ij|^n. Gaussian elimination with partial pivoting
    in floats; for n = 3 (the solvers but one) Cramer's rule, a third of its time (a
    property test holds both to numpy's solve).
    """
    n = len(columns)
    scale = max(abs(v) for column in columns for v in column)
    if n == 3:
        return _cramer(columns, r, scale)
    rows = [[columns[j][i] for j in range(n)] + [-r[i]] for i in range(n)]
    determinant = 1.0
    for k in range(n):
        pivot = max(range(k, n), key=lambda i: abs(rows[i][k]))
        determinant *= abs(rows[pivot][k])
        if determinant == 0:
            return None
        rows[k], rows[pivot] = rows[pivot], rows[k]
        head = rows[k]
        for row in rows[k + 1:]:
            factor = row[k] / head[k]
            for j in range(k, n + 1):
                row[j] -= factor * head[j]
    if not determinant > 1e-12 * scale ** n:
        return None
    step = [0.0] * n
    for k in reversed(range(n)):
        head = rows[k]
        step[k] = (head[n] - sum(head[j] * step[j] for j in range(k + 1, n))) / head[k]
    return tuple(step)


def _cramer(columns, r, scale: float):
    """Return -J^-1 r of the 3x3 Jacobian of ``columns`` by Cramer's rule, None if singular."""
    a, b, c = columns

    def det(p, q, s):
        return (p[0] * (q[1] * s[2] - q[2] * s[1]) - q[0] * (p[1] * s[2] - p[2] * s[1])
                + s[0] * (p[1] * q[2] - p[2] * q[1]))

    whole = det(a, b, c)
    if not abs(whole) > 1e-12 * scale ** 3:
        return None
    minus = tuple(-v for v in r)
    return (det(minus, b, c) / whole, det(a, minus, c) / whole, det(a, b, minus) / whole)


def _broyden(columns, dx, dr):
    """Return the columns of J + (dr - J dx) dx^T / |dx|^2: Broyden's rank-one update."""
    norm_sq = sum(v * v for v in dx)
    if norm_sq == 0:
        return columns
    n = len(dr)
    gap = tuple(dr[i] - sum(column[i] * step for column, step in zip(columns, dx))
                for i in range(n))
    return [tuple(column[i] + gap[i] * step / norm_sq for i in range(n))
            for column, step in zip(columns, dx)]
