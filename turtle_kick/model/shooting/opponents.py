"""
Opponents as vertical cylinders on the floor, and the keeper's reach.

A robot is a solid vertical cylinder of radius rho and height h standing on the floor (an MSL
robot fits in 52 x 52 x 80 cm). The ball, a sphere of radius R centred at p, touches it where

    dist(p) = hypot(max(|p_h - c| - rho, 0), max(p_z - h, 0)) < R,

the exact distance from p to the solid cylinder. A sampled path clears a cylinder if every
segment between two samples stays at least R away: on each segment the point nearest the axis in
the horizontal plane is tested, which is exact for a straight segment beside the cylinder and
within the sag of the arc between samples (g dt^2 / 8) above it.

The keeper reaches further with time: after its reaction time tau it accelerates at a to its top
speed v, covering

    r(t) = a t'^2 / 2 for t' = t - tau < v / a,   v^2 / (2 a) + v (t' - v / a) after,

in any direction, so its reach volume at time t is its cylinder, grown by the frame it may raise
(e sideways and up) and by r(t) sideways. It saves the shot if the ball touches that volume at
any time before the ball crosses the goal line.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FieldPlayer:
    """A robot as an obstacle (config/keeper.yaml ``field_player``): its cylinder [m]."""

    body_radius: float
    body_height: float


@dataclass(frozen=True)
class Keeper:
    """The keeper (config/keeper.yaml ``keeper``): its cylinder, frame and motion limits."""

    body_radius: float
    body_height: float
    frame_extension: float
    reaction_time: float
    top_speed: float
    acceleration: float


def reach_distance(t, keeper: Keeper) -> np.ndarray:
    """Distance r(t) [m] the keeper can have moved t seconds after the kick (module docstring)."""
    moving = np.maximum(np.asarray(t, dtype=float) - keeper.reaction_time, 0.0)
    a, v = keeper.acceleration, keeper.top_speed
    to_top = v / a
    return np.where(moving < to_top, 0.5 * a * moving ** 2,
                    0.5 * v * to_top + v * (moving - to_top))


def cylinder_distance(points, centre, radius, height) -> np.ndarray:
    """Distance (...) from points (..., 3) to a solid vertical cylinder on the floor (>= 0)."""
    points = np.asarray(points, dtype=float)
    across = np.hypot(points[..., 0] - centre[0], points[..., 1] - centre[1])
    return np.hypot(np.maximum(across - radius, 0.0), np.maximum(points[..., 2] - height, 0.0))


def _nearest_on_segments(times, points, centre):
    """Return the times (..., M-1) and points (..., M-1, 3) of each segment nearest the axis."""
    start, step = points[..., :-1, :], np.diff(points, axis=-2)
    rel = np.asarray(centre, dtype=float)[0:2] - start[..., 0:2]
    length_sq = np.sum(step[..., 0:2] ** 2, axis=-1)
    share = np.clip(np.sum(rel * step[..., 0:2], axis=-1)
                    / np.where(length_sq > 0, length_sq, 1.0), 0.0, 1.0)
    return times[:-1] + share * np.diff(times), start + share[..., None] * step


def clearance(times, points, last, centre, radius, height, ball_radius, grow=None):
    """
    Return the smallest gap (...) between the ball and a cylinder, up to sample ``last`` + 1.

    ``times`` (M,), ``points`` (..., M, 3), ``last`` (...) the index of the last segment to test
    (-1: none, the gap is inf). ``grow``: a function of time giving how much wider the cylinder
    is then (the keeper's reach), or None. Negative where the ball touches it.
    """
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    seg_t, seg_p = _nearest_on_segments(times, points, centre)
    widened = radius if grow is None else radius + grow(seg_t)
    gap = cylinder_distance(seg_p, centre, widened, height) - ball_radius
    used = np.arange(times.size - 1) <= np.asarray(last)[..., None]
    return np.min(np.where(used, gap, np.inf), axis=-1)


def keeper_clearance(times, points, last, position, keeper: Keeper, ball_radius: float):
    """Return the smallest gap (...) between the ball and the keeper's reach volume."""
    return clearance(times, points, last, position, keeper.body_radius + keeper.frame_extension,
                     keeper.body_height + keeper.frame_extension, ball_radius,
                     grow=lambda t: reach_distance(t, keeper))
