"""
Opponents as vertical cylinders on the floor, and the keeper's reach.

A robot is a solid vertical cylinder of radius rho and height h standing on the floor (an MSL
robot fits in 52 x 52 x 80 cm). The ball, a sphere of radius R centred at p, touches it where

    dist(p) = hypot(max(|p_h - c| - rho, 0), max(p_z - h, 0)) < R,

the exact distance from p to the solid cylinder. A sampled path clears a cylinder if every
segment between two samples stays at least R away: the distance is convex along a straight
segment, and its least value is taken at the few points where it can be (:func:`clearance`),
for the chord between samples, within the sag of the arc (g dt^2 / 8) of the path.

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


def _segment_shares(start, step, centre, radius):
    """
    Return the shares (5, ..., S) along segments where their distance to a cylinder may be least.

    ``start`` and ``step`` (..., S, 3): the segments' starts and lengths. The distance to the
    solid is convex along a straight segment. Beside the cylinder it is least at the point
    nearest the axis, over its top at an end or where the segment enters or leaves the footprint
    (the roots of |p_h(share) - c|^2 = rho^2); past the rim it is the hypotenuse of both, whose
    least value these points bound to within millimetres (the test against fine sampling).
    """
    rel = start[..., 0:2] - np.asarray(centre, dtype=float)[0:2]
    a = np.sum(step[..., 0:2] ** 2, axis=-1)
    b = np.sum(rel * step[..., 0:2], axis=-1)
    c = np.sum(rel ** 2, axis=-1) - np.asarray(radius) ** 2
    safe = np.where(a > 0, a, 1.0)
    root = np.sqrt(np.maximum(b * b - a * c, 0.0))
    shares = [np.zeros_like(a), np.ones_like(a), -b / safe, (-b - root) / safe, (-b + root) / safe]
    return np.clip(np.stack(shares), 0.0, 1.0)


def clearance(times, points, last, centre, radius, height, ball_radius, grow=None):
    """
    Return the smallest gap (...) between the ball and a cylinder, up to sample ``last`` + 1.

    ``times`` (M,), ``points`` (..., M, 3), ``last`` (...) the index of the last segment to test
    (-1: none, the gap is inf). ``grow``: a function of time giving how much wider the cylinder
    is then (the keeper's reach; its footprint's crossings are taken at each segment's start),
    or None. Negative where the ball touches it; inf where no segment of any path comes within
    reach (only those that do are tested).
    """
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    last = np.asarray(last)
    across = np.hypot(points[..., 0] - centre[0], points[..., 1] - centre[1])
    step = np.diff(points, axis=-2)
    length = np.hypot(step[..., 0], step[..., 1])
    end_radius = radius if grow is None else radius + grow(times[1:])
    used = np.arange(times.size - 1) <= last[..., None]
    near = used & (np.minimum(across[..., :-1], across[..., 1:]) - length
                   <= end_radius + ball_radius)
    keep = np.flatnonzero(near.reshape(-1, times.size - 1).any(axis=0))
    if keep.size == 0:
        return np.full(last.shape, np.inf)
    start, step = points[..., keep, :], step[..., keep, :]
    t0, dt = times[keep], np.diff(times)[keep]
    start_radius = radius if grow is None else radius + grow(t0)
    shares = _segment_shares(start, step, centre, start_radius)              # (5, ..., S)
    seg_t = t0 + shares * dt
    seg_p = start + shares[..., None] * step
    widened = radius if grow is None else radius + grow(seg_t)
    gap = np.min(cylinder_distance(seg_p, centre, widened, height), axis=0) - ball_radius
    return np.min(np.where(used[..., keep], gap, np.inf), axis=-1)


def keeper_clearance(times, points, last, position, keeper: Keeper, ball_radius: float):
    """Return the smallest gap (...) between the ball and the keeper's reach volume."""
    return clearance(times, points, last, position, keeper.body_radius + keeper.frame_extension,
                     keeper.body_height + keeper.frame_extension, ball_radius,
                     grow=lambda t: reach_distance(t, keeper))
