"""
The inverse of the free-ball model: a 3-D target -> the initial ball state (sections II-C, V-B).

The ball is kicked from the floor (z = R_b) at a horizontal position p_0 with an assumed spin
w_0. Let D be the target's horizontal offset from p_0 and h = z_target - R_b.

k = 0 (the paper's rule, section V-B): reach the target at the apex of the flight,
v_z = sqrt(2 g h), T = v_z / g, v_h = D / T. Where that needs more than ``max_speed``, kick at
``fallback_speed`` V and pick the *lower* of the two launch angles through the target,
tan(theta) = (V^2 - sqrt(V^4 - g (g d^2 + 2 h V^2))) / (g d). Why the lower one: when the apex
shot is faster than V, both angles meet the target on the way down, but the lower one is the
continuation of the apex shot, arrives at the shallower slope (so a distance error moves the
impact height least, the paper's concern) and flies the shortest time.

k >= 1: bounce j leaves the floor at eps^j v_z0, so arc k starts at
T_k = (2 v_z0 / g) (1 - eps^k) / (1 - eps). The first bounce turns v_h0 into
v_h1 = (v_h0 + alpha R (w_0 x n)) / (1 + alpha), kept from then on, so with
A = T_k - t_1 + tau the offset D = v_h0 t_1 + v_h1 A is linear in v_h0:
v_h0 = (D - alpha R (w_0 x n) A / (1 + alpha)) / (t_1 + A / (1 + alpha)).
The free variable v_z0 is chosen by this rule: the target at the apex of arc k if that needs at
most ``max_speed``; otherwise the lowest launch speed that passes through the target on arc k
(rising or falling), found by a grid and golden-section search over v_z0 for the whole batch.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from turtle_kick.model.air import aim as air_aim
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.flight import bounce_spacing

APEX = 'apex'
FALLBACK_DESCENDING = 'fallback_speed_descending'
LOWEST_SPEED = 'lowest_speed'
_GOLDEN = 0.618033988749895      # (sqrt 5 - 1) / 2
#: 1 + index of the lowest set bit of a 5-bit failure mask (0 for none).
_FIRST_FAILURE = np.array([0] + [(m & -m).bit_length() for m in range(1, 32)])


@dataclass(frozen=True)
class AimLimits:
    """Speed limits of the kick: the paper's 12 m/s maximum and 10 m/s fallback (section V-B)."""

    max_speed: float = 12.0
    fallback_speed: float = 10.0

    def __post_init__(self):
        if not 0 < self.fallback_speed <= self.max_speed:
            raise ValueError('need 0 < fallback_speed <= max_speed')


@dataclass(frozen=True)
class AimResult:
    """
    Initial ball states for a batch of targets; unreachable ones are NaN with a reason.

    ``ball_state`` (..., 9), ``time_of_arrival`` (...), ``reachable`` (...) bool, ``strategy``
    and ``reason`` (...) object arrays of str ('' where not applicable; plain str for a single
    target).
    """

    ball_state: np.ndarray
    time_of_arrival: np.ndarray
    reachable: np.ndarray
    strategy: np.ndarray
    reason: np.ndarray


def _launch_state(ball_position, radius, v_h, v_z, spin):
    q = np.empty(np.shape(v_z) + (9,))
    q[..., 0:2] = ball_position
    q[..., 2] = radius
    q[..., 3:5] = v_h
    q[..., 5] = v_z
    q[..., 6:9] = spin
    return q


def _fallback(distance, h, g, v):
    """Return the lower launch at speed v through (distance, h): (v_h, v_z, discriminant)."""
    with np.errstate(divide='ignore', invalid='ignore'):
        disc = v ** 4 - g * (g * distance * distance + 2 * v * v * h)
        tan = (v * v - np.sqrt(np.maximum(disc, 0.0))) / (g * distance)
        vh = v / np.sqrt(1.0 + tan * tan)
    return vh, vh * tan, disc


