"""
One path at the target's range, in plain floats, with the gradient of its height error in q0.

The planner's inner loop (:mod:`turtle_kick.model.map.inversion`) evaluates one path at a time,
a few times per plan: :func:`~turtle_kick.model.map.inversion.path_at_range` on one state costs
~80 numpy calls on arrays of one element, and its derivatives nine more paths. This module does
the same closed form (section II, corrected eq. 15-17, as
:mod:`turtle_kick.model.ball.trajectory`) with :mod:`math` and differentiates it by hand.

Contract, which a model with air must mirror: :func:`path_point` takes one state q0 (a sequence
of 9 floats in base_link), a target (3 floats), the arc k and the ball, and returns a
:class:`PathPoint` with the same height error, yaw, time and validity as ``path_at_range`` on
that state, and ``gradient``, d(height error)/d(q0) as 9 floats (zero for what the height does
not depend on).

Derivatives: the crossing time s of a range R solves F = |p + v s|^2 - R^2 = 0, so with
P = p + v s the crossing point, ds/dp = -P / (P.v) and ds/dv = -s P / (P.v) (implicit function
theorem). Before the first bounce e = z + v_z s - g s^2 / 2 - z_t. After it, the crossing is
from the first bounce point B = p + v t_1 at v_1 (the grip bounce, eq. 12-14, linear in v and
w), and e = R_b + u_k tau - g tau^2 / 2 - z_t with u_k = eps^k s_1, tau = t - t_k and
t_k = t_1 + c_k s_1 (c_k = 2 (eps - eps^k) / (g (1 - eps))).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.bounce import tangential_bounce
from turtle_kick.model.ball.flight import bounce_spacing, fall_time
from turtle_kick.model.ball.geometry import wrap_angle


class PathPoint(NamedTuple):
    """Where one path meets the target's range: ``path_at_range`` plus d(error)/d(q0)."""

    height_error: float
    yaw: float
    time: float
    valid: bool
    gradient: tuple


def _first_root_after_zero(a: float, b: float, c: float) -> float:
    """Smallest root s >= 0 of a s^2 + b s + c = 0 (a >= 0), inf if none (as geometry's)."""
    floor = -1e-15
    if a > 0:
        disc = b * b - 4.0 * a * c
        if not disc >= 0:
            return math.inf
        root = math.sqrt(disc)
        low, high = (-b - root) / (2.0 * a), (-b + root) / (2.0 * a)
        return low if low >= floor else (high if high >= floor else math.inf)
    if b != 0:
        linear = -c / b
        return linear if linear >= floor else math.inf
    return math.inf


def path_point(q0, target, bounces: int, ball: Ball) -> PathPoint:
    """
    Height error, yaw, time and validity of one path (9 floats) at ``target``'s range on arc k.

    The same numbers as :func:`~turtle_kick.model.map.inversion.path_at_range` for one state,
    and the gradient of the height error in q0; an invalid crossing has a zero gradient.
    """
    x, y, z, vx, vy, vz, wx, wy, _ = map(float, q0)
    tx, ty, tz = map(float, target)
    g, eps, radius = ball.gravity, ball.restitution, ball.radius
    range_sq = tx * tx + ty * ty
    if z - radius < -1e-12 * max(radius, 1.0):
        raise ValueError('ball centre below the floor (z < R_b)')
    height = max(z - radius, 0.0)
    t1, s1 = fall_time(height, vz, g, math.sqrt)
    before = _first_root_after_zero(vx * vx + vy * vy, 2.0 * (x * vx + y * vy),
                                    x * x + y * y - range_sq)
    zero = (0.0,) * 9
    if bounces == 0:
        s = before
        if not (s <= t1 and math.isfinite(s)):
            return PathPoint(math.nan, math.nan, s, False, zero)
        px, py = x + vx * s, y + vy * s
        error = z + (vz - 0.5 * g * s) * s - tz
        rate = px * vx + py * vy                         # P.v
        slope = (vz - g * s) / rate                      # de/ds / (P.v)
        gradient = (-slope * px, -slope * py, 1.0, -slope * s * px, -slope * s * py, s,
                    0.0, 0.0, 0.0)
        yaw = wrap_angle(math.atan2(ty, tx) - math.atan2(py, px))
        return PathPoint(error, yaw, s, True, gradient)
    vx1, vy1, _, _ = tangential_bounce(vx, vy, wx, wy, ball)     # eq. (12-14)
    # Its derivatives: dv_1/dv = 1 / (1 + alpha), dv_1/dw = alpha R / (1 + alpha) (crossed).
    share, grip = 1.0 / (1.0 + ball.alpha), ball.alpha * radius / (1.0 + ball.alpha)
    bx, by = x + vx * t1, y + vy * t1
    sigma = _first_root_after_zero(vx1 * vx1 + vy1 * vy1, 2.0 * (bx * vx1 + by * vy1),
                                   bx * bx + by * by - range_sq)
    t = t1 + sigma
    power = eps ** bounces
    rebound = power * s1
    spacing = bounce_spacing(power, eps, g)             # c_k: t_k = t_1 + c_k s_1
    tau = t - (t1 + spacing * s1)
    valid = (before > t1 and tau >= 0 and tau < 2.0 * rebound / g
             and rebound >= ball.rolling_speed and math.isfinite(t))
    if not valid:
        return PathPoint(math.nan, math.nan, t, False, zero)
    px, py = bx + vx1 * sigma, by + vy1 * sigma
    error = radius + (rebound - 0.5 * g * tau) * tau - tz
    rate = px * vx1 + py * vy1                           # P.v_1
    d_tau = rebound - g * tau                            # de/dtau
    # dsigma = -(P.dB + sigma P.dv_1) / (P.v_1), dB = dp + t_1 dv + v dt_1.
    ax, ay = -px / rate, -py / rate                      # dsigma/dB
    cx, cy = ax * sigma, ay * sigma                      # dsigma/dv_1
    d_sigma_d_t1 = ax * vx + ay * vy
    # de/ds_1 and de/dt_1 hold with sigma fixed; t_1 and s_1 depend on z and v_z only.
    d_s1 = tau * power - d_tau * spacing
    d_t1 = d_tau * d_sigma_d_t1
    ds1_dz, ds1_dvz = (g / s1, vz / s1) if s1 > 0 else (0.0, 0.0)
    dt1_dz, dt1_dvz = ds1_dz / g, (1.0 + ds1_dvz) / g
    gradient = (d_tau * ax, d_tau * ay,
                d_s1 * ds1_dz + d_t1 * dt1_dz,
                d_tau * (ax * t1 + cx * share), d_tau * (ay * t1 + cy * share),
                d_s1 * ds1_dvz + d_t1 * dt1_dvz,
                -d_tau * cy * grip, d_tau * cx * grip, 0.0)
    yaw = wrap_angle(math.atan2(ty, tx) - math.atan2(py, px))
    return PathPoint(error, yaw, t, True, gradient)
