"""
Inputs that put the ball through a target: the inverse of the static map (paper eq. 23).

With the ball offset and capacitor voltage measured, the map reduces to q0(d, theta) of the duty
cycle d and lever angle theta (eq. 25, :meth:`StaticMap.reduce`). The robot can also turn: a turn
by psi about its centre rotates the whole path, so a path reaches the target if its horizontal
distance from the robot centre equals the target's range r while its height equals the target's,
on arc k; psi then lines the two up. That leaves two unknowns and one condition, and the paper's
rule for the free variable (section V-B) closes the system through v_z0, which decides the
height of the arc (apex shot, or the lowest-speed one; see :mod:`turtle_kick.model.ball.aim`).

Two routes:

* ``paper``: the desired q0* from :func:`~turtle_kick.model.ball.aim.aim` (with an assumed spin),
  then argmin over U of L = |v_h(u)| - |v_h*|)^2 + (v_z(u) - v_z*)^2 (eq. 23), Gauss-Newton with
  the map's analytic Jacobian.
* ``direct`` (default): v_z0(u) = v_z0* and the height error at the target's range e(u) = 0,
  solved by Newton on the path itself. It uses the spin and sideways velocity the kicker really
  gives (the kicker couples speed and spin, section II-C), so it hits where the paper's route,
  which must assume a spin, misses after a bounce.

Both start from the best point of a grid over (d, theta) evaluated once per reduced map, and
flag a solution that sits on a bound of U.

In air (doc/air.md) the direct route before the first bounce runs the same airless loop with a
correction of the height error that one integrated path in air sets (defect correction,
:meth:`AirLayer.corrected`); after a bounce, and where that does not hit, Newton runs on
the air model's paths themselves from the airless solution (:meth:`AirLayer.fallback`).
"""
from __future__ import annotations

from dataclasses import dataclass
import functools
import math
import operator
from typing import NamedTuple

import numpy as np
from turtle_kick.model.air.path_point import (
    air_range_point,
    apex_from,
    arc_start,
    range_point_from,
    RangePoint,
)
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.aim import aim_one, AimLimits, AimResult, APEX, LOWEST_SPEED
from turtle_kick.model.ball.bounce import tangential_bounce
from turtle_kick.model.ball.flight import bounce_spacing, time_to_floor
from turtle_kick.model.ball.geometry import first_root_after, wrap_angle
from turtle_kick.model.ball.state import turned
from turtle_kick.model.map.air_defects import AirDefects, at_range
from turtle_kick.model.map.air_range import air_path_at_range
from turtle_kick.model.map.grid_paths import GridPaths
from turtle_kick.model.map.moving_inverse import (
    moving_apex, moving_lowest_speed, moving_pass, MovingShot)
from turtle_kick.model.map.path_gradient import path_point, PathPoint
from turtle_kick.model.map.static_map import ReducedMap

ROUTES = ('direct', 'paper')
#: Step [duty cycle, rad] of the finite differences of the path in air along the inputs.
_U_STEP = 1e-4
#: A path this close to the target [m] counts as through it.
_HIT = 2e-4
#: Weight [s] that makes a launch-speed error comparable to a miss in metres.
_VZ_WEIGHT = 0.1
#: A Newton step longer than this share of the box counts as ill-conditioned.
_MAX_STEP = 0.1
#: Most air evaluations of the defect correction per solve (the air, doc/air.md).
_AIR_ITERATIONS = 8
#: A step of the Newton along one input that brings the path closer by less than this [m]
#: is its last: it creeps up on a closest approach that misses (:func:`_newton_along`).
_CREEP = 1e-5
#: Most Newton steps of the apex of arc k >= 1 in air (:meth:`AirLayer.apex`).
_APEX_ITERATIONS = 6
#: That Newton's apex this close to the target's range [m] counts as on it: the ball then
#: meets the target within ~1 cm/s of level and ~0.01 mm of the apex's height.
_APEX_RANGE = 5e-3
#: A step of that Newton that shrinks the residual by less than this factor gives up: the
#: apex cannot be put on the target inside U (its Newton shrinks it a hundredfold a step).
_APEX_STALL = 0.5
#: A path in air this close to the target [m] by the air evaluation counts as through it
#: (that evaluation is within 0.05 mm of AirPath: the plan misses by < 0.6 mm).
_AIR_HIT = 5e-4
#: A shot from a moving robot starts again from the grid where the drift's time estimate is
#: off by more than this [s] (~0.1-0.3 m of drift at 1-3 m/s).
_DRIFT_TIME = 0.1


@dataclass(frozen=True)
class Solution:
    """
    Robot inputs for one target and what the map predicts they do.

    ``ball_state`` is q0 in base_link after the robot has turned by ``aim_yaw``; ``miss`` [m]
    the predicted distance from the target in the vertical plane at its range; ``on_bound``
    names the inputs that sit on a bound of U.
    """

    duty_cycle: float
    lever_angle: float
    aim_yaw: float
    ball_state: np.ndarray
    time_of_arrival: float
    miss: float
    on_bound: tuple[str, ...]
    route: str


def rotate(q, yaw):
    """States (..., 9) turned by ``yaw`` about the z axis through the robot centre."""
    c, s = np.cos(yaw), np.sin(yaw)
    q = np.asarray(q, dtype=float)
    out = q.copy()
    x, y = q[..., 0::3], q[..., 1::3]                    # (x, vx, wx) and (y, vy, wy)
    out[..., 0::3], out[..., 1::3] = c * x - s * y, s * x + c * y
    return out


def path_at_range(q0, target, bounces: int, ball: Ball):
    """
    Where paths (..., 9) meet the target's range from the robot centre, if on arc ``bounces``.

    Returns ``(height_error, yaw, time, valid)``: the ball's height there minus the target's,
    the turn that lines the crossing up with the target, the time, and whether the crossing
    exists and lies on arc ``bounces``. The planner's inner loop: it works on the state's
    components and only the arc asked for, with the closed form of
    :mod:`turtle_kick.model.ball.trajectory` (tested against it).
    """
    if ball.in_air:                                   # no closed form: integrate
        return air_path_at_range(q0, target, bounces, ball)
    q0 = np.asarray(q0, dtype=float)
    x, y, z, vx, vy, vz, wx, wy, _ = np.moveaxis(q0, -1, 0)
    g, eps = ball.gravity, ball.restitution
    target_range = np.hypot(target[0], target[1])
    t1, s1 = time_to_floor(z, vz, ball.radius, g)
    before = first_root_after(vx * vx + vy * vy, 2 * (x * vx + y * vy),
                              x * x + y * y - target_range ** 2, 0.0)
    if bounces == 0:
        t = before
        valid = before <= t1
        height = z + (vz - 0.5 * g * t) * t
        px, py = x + vx * t, y + vy * t
    else:
        vx1, vy1, _, _ = tangential_bounce(vx, vy, wx, wy, ball)
        bx, by = x + vx * t1, y + vy * t1
        t = t1 + first_root_after(vx1 * vx1 + vy1 * vy1, 2 * (bx * vx1 + by * vy1),
                                  bx * bx + by * by - target_range ** 2, 0.0)
        rebound = eps ** bounces * s1
        start = t1 + bounce_spacing(eps ** bounces, eps, g) * s1              # t_k
        tau = t - start
        valid = ((before > t1) & (tau >= 0) & (tau < 2 * rebound / g)
                 & (rebound >= ball.rolling_speed))
        height = ball.radius + (rebound - 0.5 * g * tau) * tau
        px, py = bx + vx1 * (t - t1), by + vy1 * (t - t1)
    valid = valid & np.isfinite(t)
    yaw = np.arctan2(target[1], target[0]) - np.arctan2(py, px)
    return height - target[2], wrap_angle(yaw), t, valid