def _direct(offset, distance, h, ball: Ball, limits: AimLimits):
    """
    Compute the k = 0 shot: apex shot, else the low fallback-speed shot.

    Returns (v_h, v_z, T, apex, ok).
    """
    g, v = ball.gravity, limits.fallback_speed
    with np.errstate(divide='ignore', invalid='ignore'):
        vz_apex = np.sqrt(np.maximum(2 * g * h, 0.0))
        vh_apex = g * distance / vz_apex
        apex = (h > 0) & (vh_apex * vh_apex + vz_apex * vz_apex <= limits.max_speed ** 2)
        vh_fb, vz_fb, disc = _fallback(distance, h, g, v)
        vh = np.where(apex, vh_apex, vh_fb)
        vz = np.where(apex, vz_apex, vz_fb)
        v_h = offset * (vh / distance)[..., None]
        flight_time = distance / vh
    return v_h, vz, flight_time, apex, apex | (disc >= 0)


def _after_bounces(offset, h, k, spin, ball: Ball, vz0, rising):
    """Compute, for k >= 1, launch horizontal velocity and arrival time for v_z0 on one branch."""
    g, eps, a, r = ball.gravity, ball.restitution, ball.alpha, ball.radius
    u = eps ** k * vz0
    root = np.sqrt(np.maximum(u * u - 2 * g * h, 0.0))
    tau = np.where(rising, u - root, u + root) / g
    t1 = 2 * vz0 / g
    arc_start = t1 + bounce_spacing(eps ** k, eps, g) * vz0
    since_first = arc_start - t1 + tau
    spin_cross_n = np.stack([spin[..., 1], -spin[..., 0]], -1)
    v_h = ((offset - a * r * spin_cross_n * (since_first / (1 + a))[..., None])
           / (t1 + since_first / (1 + a))[..., None])
    return v_h, arc_start + tau


def _after_bounces_one(ox, oy, h, k, spin, ball: Ball, vz0, rising):
    """
    :func:`_after_bounces` for one target in floats: ((v_x, v_y), arrival time).

    The same operations in the same order (bit for bit), so that the lowest-speed search
    in floats takes the batch's every decision. Every v_z0 it is called with is positive (at
    least the rolling speed), so the denominator is.
    """
    g, eps, a, r = ball.gravity, ball.restitution, ball.alpha, ball.radius
    u = eps ** k * vz0
    root = math.sqrt(max(u * u - 2 * g * h, 0.0))
    tau = (u - root if rising else u + root) / g
    t1 = 2 * vz0 / g
    arc_start = t1 + bounce_spacing(eps ** k, eps, g) * vz0
    since_first = arc_start - t1 + tau
    lead, share = since_first / (1 + a), t1 + since_first / (1 + a)
    return (((ox - a * r * spin[1] * lead) / share, (oy - a * r * -spin[0] * lead) / share),
            arc_start + tau)


def _speed(v_h, vz):
    """Return the launch speed |(v_h, v_z)| (v_h (..., 2)): one rounding for both codes."""
    return np.sqrt(np.sum(v_h * v_h, axis=-1) + vz * vz)


def _speed_one(v_h, vz):
    """:func:`_speed` in floats, bit for bit."""
    return math.sqrt(v_h[0] * v_h[0] + v_h[1] * v_h[1] + vz * vz)


#: The lowest-speed search's grid over [v_z,min, v_z,max] (as shares of it), then the golden
#: section's iterations on the two cells around its best point.
_SEARCH_GRID, _GOLDEN_STEPS = np.linspace(0.0, 1.0, 48), 40


