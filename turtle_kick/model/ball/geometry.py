"""
Where and when a ball path meets the things a planner cares about (section V-B).

All queries take a :class:`~turtle_kick.model.ball.trajectory.Trajectory` and are exact: the
horizontal motion is linear before and after the first bounce, the height a parabola per arc.
Results have the trajectory's batch shape; ``inf`` means never. The crossing of a plane is a
question every path answers itself (``plane_crossing`` of
:class:`~turtle_kick.model.ball.path.BallPath`).
"""
from __future__ import annotations

import math

import numpy as np
from turtle_kick.model.ball.state import HORIZONTAL, HORIZONTAL_VELOCITY, POSITION, VELOCITY
from turtle_kick.model.ball.trajectory import Trajectory


def wrap_angle(angle):
    """Return angles [rad] (a float or an array) wrapped into [-pi, pi): a yaw's one turn."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def first_root_after(a, b, c, start):
    """Smallest root s >= start of a s^2 + b s + c = 0 (a >= 0), inf if none."""
    with np.errstate(divide='ignore', invalid='ignore'):
        disc = b * b - 4 * a * c
        sq = np.sqrt(disc)                                   # nan where no real root
        low, high = (-b - sq) / (2 * a), (-b + sq) / (2 * a)
        linear = -c / b
    low = np.where(a > 0, low, np.where(b != 0, linear, np.nan))
    high = np.where(a > 0, high, np.nan)
    floor = start - 1e-15
    return np.where(low >= floor, low, np.where(high >= floor, high, np.inf))


def time_at_horizontal_distance(traj: Trajectory, distance, center=None) -> np.ndarray:
    """
    First time the ball's horizontal distance from ``center`` (..., 2) equals ``distance``.

    ``center`` defaults to where the ball was kicked; with the robot centre it gives the time
    the ball reaches a target's range, whatever the robot's heading.
    """
    distance = np.asarray(distance, dtype=float)
    t1 = traj.first_impact_time
    start = traj.q0[..., HORIZONTAL] - (traj.q0[..., HORIZONTAL] if center is None
                                        else np.asarray(center, float))
    v0 = traj.q0[..., HORIZONTAL_VELOCITY]
    bounce = start + v0 * t1[..., None]
    v1 = traj.rolling_velocity
    s0 = first_root_after(np.sum(v0 * v0, -1), 2 * np.sum(start * v0, -1),
                          np.sum(start * start, -1) - distance ** 2, 0.0)
    s1 = first_root_after(np.sum(v1 * v1, -1), 2 * np.sum(bounce * v1, -1),
                          np.sum(bounce * bounce, -1) - distance ** 2, 0.0)
    return np.where(s0 <= t1, s0, t1 + s1)


def closest_approach(traj: Trajectory, point, max_arcs: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the time and distance of the ball centre's closest approach to a 3-D ``point``.

    The approach is sought over the first ``max_arcs`` arcs and the roll after them.
    ((...), (...)).

    On each arc the squared distance is a quartic in tau; its stationary points are the real
    roots of a cubic, found as companion-matrix eigenvalues for the whole batch at once.
    """
    point = np.asarray(point, dtype=float)
    g = traj.ball.gravity
    best_d2 = np.full(traj.batch_shape, np.inf)
    best_t = np.zeros(traj.batch_shape)
    arcs = [np.full(traj.batch_shape, k) for k in range(max_arcs + 1)] + [traj.landing]
    for k in arcs:
        start = traj.arc_state(k, 0.0)
        duration = traj.arc_duration(k)
        t_start = traj.bounce_time(k)
        valid = np.isfinite(t_start)
        rel = np.where(valid[..., None], start[..., POSITION] - point, 0.0)
        vel = start[..., VELOCITY]
        rolling = ~np.isfinite(duration)
        accel = np.where(rolling, 0.0, -g)
        # d2(tau) = |rel + vel tau + (0, 0, accel/2) tau^2|^2; d2'(tau)/2 = c3 t^3 + ... + c0.
        c3 = 0.5 * accel ** 2
        c2 = 1.5 * accel * vel[..., 2]
        c1 = np.sum(vel * vel, -1) + accel * rel[..., 2]
        c0 = np.sum(rel * vel, -1)
        candidates = [np.zeros(traj.batch_shape), np.where(rolling, 0.0, duration)]
        with np.errstate(divide='ignore', invalid='ignore'):
            lin_root = np.where(c1 > 0, -c0 / c1, 0.0)
            safe_c3 = np.where(c3 > 0, c3, 1.0)
            companion = np.zeros(traj.batch_shape + (3, 3))
            companion[..., 0, :] = -np.stack([c2, c1, c0], -1) / safe_c3[..., None]
            companion[..., 1, 0] = 1.0
            companion[..., 2, 1] = 1.0
        roots = np.linalg.eigvals(companion)
        real = np.where(np.abs(roots.imag) < 1e-9, roots.real, 0.0)
        for i in range(3):
            candidates.append(np.where(c3 > 0, real[..., i], lin_root))
        limit = np.where(rolling, np.inf, duration)
        for tau in candidates:
            tau = np.clip(tau, 0.0, limit)
            pos = rel + vel * tau[..., None]
            pos[..., 2] += 0.5 * accel * tau ** 2
            d2 = np.sum(pos * pos, -1)
            better = valid & (d2 < best_d2)
            best_d2 = np.where(better, d2, best_d2)
            best_t = np.where(better, t_start + tau, best_t)
    return best_t, np.sqrt(best_d2)