def _slopes_along(measure, q0, directions, base, ball: Ball) -> list:
    """
    Return the slopes of ``measure(q) -> tuple | None`` at q0 (9) along each of ``directions``.

    ``directions`` are the map's dq0/du (one per input), ``base`` = measure(q0): one-sided
    differences with steps of ``_U_STEP`` (a change of the error of about a millimetre: far
    above the scheme's jumps of ~1e-7 m where its step count changes, far below the reach of
    the curvature), backwards where the forward one is None (off the end of arc k), zero
    where both are.
    """
    slopes = []
    for direction in directions:
        slope = (0.0,) * len(base)
        for step in (_U_STEP, -_U_STEP):
            moved = [a + step * b for a, b in zip(q0, direction)]
            moved[2] = max(moved[2], ball.radius)
            value = measure(moved)
            if value is not None:
                slope = tuple((v - b) / step for v, b in zip(value, base))
                break
        slopes.append(slope)
    return slopes


def air_point_along(q0, directions, target, bounces: int, ball: Ball, base=None):
    """
    Return the air model's path of q0 at the target's range and its slopes along ``directions``.

    The slopes (:func:`_slopes_along`) are those of the height error and of the vertical
    velocity there in u, of :func:`~turtle_kick.model.air.path_point.air_range_point`. Returns
    (RangePoint, height error slopes, vertical velocity slopes), the slopes None if the path
    misses arc k. ``base``: the RangePoint of q0 itself, if known.
    """
    if base is None:
        base = air_range_point(q0, target, bounces, ball)
    if not base.valid:
        return base, None, None

    def measure(q):
        point = air_range_point(q, target, bounces, ball)
        return (point.height_error, point.vertical_velocity) if point.valid else None

    slopes = _slopes_along(measure, q0, directions,
                           (base.height_error, base.vertical_velocity), ball)
    return base, tuple(slope[0] for slope in slopes), tuple(slope[1] for slope in slopes)


def _solve_2x2(rows, r):
    """Return the step -rows^-1 r of a 2x2 Newton system (least squares if singular)."""
    (a, b), (c, d) = rows
    det = a * d - b * c
    if abs(det) > 1e-12 * max(abs(a), abs(b), abs(c), abs(d)) ** 2:
        return ((-r[0] * d + r[1] * b) / det, (r[0] * c - r[1] * a) / det)
    return tuple(np.linalg.lstsq(np.array(rows), -np.array(r), rcond=None)[0].tolist())


def _newton_along(points, u, index: int, target, bounces: int, box) -> tuple:
    """
    Zero e(u) along input ``index`` (0 duty cycle, 1 lever angle), the other held; return u.

    Newton on e from u, in ``box`` (lower, upper); ``points(u, target, bounces, slopes)`` gives
    each :class:`InputPoint` (its gradient's ``index`` read). A step that does not bring |e|
    down is replaced by the step of the parabola through e, its slope and e at that step's
    end (:func:`_parabola_step`: to its root, or to its extreme where it has none), then
    halved (three times at most); where no u hits this ends at the closest approach, where e
    has its extreme along the input (after a bounce, at the apex of arc k), to within
    ``_CREEP``. Where a step leaves arc k or the slope is zero, where it stands.
    """
    low, high = box[0][index], box[1][index]

    def moved(value):
        return (value, u[1]) if index == 0 else (u[0], value)

    value = u[index]
    found = points(moved(value), target, bounces)
    for _ in range(10):
        if found is None or abs(found.error) < _HIT or found.gradient[index] == 0:
            break
        error, slope = found.error, found.gradient[index]
        step = -error / slope
        for attempt in range(5):
            trial = min(max(value + step, low), high)
            trial_found = points(moved(trial), target, bounces, False)
            if trial_found is not None and abs(trial_found.error) < abs(error):
                break
            if attempt == 0 and trial_found is not None and trial != value:
                step = _parabola_step(error, slope, trial - value, trial_found.error)
            else:
                step /= 2
        else:
            break
        gain = abs(error) - abs(trial_found.error)
        value = trial
        if gain < _CREEP:
            break                                   # at the closest approach, to _CREEP
        found = (trial_found if abs(trial_found.error) < _HIT else
                 points(moved(value), target, bounces))
    return moved(value)


def _miss_alone(error, *_) -> float:
    """|e| of a residual (e, ...): the size of a step that zeroes e alone."""
    return abs(error)


def _parabola_step(error, slope, x, error_at_x) -> float:
    """
    Return the step to the root of e(s) = error + slope s + c s^2 through e(x), nearest ahead.

    Ahead: the way Newton's step goes (-error / slope). Where the parabola has no root there
    (the closest approach misses), the step to its extreme; where it is a line, half of x.
    """
    curve = (error_at_x - error - slope * x) / (x * x)
    ahead = -error / slope
    if curve == 0:
        return x / 2
    disc = slope * slope - 4.0 * curve * error
    if disc >= 0:
        root = math.sqrt(disc)
        steps = [s for s in ((-slope + root) / (2 * curve), (-slope - root) / (2 * curve))
                 if s * ahead > 0]
        if steps:
            return min(steps, key=abs)
    extreme = -slope / (2 * curve)
    return extreme if extreme * ahead > 0 else x / 2


def _broyden(rows, du, dr):
    """Return the 2x2 Jacobian ``rows`` updated by Broyden's rank-one step: J du = dr after."""
    norm_sq = du[0] * du[0] + du[1] * du[1]
    if norm_sq == 0:
        return rows
    (a, b), (c, d) = rows
    gap = (dr[0] - (a * du[0] + b * du[1]), dr[1] - (c * du[0] + d * du[1]))
    return ((a + gap[0] * du[0] / norm_sq, b + gap[0] * du[1] / norm_sq),
            (c + gap[1] * du[0] / norm_sq, d + gap[1] * du[1] / norm_sq))