def _lowest_speed(offset, h, k, spin, ball: Ball, limits: AimLimits):
    """Find, for k >= 1, the launch with the lowest speed through the target on arc k."""
    eps = ball.restitution
    vz_min = (np.maximum(np.sqrt(2 * ball.gravity * np.maximum(h, 0.0)), ball.rolling_speed)
              / eps ** k)
    grid = _SEARCH_GRID

    def speed(vz0, rising):
        v_h, _ = _after_bounces(offset[..., None, :], h[..., None], k, spin[..., None, :], ball,
                                vz0, rising)
        return _speed(v_h, vz0)

    lo = vz_min[..., None]
    hi = np.maximum(limits.max_speed, vz_min)[..., None]
    step = (hi - lo) / (grid.size - 1)
    best_speed, best_vz, best_rising = None, None, None
    for rising in (True, False):
        vz = lo + (hi - lo) * grid
        i = np.argmin(speed(vz, rising), axis=-1)[..., None]
        a = np.maximum(np.take_along_axis(vz, i, -1) - step, lo)
        b = np.minimum(np.take_along_axis(vz, i, -1) + step, hi)
        c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)   # golden section on [a, b]
        at_c, at_d = speed(c, rising), speed(d, rising)
        for _ in range(_GOLDEN_STEPS):      # one new point a step: the other one is kept
            left = at_c < at_d
            a, b = np.where(left, a, c), np.where(left, d, b)
            new = np.where(left, b - _GOLDEN * (b - a), a + _GOLDEN * (b - a))
            at_new = speed(new, rising)
            c, d = np.where(left, new, d), np.where(left, c, new)
            at_c, at_d = np.where(left, at_new, at_d), np.where(left, at_c, at_new)
        vz0 = 0.5 * (a + b)[..., 0]
        s = speed(vz0[..., None], rising)[..., 0]
        if best_speed is None:
            best_speed, best_vz, best_rising = s, vz0, np.full(s.shape, rising)
        else:
            take = s < best_speed
            best_speed = np.where(take, s, best_speed)
            best_vz = np.where(take, vz0, best_vz)
            best_rising = np.where(take, rising, best_rising)
    return best_speed, best_vz, best_rising


def _lowest_speed_one(ox, oy, h, k, spin, ball: Ball, limits: AimLimits):
    """
    :func:`_lowest_speed` for one target in floats: (speed, v_z0, rising).

    The batch's grid, golden section and ties, operation for operation (tested equal).
    """
    eps = ball.restitution
    lo = max(math.sqrt(2 * ball.gravity * max(h, 0.0)), ball.rolling_speed) / eps ** k
    hi = max(limits.max_speed, lo)
    step = (hi - lo) / (len(_SEARCH_GRID) - 1)

    def speed(vz0, rising):
        return _speed_one(_after_bounces_one(ox, oy, h, k, spin, ball, vz0, rising)[0], vz0)

    vz = [lo + (hi - lo) * share for share in _SEARCH_GRID.tolist()]
    best = None
    for rising in (True, False):
        speeds = [speed(v, rising) for v in vz]
        middle = vz[speeds.index(min(speeds))]
        a, b = max(middle - step, lo), min(middle + step, hi)
        c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
        at_c, at_d = speed(c, rising), speed(d, rising)
        for _ in range(_GOLDEN_STEPS):
            if at_c < at_d:
                b, d, at_d = d, c, at_c
                c = b - _GOLDEN * (b - a)
                at_c = speed(c, rising)
            else:
                a, c, at_c = c, d, at_d
                d = a + _GOLDEN * (b - a)
                at_d = speed(d, rising)
        vz0 = 0.5 * (a + b)
        found = (speed(vz0, rising), vz0, rising)
        if best is None or found[0] < best[0]:
            best = found
    return best


def aim(target, ball: Ball, limits: AimLimits = AimLimits(), bounces: int = 0,
        ball_position=(0.0, 0.0), spin=(0.0, 0.0, 0.0)) -> AimResult:
    """
    Compute the initial ball state whose path passes through ``target`` after ``bounces`` bounces.

    ``target`` is (..., 3). ``ball_position`` (..., 2) is where the ball lies on the floor,
    ``spin`` (..., 3) the spin the kick is assumed to give (only bounces feel it). Raises
    ValueError for non-finite input or a negative bounce count; an unreachable target is a
    result with ``reachable`` False.
    """
    target = np.asarray(target, dtype=float)
    ball_position = np.asarray(ball_position, dtype=float)
    spin = np.asarray(spin, dtype=float)
    if ball.in_air:
        return _aim_in_air(target, ball, limits, bounces, ball_position, spin)
    if target.shape[-1:] != (3,) or ball_position.shape[-1:] != (2,) or spin.shape[-1:] != (3,):
        raise ValueError('target needs 3 coordinates, ball_position 2, spin 3')
    if not (np.isfinite(target).all() and np.isfinite(ball_position).all()
            and np.isfinite(spin).all()):
        raise ValueError('target, ball position and spin must be finite')
    if int(bounces) != bounces or bounces < 0:
        raise ValueError('bounces must be a whole number >= 0')
    bounces = int(bounces)
    if target.shape == (3,) and ball_position.shape == (2,) and spin.shape == (3,):
        return _aim_one(target.tolist(), ball, limits, bounces, ball_position.tolist(),
                        spin.tolist())
    with np.errstate(over='ignore', invalid='ignore'):   # huge targets: inf, then refused
        return _aim_batch(target, ball, limits, bounces, ball_position, spin)


def aim_one(target, ball: Ball, limits: AimLimits = AimLimits(), bounces: int = 0,
            ball_position=(0.0, 0.0), spin=(0.0, 0.0, 0.0)) -> AimResult:
    """
    Compute :func:`aim` for one target (3 numbers): the planner's call, in plain floats.

    The same answers as :func:`aim` (the same code once the input is checked), without its
    numpy checks where the input is one target, ball position and spin in finite floats.
    """
    values = [float(v) for v in (*target, *ball_position, *spin)]
    if (len(target) == 3 and len(ball_position) == 2 and len(values) == 8
            and type(bounces) is int and bounces >= 0 and not ball.in_air
            and all(map(math.isfinite, values))):
        return _aim_one(values[0:3], ball, limits, bounces, values[3:5], values[5:8])
    return aim(target, ball, limits, bounces, ball_position, spin)


def _aim_batch(target, ball: Ball, limits: AimLimits, bounces: int, ball_position, spin
               ) -> AimResult:
    """Compute :func:`aim` for checked arrays: the batch code."""
    offset = target[..., 0:2] - ball_position
    distance = np.hypot(offset[..., 0], offset[..., 1])
    h = target[..., 2] - ball.radius
    if bounces == 0:
        v_h, vz, t, apex, ok = _direct(offset, distance, h, ball, limits)
        strategies = (FALLBACK_DESCENDING, APEX)
        too_fast = f'needs more than {limits.fallback_speed:g} m/s (too far or too high)'
    else:
        apex_vz = np.sqrt(2 * ball.gravity * np.maximum(h, 0.0)) / ball.restitution ** bounces
        v_h, t = _after_bounces(offset, h, bounces, spin, ball, apex_vz, True)
        apex = (h > 0) & (_speed(v_h, apex_vz) <= limits.max_speed)
        vz, ok = apex_vz, apex
        if not np.all(apex):                  # the search, only when some target needs it
            speed, vz_low, rising = _lowest_speed(offset, h, bounces, spin, ball, limits)
            vh_low, t_low = _after_bounces(offset, h, bounces, spin, ball, vz_low, rising)
            vz = np.where(apex, apex_vz, vz_low)
            v_h = np.where(apex[..., None], v_h, vh_low)
            t = np.where(apex, t, t_low)
            ok = apex | (speed <= limits.max_speed * (1 + 1e-9))
        strategies = (LOWEST_SPEED, APEX)
        too_fast = f'needs more than {limits.max_speed:g} m/s for {bounces} bounce(s)'

    reasons = _reasons(ball, too_fast)
    failed = ((h < 0) * 1 + (distance < 1e-6) * 2 + (offset[..., 0] <= 0) * 4 + (~ok) * 8
              + ((v_h * offset).sum(-1) <= 0) * 16)
    code = _FIRST_FAILURE[failed]                      # the first reason that applies wins
    reachable = code == 0
    state = np.where(reachable[..., None],
                     _launch_state(ball_position, ball.radius, v_h, vz, spin), np.nan)
    if code.ndim == 0:
        reason = reasons[code - 1] if code else ''
        strategy = strategies[int(apex)] if reachable else ''
    else:
        reason = np.array(('',) + reasons, dtype=object)[code]
        strategy = np.where(reachable, np.array(strategies, dtype=object)[apex.astype(int)], '')
    return AimResult(state, np.where(reachable, t, np.nan), reachable, strategy, reason)