def _shortest_step(row, r):
    """Return the shortest step that zeroes a linear function of gradient ``row``, value r."""
    norm_sq = row[0] * row[0] + row[1] * row[1]
    return (0.0, 0.0) if norm_sq == 0 else (-r * row[0] / norm_sq, -r * row[1] / norm_sq)


class InputPoint(NamedTuple):
    """
    One input u's path at the target's range, in floats: what Newton reads.

    ``error`` e(u) [m] (plus any correction of the air's defect), ``gradient`` de/du, ``state``
    q0(u), ``launch_vz_gradient`` d v_z0 / du and ``path`` the path there (closed form, or the
    air model's). On the air model's paths also ``arrival_vz``, the ball's vertical velocity
    at the range, and its slopes in u.
    """

    error: float
    gradient: tuple
    state: list
    launch_vz_gradient: tuple
    path: PathPoint
    arrival_vz: float = math.nan
    arrival_vz_gradient: tuple | None = None


class _CorrectedPoints:
    """The airless e(u) plus a correction ``value`` of the air's height defect [m]."""

    def __init__(self, points, value: float):
        self.points, self.value = points, value

    def __call__(self, u, target, bounces, slopes=True) -> InputPoint | None:
        found = self.points(u, target, bounces, slopes)
        if self.value and found is not None:
            return InputPoint._make((found.error + self.value,) + found[1:])
        return found


class _MovingStart(NamedTuple):
    """Where a shot from a moving robot starts: the aim for T', T', its grid start and turn."""

    desired: AimResult       # the aim for near
    near: tuple              # T' (3)
    u: tuple                 # (duty cycle, lever angle)
    yaw: float               # the turn that faces the start's path to T' [rad]