def _reasons(ball: Ball, too_fast: str) -> tuple[str, ...]:
    """Return why a target is unreachable, in the order the first that applies wins."""
    return (f'below the floor: the ball centre cannot go under {ball.radius:g} m',
            'directly above the ball',
            'behind the robot (target not in front of the ball)',
            too_fast,
            'needs a kick away from the target')


def _aim_one(target, ball: Ball, limits: AimLimits, bounces: int, ball_position, spin):
    """
    Compute :func:`aim` for one target in plain floats: the planner's call (doc/performance.md).

    The same rules and answers as the batch code (tested equal), the lowest-speed search
    of k >= 1 included (:func:`_lowest_speed_one`).
    """
    g, radius = ball.gravity, ball.radius
    ox, oy = target[0] - ball_position[0], target[1] - ball_position[1]
    distance, h = math.hypot(ox, oy), target[2] - radius
    if bounces == 0:
        too_fast = f'needs more than {limits.fallback_speed:g} m/s (too far or too high)'
    else:
        too_fast = f'needs more than {limits.max_speed:g} m/s for {bounces} bounce(s)'
    failed = (h < 0, distance < 1e-6, ox <= 0)
    if any(failed):
        return _unreachable(_reasons(ball, too_fast)[failed.index(True)])
    if bounces == 0:
        vz = math.sqrt(2 * g * h)
        vh = g * distance / vz if vz > 0 else math.inf      # products, not **: inf, no error
        apex = h > 0 and vh * vh + vz * vz <= limits.max_speed * limits.max_speed
        if not apex:                                                # the lower fallback-speed shot
            v = limits.fallback_speed
            disc = v ** 4 - g * (g * distance * distance + 2 * v * v * h)
            if disc < 0:
                return _unreachable(too_fast)
            tan = (v * v - math.sqrt(disc)) / (g * distance)
            vh = v / math.sqrt(1.0 + tan * tan)
            vz = vh * tan
        scale = vh / distance
        v_h, arrival = (ox * scale, oy * scale), distance / vh
        strategy = APEX if apex else FALLBACK_DESCENDING
    else:
        launch = None
        if h > 0:                                  # else the apex on the floor: no arc to time
            vz = math.sqrt(2 * g * h) / ball.restitution ** bounces
            launch = _after_bounces_one(ox, oy, h, bounces, spin, ball, vz, True)
        if launch is not None and _speed_one(launch[0], vz) <= limits.max_speed:
            (v_h, arrival), strategy = launch, APEX
        else:
            speed, vz, rising = _lowest_speed_one(ox, oy, h, bounces, spin, ball, limits)
            if not speed <= limits.max_speed * (1 + 1e-9):
                return _unreachable(too_fast)
            v_h, arrival = _after_bounces_one(ox, oy, h, bounces, spin, ball, vz, rising)
            strategy = LOWEST_SPEED
    if not v_h[0] * ox + v_h[1] * oy > 0:
        return _unreachable(_reasons(ball, too_fast)[4])
    state = np.array([*ball_position, radius, *v_h, vz, *spin])
    return AimResult(state, arrival, True, strategy, '')


def _unreachable(reason: str) -> AimResult:
    return AimResult(np.full(9, np.nan), math.nan, False, '', reason)


def _aim_in_air(target, ball: Ball, limits: AimLimits, bounces, ball_position, spin) -> AimResult:
    """:func:`aim` with the air on: the airless aim refined on the path in air (air_aim)."""
    airless = ball.airless()
    first = aim(target, airless, limits, bounces, ball_position, spin)
    shape = np.shape(first.reachable)
    n = int(np.prod(shape))
    target_flat = np.broadcast_to(target, shape + (3,)).reshape(n, 3)
    start = np.broadcast_to(ball_position, shape + (2,)).reshape(n, 2)
    spin_flat = np.broadcast_to(spin, shape + (3,)).reshape(n, 3)
    offset = target_flat[:, 0:2] - start
    distance = np.hypot(offset[:, 0], offset[:, 1])
    normal = offset / np.maximum(distance, 1e-12)[:, None]
    h = target_flat[:, 2] - ball.radius
    reachable = np.reshape(first.reachable, n)
    guess = first.ball_state.reshape(n, 9)
    state = np.full((n, 9), np.nan)
    is_apex = reachable & (np.asarray(first.strategy, dtype=object).reshape(n) == APEX)
    if is_apex.any():
        solved = air_aim.solve_apex(guess[is_apex], target_flat[is_apex], bounces, ball)
        fast = np.linalg.norm(solved[:, 3:6], axis=1) <= limits.max_speed
        state[np.flatnonzero(is_apex)[fast]] = solved[fast]
    by_apex = np.all(np.isfinite(state), axis=1)
    other = reachable & ~np.all(np.isfinite(state), axis=1)
    if other.any():
        rows = np.flatnonzero(other)
        if bounces == 0:               # the airless fallback-speed shot as the first guess
            v = limits.fallback_speed
            vh, vz, _ = _fallback(distance[rows], h[rows], ball.gravity, v)
            guess_rows = _launch_state(start[rows], ball.radius, normal[rows] * vh[:, None], vz,
                                       spin_flat[rows])
            solved = air_aim.solve_fixed_speed(guess_rows, target_flat[rows], normal[rows],
                                               np.full(rows.size, v), 0, ball)
        else:                          # the airless lowest-speed shot as the first guess
            _, vz_low, rising = _lowest_speed(offset[rows], h[rows], bounces, spin_flat[rows],
                                              airless, limits)
            vh_low, _ = _after_bounces(offset[rows], h[rows], bounces, spin_flat[rows], airless,
                                       vz_low, rising)
            guess_rows = _launch_state(start[rows], ball.radius, vh_low, vz_low, spin_flat[rows])
            solved = air_aim.solve_lowest_speed(guess_rows, target_flat[rows], normal[rows],
                                                bounces, ball)
        state[rows] = solved
    speed = np.linalg.norm(state[:, 3:6], axis=1)
    ok = np.all(np.isfinite(state), axis=1) & (speed <= limits.max_speed * (1 + 1e-9))
    arrival = np.full(n, np.nan)
    crossing = ok & ~by_apex
    if crossing.any():
        arrival[crossing] = air_aim.arrival_time(state[crossing], target_flat[crossing],
                                                 normal[crossing], bounces, ball)
    if (ok & by_apex).any():
        arrival[ok & by_apex] = air_aim.apex_time(state[ok & by_apex], bounces, ball)
    strategies = np.where(by_apex, APEX, FALLBACK_DESCENDING if bounces == 0 else LOWEST_SPEED)
    too_fast = f'needs more than {limits.max_speed:g} m/s in air'
    reason = np.where(reachable & ~ok, too_fast,
                      np.asarray(first.reason, dtype=object).reshape(n)).astype(object)
    strategy = np.where(ok, strategies, '').astype(object)
    state = np.where(ok[:, None], state, np.nan)
    if np.ndim(first.reachable) == 0:
        return AimResult(state[0], arrival[0], bool(ok[0]), str(strategy[0]), str(reason[0]))
    return AimResult(state.reshape(shape + (9,)), arrival.reshape(shape), ok.reshape(shape),
                     strategy.reshape(shape), reason.reshape(shape))