class Inverter:
    """
    Eq. (23) for one reduced map: target -> (duty cycle, lever angle, yaw).

    The airless solver: closed-form paths with analytic gradients (:meth:`_point`), the
    Newton loops taking their point source as an argument. In air it holds an
    :class:`AirLayer`, which drives the same loops with corrected or air-model points.
    """

    def __init__(self, reduced: ReducedMap, ball: Ball, limits: AimLimits = AimLimits(),
                 grid: tuple[int, int] = (41, 21), reserve: tuple[float, float] = (0.0, 0.0),
                 start_from: 'Inverter | None' = None, defects: AirDefects | None = None):
        """
        Prepare the inversion of one reduced map: its grid start and the first step's box.

        ``reserve``: how far the first step keeps (duty cycle, lever angle) from the box's
        upper duty bound and from both lever bounds, so the second step can still make up for
        a lever that settles off its command or a low capacitor. ``start_from``: an inverter
        of a nearby reduced map (another ball offset or voltage of the same map) whose grid
        start, air defect table and last corrections this one reuses: they only pick where
        Newton starts on this map, and a new one then costs ~20 us instead of ~0.6 ms (25 ms
        with the air's table). ``defects``: the air's defect table to use (one of a nearby
        map: it only sets the first correction), instead of this map's own.
        """
        self.reduced, self.ball, self.limits = reduced, ball, limits
        self._full_box = (reduced.lower, reduced.upper)
        self._first_step_box = (reduced.lower + [0.0, reserve[1]],
                                reduced.upper - np.asarray(reserve))
        self._span = reduced.upper - reduced.lower
        # The same in floats, for the loops in floats.
        self._full_bounds, self._first_step_bounds = (
            tuple(side.tolist() for side in box) for box in (self._full_box, self._first_step_box))
        self._span_list = self._span.tolist()
        in_air = getattr(ball, 'in_air', False)
        if start_from is None:
            duty = np.linspace(reduced.lower[0], reduced.upper[0], grid[0])
            lever = np.linspace(reduced.lower[1], reduced.upper[1], grid[1])
            self.grid_inputs = np.stack(np.meshgrid(duty, lever, indexing='ij'),
                                        -1).reshape(-1, 2)
            self._grid_list = self.grid_inputs.tolist()      # the same, in floats
            self.grid_states = reduced.predict(self.grid_inputs)
            self._grid_speed_h = np.hypot(self.grid_states[:, 3], self.grid_states[:, 4])
            low, high = self._first_step_box
            inside = np.all((self.grid_inputs >= low) & (self.grid_inputs <= high), 1)
            # The grid start's rows: the grid points in the first step's box.
            self._start_list = [u for u, keep in zip(self._grid_list, inside.tolist()) if keep]
            self._start_inputs = self.grid_inputs[inside]            # the same, an array
            self._start_states = self.grid_states[inside]
            self._grid_paths = GridPaths(self._start_states, ball)
            self._airless_ball = ball.airless()
            air = AirLayer(self, defects or AirDefects(reduced, ball)) if in_air else None
        else:
            if not all(np.array_equal(a, b) for a, b in zip(start_from._first_step_box,
                                                            self._first_step_box)):
                raise ValueError('start_from must be an inverter of the same map and reserve')
            for name in ('grid_inputs', '_grid_list', 'grid_states', '_grid_speed_h',
                         '_start_list', '_start_inputs', '_start_states', '_grid_paths',
                         '_airless_ball'):
                setattr(self, name, getattr(start_from, name))
            air = None if start_from._air is None else start_from._air.shared(self)
        # The inner loop: closed-form paths with analytic gradients for the paper's ball; in
        # air the air layer's (see :class:`AirLayer`).
        self._air = air
        self._path_point = path_point
        self._last_point = (None, None)                      # (key, _point's answer)
        self._map_points: dict = {}                          # u -> _map_point(u)
        self._ball_range = math.hypot(*reduced.point(*reduced.lower.tolist())[0, 0:2])

    @staticmethod
    def _clip(u, box):
        return np.clip(u, *box)

    @staticmethod
    def _on_bound(u, box) -> tuple[str, ...]:
        names = ('duty_cycle', 'lever_angle')
        return tuple(name for name, v, lo, hi in zip(names, u, *box)
                     if abs(v - lo) < 1e-6 * (hi - lo) or abs(v - hi) < 1e-6 * (hi - lo))

    def desired_state(self, target, bounces: int, spin=(0.0, 0.0, 0.0)):
        """Return q0* of the paper's route: :func:`aim` from the ball turned to face the target."""
        heading = math.atan2(target[1], target[0])
        start = (self._ball_range * math.cos(heading), self._ball_range * math.sin(heading))
        # Without air: v_z0* only picks the arc, and the airless aim is cheap.
        return aim_one(target, self._airless_ball, self.limits, bounces, start, spin)

    def _paper_cost(self, desired):
        """L of eq. (23) over the grid: the horizontal and vertical launch speed errors."""
        want_h, want_z = np.hypot(desired[3], desired[4]), desired[5]
        return (self._grid_speed_h - want_h) ** 2 + (self.grid_states[:, 5] - want_z) ** 2

    def _paper_solve(self, desired, box):
        want_h, want_z = np.hypot(desired[3], desired[4]), desired[5]
        u = self.grid_inputs[np.argmin(self._paper_cost(desired))]
        for _ in range(8):                                   # Gauss-Newton on L (eq. 23)
            q, jac = self.reduced.predict(u), self.reduced.jacobian(u)
            speed_h = np.hypot(q[3], q[4])
            residual = np.array([speed_h - want_h, q[5] - want_z])
            rows = np.stack([(q[3] * jac[3] + q[4] * jac[4]) / speed_h, jac[5]])
            step = np.linalg.lstsq(rows, -residual, rcond=None)[0]
            u = self._clip(u + step, box)
            if np.max(np.abs(step)) < 1e-7:
                break
        return u

    def _point(self, u, target, bounces, slopes=True) -> InputPoint | None:
        """
        Return the closed-form path of one input: e(u), de/du, q0(u), d v_z0 / du, in floats.

        The chain rule: the path's gradient in q0 times the map's analytic Jacobian (always:
        ``slopes`` is the point sources' argument). None if the path misses arc k.
        """
        key = (u[0], u[1], bounces, *target)
        if self._last_point[0] == key:
            return self._last_point[1]
        q, d_duty, d_lever = self._map_point(u)
        found = None
        path = self._path_point(q, target, bounces, self.ball)
        if path.valid:
            gradient = path.gradient
            found = InputPoint(path.height_error,
                               (sum(map(operator.mul, gradient, d_duty)),
                                sum(map(operator.mul, gradient, d_lever))),
                               q, (d_duty[5], d_lever[5]), path)
        self._last_point = (key, found)
        return found

    def _map_point(self, u) -> list:
        """
        Return the map at input u in floats: [q0, d q0 / d duty, d q0 / d lever], kept.

        The grid starts recur over the targets (one in seven of the points of a plan in air).
        Read only; up to 1024 inputs are kept (~1 MB), then the store starts afresh.
        """
        key = (u[0], u[1])
        found = self._map_points.get(key)
        if found is None:
            if len(self._map_points) >= 1024:
                self._map_points.clear()
            found = self._map_points[key] = self.reduced.point(u[0], u[1]).tolist()
        return found

    def _start(self, desired, target, bounces, correction: _CorrectedPoints | None = None):
        """
        Return the grid point of the first step's box nearest to the direct route's solution.

        Nearest by the direct route's equations on arc k; None if no grid path meets the
        target's range on arc k.

        In air before the first bounce each grid path's airless error is corrected by the
        defect table (:meth:`AirLayer.start_defects`; a path it has no defect for, one that
        ends short of the range in air, is skipped), and the defect at the start goes to
        ``correction``, if given.
        """
        paths = self._grid_paths
        if paths is not None:
            error, valid = paths.height_error(target, bounces)
        else:
            error, _, _, valid = path_at_range(self._start_states, target, bounces, self.ball)
        if not valid.any():
            return None
        error = np.where(valid, error, np.inf)
        vz = self._start_states[:, 5] if paths is None else paths.vz
        vz_cost = (_VZ_WEIGHT * (vz - desired[5])) ** 2
        rows = self._start_list
        if self._air is not None and bounces == 0:
            defects = self._air.start_defects(math.hypot(target[0], target[1]))
            cost = np.fmin((error + defects) ** 2 + vz_cost, np.inf)     # nan: inf
            best = int(cost.argmin())
            if cost[best] < np.inf:
                if correction is not None:                   # the airless loop's correction
                    correction.value = float(defects[best])
                return rows[best]
        value = 0.0 if correction is None else correction.value
        return rows[((error + value) ** 2 + vz_cost).argmin()]

    def _direct_solve(self, points, u, target, bounces: int, want_z: float, box, apex=False):
        """
        Solve r(u) = [e(u), T (v_z0(u) - v_z0*)] = 0, T = 0.1 s, by Newton in floats.

        ``points(u, target, bounces, slopes=True)`` gives each :class:`InputPoint` (its
        slopes may be None without ``slopes``: a trial of the line search needs none). A
        backtracking line search keeps the path on arc k; where it runs into a bound of U,
        Newton on e alone along the input that is still free. ``apex``: on the air model's
        paths the second condition is the apex rule itself, T v_z = 0 at the target (the
        airless v_z0* puts the apex of arc k >= 1 there only without air). Returns u or None.
        """
        (low_duty, low_lever), (high_duty, high_lever) = (map(float, side) for side in box)
        span = self._span_list
        free = None                                          # both inputs free
        in_air = self._air is not None

        def clip(u):
            return (min(max(u[0], low_duty), high_duty), min(max(u[1], low_lever), high_lever))

        def residual(found):
            if free is None:
                arc = found.arrival_vz if apex else found.state[5] - want_z
                return (found.error, _VZ_WEIGHT * arc)
            return (found.error,)

        def rows_of(found):
            if free is None:
                d_arc = found.arrival_vz_gradient if apex else found.launch_vz_gradient
                return (found.gradient, (_VZ_WEIGHT * d_arc[0], _VZ_WEIGHT * d_arc[1]))
            return ((found.gradient[free],),)

        u = clip(tuple(map(float, u)))
        found = points(u, target, bounces, False)
        if found is None:
            return None
        for _ in range(20):
            r = residual(found)
            # Only the miss matters for accuracy; v_z0 just picks the arc: 5 cm/s moves its
            # apex by about 2 cm.
            if abs(r[0]) < _HIT and (free is not None or abs(r[1]) < _VZ_WEIGHT * 0.05):
                return np.array(u)
            if found.gradient is None:                       # the slopes where u stays
                found = points(u, target, bounces)
            rows = rows_of(found)
            judged = math.hypot                             # how a trial's residual is judged
            if free is not None:
                slope = rows[0][0]
                step = [0.0, 0.0]
                step[free] = -r[0] / slope if slope != 0 else 0.0
            else:
                step = _solve_2x2(rows, r)
                if max(abs(v) / w for v, w in zip(step, span)) > _MAX_STEP:
                    # The two conditions are nearly parallel here: a full step would throw u
                    # across the box to move v_z0 a little. Hit first: the shortest step that
                    # zeroes e.
                    if in_air and abs(r[0]) < _HIT:
                        # In air v_z0* is the airless aim's, and the air shot needs another:
                        # it hits already, and the backtracking would only fail.
                        return np.array(u)
                    step = _shortest_step(rows[0], r[0])
                    if in_air:
                        # The step zeroes e alone: judged by e alone, or the v_z0 condition
                        # the air shot cannot meet turns down a step that hits.
                        judged = _miss_alone
            wanted = (u[0] + step[0], u[1] + step[1])
            clipped = clip(wanted)
            if free is None and clipped != wanted:
                free = 0 if clipped[0] == wanted[0] else 1   # the first input still inside
                continue
            size = judged(*r)
            for _ in range(8):                               # backtracking
                trial = clip((u[0] + step[0], u[1] + step[1]))
                trial_found = points(trial, target, bounces, False)
                if trial_found is not None and judged(*residual(trial_found)) < size:
                    u, found = trial, trial_found
                    break
                step = (step[0] / 2, step[1] / 2)
            else:
                return np.array(u)
        return np.array(u)

    def _shortest_steps(self, points, u, target, bounces, box, free):
        """
        Zero the corrected e(u) from a u near its zero: shortest steps, in the box.

        A new correction moves the zero by millimetres, and u already meets the v_z0 condition
        (which only picks the arc): the shortest step keeps it. Along input ``free`` only, if
        given. None if a step leaves arc k or three do not reach the zero.
        """
        u = tuple(map(float, u))
        for _ in range(3):
            found = points(u, target, bounces)
            if found is None:
                return None
            if abs(found.error) < _HIT:
                return u
            row = found.gradient if free is None else tuple(
                v if i == free else 0.0 for i, v in enumerate(found.gradient))
            step = _shortest_step(row, found.error)
            u = tuple(min(max(v + d, lo), hi) for v, d, lo, hi in zip(u, step, *box))
        found = points(u, target, bounces)
        return u if found is not None and abs(found.error) < _HIT else None

    def first_step_from_motion(self, target, bounces: int, launch, tolerance: float, drift,
                               time: float) -> Solution | None:
        """
        Return step 1 of a shot after k >= 1 bounces at ``target`` from a moving robot, or None.

        The standing rule for T' (:meth:`_moving_start`: the standing target that the robot's
        drift carries to ``target``) picks the arc: its apex shot by
        :func:`~turtle_kick.model.map.moving_inverse.moving_apex`, its lowest-speed launch by
        :func:`~turtle_kick.model.map.moving_inverse.moving_lowest_speed` (the aim's v_z0*),
        in the first step's box, ``launch`` adding the robot's motion to the kick, from the
        grid start for T' turned to face it. Where the Newton stalls with one input on its
        bound of the box, the path through the target with that input held, or the nearest
        (:func:`~turtle_kick.model.map.moving_inverse.moving_pass`), as the standing apex
        Newton and direct route do (:meth:`_air_apex`, :meth:`_direct_solve`): the answer
        then, whether it hits or not. None where it stalls elsewhere or the aim has no shot
        for T'. The ball state is the kick after the turn, the time that of the apex (or the
        pass), the miss its distance from the target.
        """
        start = self._moving_start(target, bounces, drift, time)
        if start is None:
            return None
        solve = functools.partial(self._moving_newton, target=target, bounces=bounces,
                                  launch=launch, tolerance=tolerance)
        found = solve(start, time) if start.desired.strategy == APEX else None
        if found is None or found.miss >= tolerance:
            # The start's own time: T' again for it where it is off by more than _DRIFT_TIME
            # (the aim's time of a lowest-speed launch is its crossing's, which the direct
            # route may not take: 0.9 s in place of 1.6), before the lowest-speed Newton (its
            # t starts there) and after an apex Newton that does not hit.
            # An apex Newton again from the same grid inputs would end where the first did
            # (the turn is one of its unknowns): it is not run.
            crossing = self._crossing_time(start, bounces)
            off = crossing is not None and abs(crossing - time) > _DRIFT_TIME
            if off:
                first = start
                start = self._moving_start(target, bounces, drift, crossing)
                if start is not None and start.desired.strategy == LOWEST_SPEED:
                    again = self._crossing_time(start, bounces)
                    crossing = crossing if again is None else again
                elif (start is not None and found is not None and start.u == first.u
                      and first.desired.strategy == APEX):
                    start = None
            if start is not None and (off or start.desired.strategy == LOWEST_SPEED):
                again = solve(start, time if crossing is None else crossing)
                if again is not None and (found is None or again.miss < found.miss):
                    found = again
        bounds = self._first_step_bounds
        if found is not None and found.miss >= tolerance:
            on_bound = self._on_bound((found.duty_cycle, found.lever_angle), bounds)
            if len(on_bound) != 1:
                return None
            found = moving_pass(self._map_point, bounds, (found.duty_cycle, found.lever_angle),
                                found.yaw, found.time, target, bounces, launch, self.ball,
                                tolerance, free=1 if on_bound == ('duty_cycle',) else 0)
        return self._moving_solution(found, bounds)

    def _moving_start(self, target, bounces: int, drift, time: float) -> '_MovingStart | None':
        """
        Return the start of a shot from a moving robot for the drift's time ``time``, or None.

        T' = T - w t: the target moved back by the robot's straight drift ``drift`` (w, the
        horizontal velocity it adds to the ball [m/s]) over the time t of the flight to it;
        the aim for T' and its grid start, turned to face T'. None where the aim has no apex
        or lowest-speed shot for T', or no grid path meets its range.
        """
        tx, ty, tz = map(float, target)
        near = (tx - drift[0] * time, ty - drift[1] * time, tz)
        desired = self.desired_state(near, bounces)
        if not desired.reachable or desired.strategy not in (APEX, LOWEST_SPEED):
            return None
        u = self._start(desired.ball_state, near, bounces)
        if u is None:
            return None
        q = self._map_point(u)[0]
        return _MovingStart(desired, near, u, math.atan2(near[1], near[0])
                            - math.atan2(q[4], q[3]))

    def _crossing_time(self, start: '_MovingStart', bounces: int) -> float | None:
        """Return when the standing path of the start meets T''s range on arc k, or None."""
        q = self._map_point(start.u)[0]
        crossing = air_range_point(turned(q, start.yaw), start.near, bounces, self.ball)
        return crossing.time if crossing.valid else None

    def _moving_newton(self, start: '_MovingStart', time: float, target, bounces: int, launch,
                       tolerance: float) -> MovingShot | None:
        """Return the shot on the standing rule's arc of the start: Newton from ``start``."""
        if start.desired.strategy == APEX:
            return moving_apex(self._map_point, self._first_step_bounds, start.u, start.yaw,
                               target, bounces, launch, self.ball, tolerance)
        return moving_lowest_speed(
            self._map_point, self._first_step_bounds, start.u, start.yaw, time, target,
            bounces, launch, self.ball, float(start.desired.ball_state[5]), _VZ_WEIGHT,
            tolerance)

    def pass_from_motion(self, lever_angle: float, target, bounces: int, launch, duty: float,
                         yaw: float, time: float, tolerance: float) -> Solution | None:
        """
        Return step 2 of a shot from a moving robot: through ``target`` on arc k, or None.

        :func:`~turtle_kick.model.map.moving_inverse.moving_pass` at the lever angle held,
        over the whole box, from step 1's duty cycle, turn and time. The ball state is the
        kick after the turn, the time when the path passes the target, the miss its distance
        there.
        """
        lower, upper = self._full_bounds
        lever = min(max(float(lever_angle), lower[1]), upper[1])
        return self._moving_solution(moving_pass(
            self._map_point, self._full_bounds, (duty, lever), yaw, time, target, bounces,
            launch, self.ball, tolerance), self._full_bounds)

    def first_step_at_lever(self, lever_angle: float, target, launch, duty: float, yaw: float,
                            time: float, tolerance: float) -> Solution | None:
        """
        Return step 1 of a straight shot from a moving robot at a lever angle, or None.

        The path through ``target`` before the first bounce at the lever angle held (a
        standing plan's for a nearby target), from that plan's duty cycle, turn and time
        (:func:`~turtle_kick.model.map.moving_inverse.moving_pass`), in the first step's box.
        Where the duty cycle runs into its bound there (a robot driving away needs a harder
        kick than the standing plan gave), the same with the duty cycle held at that bound and
        the lever angle free. None where neither reaches the target within ``tolerance``:
        it gives up instead of searching for the nearest pass.
        """
        bounds = self._first_step_bounds
        lower, upper = bounds
        u = (duty, min(max(float(lever_angle), lower[1]), upper[1]))
        found = moving_pass(self._map_point, bounds, u, yaw, time, target, 0, launch,
                            self.ball, tolerance, nearest=False)
        if (found is not None and found.miss >= tolerance
                and self._on_bound((found.duty_cycle, found.lever_angle), bounds)
                == ('duty_cycle',)):
            found = moving_pass(self._map_point, bounds, (found.duty_cycle, found.lever_angle),
                                found.yaw, found.time, target, 0, launch, self.ball, tolerance,
                                free=1, nearest=False)
        if found is None or found.miss >= tolerance:
            return None
        return self._moving_solution(found, bounds)

    def _moving_solution(self, found: MovingShot | None, bounds) -> Solution | None:
        if found is None:
            return None
        inputs = (found.duty_cycle, found.lever_angle)
        return Solution(*inputs, found.yaw, np.array(found.kick), found.time, found.miss,
                        self._on_bound(inputs, bounds), 'direct')

    def solve_duty(self, lever_angle: float, target, bounces: int, duty_cycle: float):
        """
        Solve the second step of a shot: the duty cycle for a lever angle now fixed.

        Over the whole box.
        """
        lower, upper = self._full_bounds
        target = tuple(map(float, target))
        lever = min(max(float(lever_angle), lower[1]), upper[1])
        duty = min(max(float(duty_cycle), lower[0]), upper[0])

        def newton(u, points=self._point, exact=False):      # Newton on e(d)
            return _newton_along(points, (u[0], lever), 0, target, bounces, (lower, upper))

        air = self._air
        if air is None:
            return self.evaluate(newton((duty, lever)), target, bounces, 'direct')
        solution = None
        if bounces == 0:
            u = air.corrected(newton, (duty, lever), target, bounces, (lower, upper), free=0)
            solution = self.evaluate(u, target, bounces, 'direct')
        return air.fallback(solution, newton, (duty, lever), target, bounces, None,
                            free=(0,))

    def evaluate(self, u, target, bounces: int, route: str, box=None,
                 exact: bool = False) -> Solution | None:
        """
        Return what inputs u do to the ball; None if the path never reaches arc k's target.

        ``box`` is the one u was solved in (default: the whole map), for ``on_bound``. In air
        the miss, yaw and time are the air model's; ``exact``: u was solved on the air model's
        paths, and the closed-form path need not reach arc k.
        """
        u, target = (float(u[0]), float(u[1])), tuple(map(float, target))
        if exact:
            q = self._map_point(u)[0]
        else:
            found = self._point(u, target, bounces)
            if found is None:
                return None
            q = found.state
            error, yaw, t = found.path[:3]
        if self._air is not None:
            error, yaw, t, valid, _ = self._air.arrival(u, q, target, bounces)
            if not valid:
                return None
        return Solution(u[0], u[1], yaw, np.array(turned(q, yaw)), t, abs(error),
                        self._on_bound(u, self._full_bounds if box is None else
                                       self._first_step_bounds if box is self._first_step_box
                                       else box), route)

    def solve(self, target, bounces: int = 0, route: str = 'direct', spin=(0.0, 0.0, 0.0),
              start=None):
        """
        Solve for the inputs that put the ball through ``target`` (3,) after ``bounces`` bounces.

        Returns ``(solution, reason)``: a :class:`Solution` (None when unreachable) and why not.
        ``spin`` is the spin the paper's route assumes for q0*. ``start`` (duty cycle, lever
        angle): where the direct route's Newton starts instead of the grid start (the solution
        of a nearby target; the grid start stays the fallback's restart).
        """
        if route not in ROUTES:
            raise ValueError(f'route must be one of {ROUTES}')
        box = self._first_step_box
        target = (tuple(map(float, target)) if type(target) is tuple else
                  tuple(np.asarray(target, dtype=float).tolist()))
        desired = self.desired_state(target, bounces, spin)
        if not desired.reachable:
            return None, desired.reason
        air = self._air
        if route == 'paper':
            u = self._paper_solve(desired.ball_state, box)
        else:
            real_apex = bounces > 0 and desired.strategy == APEX
            want_z = float(desired.ball_state[5])

            def direct(u, points=self._point, exact=False):
                if u is None:                                # the grid start
                    correction = points if isinstance(points, _CorrectedPoints) else None
                    u = self._start(desired.ball_state, target, bounces, correction)
                    if u is None:
                        return None
                return self._direct_solve(points, u, target, bounces, want_z, box,
                                          real_apex and exact)

            if air is None:
                u = direct(start)
            elif bounces == 0:
                u = air.corrected(direct, start, target, bounces, self._first_step_bounds)
            else:
                # After a bounce the airless aim's v_z0* (its apex rule in vacuum) asks for
                # a rebound the air does not give: the correction stalls on it (every one of
                # 40 random targets). The airless solution is the start: of Newton on the
                # apex of arc k in air, for the apex rule (first from ``start``, a nearby
                # target's answer in air, if given), else of the fallback; where the apex
                # stalls on a bound of U, the closest approach with that input held is the
                # answer (its reason then names the bound).
                if real_apex and start is not None:
                    solution = self._air_apex(start, target, bounces, box)
                    if solution is not None:
                        return solution, ''
                u = direct(start)
                if real_apex and u is not None:
                    solution = self._air_apex(u, target, bounces, box, held=True)
                    if solution is not None:
                        return solution, ''
        solution = None if u is None else self.evaluate(u, target, bounces, route, box)
        if air is not None and route == 'direct':           # the fallback, and k >= 1
            solution = air.fallback(
                solution, direct, None if u is None else tuple(u), target, bounces, box,
                lambda: air.grid_start(target, bounces, box, want_z, real_apex))
        if solution is None:
            return None, f'no input in U reaches the target after {bounces} bounce(s)'
        return solution, ''

    def _air_apex(self, u, target, bounces: int, box, held=False) -> Solution | None:
        """
        Return the apex Newton's solution in air from u (:meth:`AirLayer.apex`) if it hits.

        ``held``: where it stalls with an input on a bound of the box (the apex would need a
        lever or a duty cycle beyond it), the closest approach along the other input with that
        one held (:func:`_newton_along` on the air model's paths, two air paths a step),
        whether it hits or not: on 299 random one-bounce targets it planned 13 that the
        fallback's Newton and grid restart did not (5 through the target, 8 within the
        planner's 2 cm), came closer on 4 that both planned, lost none, and took 3 ms where
        the fallback took 8 (the median of the targets not hit at the apex).
        """
        air, bounds = self._air, self._first_step_bounds
        found, hit = air.apex(u, target, bounces, bounds)
        if found is not None and not hit and held:
            on_bound = self._on_bound(found, bounds)
            if len(on_bound) != 1:
                return None
            free = 1 if on_bound == ('duty_cycle',) else 0
            found = _newton_along(functools.partial(air.point, inputs=(free,)), found, free,
                                  target, bounces, bounds)
            return self.evaluate(found, target, bounces, 'direct', box, exact=True)
        if not hit:
            return None
        solution = self.evaluate(found, target, bounces, 'direct', box, exact=True)
        return solution if solution is not None and solution.miss < _AIR_HIT else None


class AirLayer:
    """
    The air on top of an :class:`Inverter`'s airless solver.

    Before the first bounce the direct route runs the airless loop on e(u) plus a correction
    of the height error that one integrated path in air sets (defect correction,
    :meth:`corrected`); after a bounce, and where that does not hit, Newton runs on the air
    model's paths themselves from the airless solution (:meth:`fallback`).
    """

    def __init__(self, inverter: Inverter, defects: AirDefects, last_correction=None):
        self.inverter, self.ball, self.defects = inverter, inverter.ball, defects
        self._last_correction = {} if last_correction is None else last_correction
        self._last_point = (None, None)                      # (key, point's answer)
        self._last_arrival = (None, None)                    # (key, arrival's answer)
        self._arc_starts = {}                # (box, bounces) -> the grid start's flights
        self._start_rows = None              # the grid start rows' defects, when first needed

    def shared(self, inverter: Inverter) -> 'AirLayer':
        """Return the air layer of a nearby map's inverter: this table and last corrections."""
        return AirLayer(inverter, self.defects, self._last_correction)

    def arrival(self, u, q, target, bounces) -> RangePoint:
        """Return the air model's path of input u (state q) at the target's range, cached."""
        key = (u[0], u[1], bounces, *target)
        if self._last_arrival[0] != key:
            self._last_arrival = (key, air_range_point(q, target, bounces, self.ball))
        return self._last_arrival[1]

    def point(self, u, target, bounces, slopes=True, inputs=(0, 1)) -> InputPoint | None:
        """
        Return the air model's path of one input with its slopes in u (:func:`air_point_along`).

        The fallback's point source; None if the path misses arc k. Without ``slopes`` the
        path alone (one air path instead of three), its slopes None. ``inputs``: the slopes
        along these inputs only (0 the duty cycle, 1 the lever angle; one air path each), the
        others NaN.
        """
        key = (u[0], u[1], bounces, *target, inputs)
        if self._last_point[0] == key:
            return self._last_point[1]
        q, d_duty, d_lever = self.inverter._map_point(u)
        base = self.arrival(u, q, target, bounces)
        if not base.valid:
            found = None
        elif not slopes:
            return InputPoint(base.height_error, None, q, (d_duty[5], d_lever[5]),
                              PathPoint(*base[:4], ()), base.vertical_velocity)
        else:
            directions = (d_duty, d_lever)
            path, along, vz_along = air_point_along(q, [directions[i] for i in inputs], target,
                                                    bounces, self.ball, base)
            gradient, vz_slopes = [math.nan, math.nan], [math.nan, math.nan]
            for i, slope, vz_slope in zip(inputs, along, vz_along):
                gradient[i], vz_slopes[i] = slope, vz_slope
            found = InputPoint(path.height_error, tuple(gradient), q, (d_duty[5], d_lever[5]),
                               PathPoint(*path[:4], ()), path.vertical_velocity,
                               tuple(vz_slopes))
        self._last_point = (key, found)
        return found

    def start_defects(self, target_range: float) -> np.ndarray:
        """
        Return the defect table's D at the range for each grid start row (before a bounce).

        Nan where the table has none (the path ends short in air): the start then skips it.
        The rows' table (:meth:`AirDefects.at_inputs`) is made once per grid and kept by the
        table (for the layers of nearby maps, and a grid start made again after a learned
        correction: the same inputs).
        """
        if self._start_rows is None:
            self._start_rows = self.defects.at_inputs(self.inverter._start_inputs, 0)
        return at_range(self._start_rows, target_range)

    def corrected(self, solve, u, target, bounces: int, box, free=None):
        """
        Solve e_air(u) = 0 by defect correction on the airless loop: u = ``solve(u, points)``.

        ``solve`` zeroes the airless e(u) plus the correction c (``points``); the air
        evaluation of that one path
        (:func:`~turtle_kick.model.air.path_point.air_range_point`) gives the defect
        d = e_air - e_airless there, and the next c is the zero of the secant model
        e_airless + d_n + m (e_airless - e_airless_n) of the defects seen so far (m = 0 at
        first: c = d_n), until the air misses by less than ``_HIT``. The first c is the last
        solve's for this arc count (the air effect changes slowly over the targets).
        """
        inverter = self.inverter
        points = _CorrectedPoints(inverter._point, self._last_correction.get(bounces, 0.0))
        seen = None                                          # (e_airless, d) of the last step
        u = solve(u, points)
        for _ in range(_AIR_ITERATIONS):
            found = None if u is None else points(tuple(u), target, bounces)
            if found is None:
                return u
            air = self.arrival(tuple(u), found.state, target, bounces)
            if not air.valid or abs(air.height_error) < _AIR_HIT:
                break
            airless = found.error - points.value
            defect = air.height_error - airless
            slope = 0.0
            if seen is not None and abs(airless - seen[0]) > 1e-6:
                slope = min(max((defect - seen[1]) / (airless - seen[0]), -0.5), 0.5)
            seen = (airless, defect)
            points.value = (defect - slope * airless) / (1.0 + slope)
            u = (inverter._shortest_steps(points, u, target, bounces, box, free)
                 or solve(u, points))
        self._last_correction[bounces] = points.value
        return u

    def fallback(self, solution, solve, u, target, bounces, box, restart=None, free=(0, 1)):
        """
        Return ``solution``, or the fallback's where the defect correction did not hit.

        The fallback: ``solve(u, points, exact=True)`` with Newton on the air model's paths
        (:meth:`point`: three air paths per step, two where only one input is ``free``);
        where that does not hit either, ``solve`` again from ``restart()`` if given. The best
        of them.
        """
        if solution is not None and solution.miss < _AIR_HIT:
            return solution
        points = functools.partial(self.point, inputs=free)

        for start in (lambda: u, restart):
            if start is None:
                break
            found = solve(start(), points, exact=True)       # None: no input reaches it
            exact = None if found is None else self.inverter.evaluate(
                found, target, bounces, 'direct', box, exact=True)
            if solution is None or (exact is not None and exact.miss < solution.miss):
                solution = exact
            if solution is not None and solution.miss < _AIR_HIT:
                break
        return solution

    def apex(self, u, target, bounces: int, box) -> tuple[tuple | None, bool]:
        """
        Return (u, True): the input whose arc k has its apex at the target, by the air model.

        Newton's method from u (the airless solution) on r(u) = (z_apex(u) - z_T,
        rho_apex(u) - rho_T): the apex of arc k
        (:func:`~turtle_kick.model.air.path_point.apex_from`) against the target's height and
        its range from the robot centre. The apex moves with the kick's speed and angle alike,
        where the ball's vertical velocity at the target's range (what :meth:`fallback`
        zeroes) barely tells them apart: a step shrinks r about a hundredfold, and two steps
        hit. The slopes by :func:`_slopes_along` (three air paths) at the start, then updated
        by Broyden's rule (one path a step), measured again where a step by the updated ones
        does not shrink r. Done when the apex is within ``_HIT`` of the target's height and
        ``_APEX_RANGE`` of its range. Inside ``box``; where the step does not shrink r, half of
        it (a shorter one could not halve r, by the linear model). (u, False) where r does not
        shrink by half on measured slopes (the apex cannot reach the target inside U: u is
        where it stalled, or the bound of U the step ran into) or after ``_APEX_ITERATIONS``
        steps; (None, False) where arc k does not exist.
        """
        (low_duty, low_lever), (high_duty, high_lever) = box
        target_range, height, ball = math.hypot(target[0], target[1]), target[2], self.ball
        map_point = self.inverter._map_point

        def flown(q):                            # (arc k's start, r): the start is reused
            start = arc_start(q, bounces, ball)
            apex = apex_from(start, ball)
            return start, (None if apex is None else
                           (apex.height - height, apex.distance - target_range))

        def clip(u):
            return (min(max(u[0], low_duty), high_duty), min(max(u[1], low_lever), high_lever))

        u = clip(tuple(map(float, u)))
        q, d_duty, d_lever = map_point(u)
        (start, r), rows, measured = flown(q), None, False
        for _ in range(_APEX_ITERATIONS):
            if r is None:
                return None, False
            if abs(r[0]) < _HIT and abs(r[1]) < _APEX_RANGE:
                # The plan's evaluation flies this path to the target's range: from its arc.
                self._last_arrival = ((u[0], u[1], bounces, *target),
                                      range_point_from(start, target, bounces, ball))
                return u, True
            if rows is None:
                (height_duty, range_duty), (height_lever, range_lever) = _slopes_along(
                    lambda q: flown(q)[1], q, (d_duty, d_lever), r, ball)
                rows, measured = ((height_duty, height_lever), (range_duty, range_lever)), True
            step, size = _solve_2x2(rows, r), math.hypot(*r)
            wanted = clip((u[0] + step[0], u[1] + step[1]))   # where the full step goes in U
            for _ in range(2):              # the step, then half of it: less cannot halve r
                trial = clip((u[0] + step[0], u[1] + step[1]))
                trial_start, trial_r = flown(map_point(trial)[0])
                if trial_r is not None and math.hypot(*trial_r) < size:
                    break
                step = (step[0] / 2, step[1] / 2)
            else:
                trial_r = None
            stalled = trial_r is None or math.hypot(*trial_r) > _APEX_STALL * size
            if stalled and measured:                         # the apex cannot reach it in U:
                # where the step would take it, if that is a bound of U, else where it stands
                return (wanted if self.inverter._on_bound(wanted, box) else u), False
            if trial_r is None:
                rows = None                                  # measure the slopes again
                continue
            rows, measured = (None if stalled else _broyden(
                rows, (trial[0] - u[0], trial[1] - u[1]),
                (trial_r[0] - r[0], trial_r[1] - r[1]))), False
            u, r, start = trial, trial_r, trial_start
            q, d_duty, d_lever = map_point(u)
        return u, False

    def grid_start(self, target, bounces: int, box, want_z: float, real_apex: bool):
        """
        Return the best input of a coarse grid over ``box`` by the air model's paths, or None.

        The fallback's second start, where the path of the airless solution misses arc k in
        air: 13 x 9 air paths, the direct route's cost of each. Their flights up to arc k do
        not depend on the target: integrated once per box and arc count (:func:`arc_start`),
        so a target costs arc k alone.
        """
        best, best_cost = None, math.inf
        for duty, lever, vz0, start in self._grid_arcs(box, bounces):
            point = range_point_from(start, target, bounces, self.ball)
            if point.valid:
                arc = point.vertical_velocity if real_apex else vz0 - want_z
                cost = point.height_error ** 2 + (_VZ_WEIGHT * arc) ** 2
                if cost < best_cost:
                    best, best_cost = (duty, lever), cost
        return best

    def _grid_arcs(self, box, bounces: int):
        """Return (duty, lever, v_z0, :class:`ArcStart`) of the 13 x 9 grid over ``box``."""
        key = (tuple(box[0]), tuple(box[1]), bounces)
        arcs = self._arc_starts.get(key)
        if arcs is None:
            reduced, arcs = self.inverter.reduced, []
            for duty in np.linspace(box[0][0], box[1][0], 13).tolist():
                for lever in np.linspace(box[0][1], box[1][1], 9).tolist():
                    q = reduced.point(duty, lever)[0].tolist()
                    arcs.append((duty, lever, q[5], arc_start(q, bounces, self.ball)))
            self._arc_starts[key] = arcs
        return arcs
