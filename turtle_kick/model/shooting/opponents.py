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
    rx, ry = start[..., 0] - centre[0], start[..., 1] - centre[1]
    sx, sy = step[..., 0], step[..., 1]
    a = sx * sx + sy * sy
    b = rx * sx + ry * sy
    c = rx * rx + ry * ry - np.asarray(radius) ** 2
    safe = np.where(a > 0, a, 1.0)
    root = np.sqrt(np.maximum(b * b - a * c, 0.0))
    shares = [np.zeros_like(a), np.ones_like(a), -b / safe, (-b - root) / safe, (-b + root) / safe]
    return np.clip(np.stack(shares), 0.0, 1.0)


def _samples_at(points, batch, sample) -> np.ndarray:
    """
    Return ``points[batch, :, sample]`` (K, N, 3) of points (B, N, M, 3).

    Each point is taken as one 24-byte record: numpy copies a gathered record whole, where it
    copies three floats one at a time (a few times faster for thousands of paths).
    """
    if points.strides[-1] != points.itemsize:
        points = np.ascontiguousarray(points)
    records = points.view(np.dtype((np.void, 3 * points.itemsize)))[..., 0]   # (B, N, M)
    return records[batch, :, sample].view(points.dtype).reshape(len(batch), points.shape[1], 3)


def _boxed_segments(times, points, last, centre, radius, ball_radius, grow, within):
    """
    Return the segments of the samples where a batch of paths may come within ``within``.

    ``points`` (B, N, M, 3), ``last`` and ``within`` (B, N). Returns (batch, segment) (K,)
    where the bounding box of the N paths (axis -3) comes that close to the cylinder
    (horizontally, grown to its radius at the segment's end), the starts and steps (K, N, 3)
    there, the radius at the end (() or (K, 1)) and ``used`` (K, N): segment <= last.
    """
    m = int(min(max(last.max(initial=-1) + 2, 1), times.size))      # the samples in use
    times, points = times[:m], points[:, :, :m]
    grown = radius if grow is None else radius + grow(times[1:])            # () or (S,)
    centre = np.asarray(centre, dtype=float)[0:2, None, None]
    low = np.moveaxis(points.min(axis=1), -1, 0)[0:2]                       # (2, B, M)
    high = np.moveaxis(points.max(axis=1), -1, 0)[0:2]
    low, high = np.minimum(low[..., :-1], low[..., 1:]), np.maximum(high[..., :-1], high[..., 1:])
    outside = np.maximum(np.maximum(low - centre, centre - high), 0.0)      # (2, B, S)
    box = ((np.hypot(outside[0], outside[1]) <= grown + ball_radius + within.max(axis=1)[:, None])
           & (np.arange(m - 1) <= last.max(axis=1)[:, None]))                # (B, S)
    batch, segment = np.nonzero(box)                                         # (K,)
    start = _samples_at(points, batch, segment)                              # (K, N, 3)
    step = _samples_at(points, batch, segment + 1) - start
    grown = grown if grow is None else grown[segment, None]
    return batch, segment, start, step, grown, segment[:, None] <= last[batch]


def _may_come_within(start, step, centre, grown, height, ball_radius, within):
    """
    Return whether segments (...) may come within ``within`` of the cylinder.

    A lower bound of the gap: the chord's least horizontal distance less the cylinder's radius
    ``grown`` at its end, and its lower end's height above the top.
    """
    rx, ry = start[..., 0] - centre[0], start[..., 1] - centre[1]
    sx, sy = step[..., 0], step[..., 1]
    length = sx * sx + sy * sy
    closest = np.clip(-(rx * sx + ry * sy) / np.where(length > 0, length, 1.0), 0.0, 1.0)
    across = np.hypot(rx + closest * sx, ry + closest * sy)                 # nearest the axis
    below = np.minimum(start[..., 2], start[..., 2] + step[..., 2]) - height
    return (np.hypot(np.maximum(across - grown, 0.0), np.maximum(below, 0.0))
            <= ball_radius + within)


def _segment_gaps(times, segment, start, step, centre, radius, height, ball_radius, grow):
    """Return the least gaps (P,) of segments (P,) from ``start`` (P, 3) by ``step`` (P, 3)."""
    t0, dt = times[segment], np.diff(times)[segment]
    start_radius = radius if grow is None else radius + grow(t0)
    shares = _segment_shares(start, step, centre, start_radius)              # (5, P)
    widened = radius if grow is None else radius + grow(t0 + shares * dt)
    return (np.min(cylinder_distance(start + shares[..., None] * step, centre, widened, height),
                   axis=0) - ball_radius)


def _batched(times, points, last, within=0.0):
    """Return times, points (B, N, M, 3), last and within (B, N) and the answer's shape (...)."""
    times, points = np.asarray(times, dtype=float), np.asarray(points, dtype=float)
    shape = np.shape(last)
    points = points.reshape((-1,) + points.shape[-3:] if points.ndim > 2
                            else (1, 1) + points.shape)
    return (times, points, np.asarray(last).reshape(points.shape[:2]),
            np.broadcast_to(np.asarray(within, dtype=float), shape).reshape(points.shape[:2]),
            shape)


def clearance(times, points, last, centre, radius, height, ball_radius, grow=None, within=0.0):
    """
    Return the smallest gap (...) between the ball and a cylinder, up to sample ``last`` + 1.

    ``times`` (M,), ``points`` (..., M, 3), ``last`` (...) the index of the last segment to test
    (-1: none, the gap is inf). ``grow``: a function of time giving how much wider the cylinder
    is then (the keeper's reach; its footprint's crossings are taken at each segment's start),
    or None. Negative where the ball touches it. Only the segments that may come within
    ``within`` [m] (a number or one per path, (...)) of it are measured (first by the bounding
    box of the paths along axis -3, then path by path): a path none of whose segments does gets
    inf, so a gap above ``within`` may read inf.
    """
    times, points, last, within, shape = _batched(times, points, last, within)
    batch, segment, start, step, grown, used = _boxed_segments(times, points, last, centre,
                                                               radius, ball_radius, grow, within)
    near = used & _may_come_within(start, step, centre, grown, height, ball_radius,
                                   within[batch])
    gap = np.full(last.shape + (times.size - 1,), np.inf)                     # (B, N, S)
    pair = np.full(near.shape, np.inf)
    pair[near] = _segment_gaps(times, np.broadcast_to(segment[:, None], near.shape)[near],
                               start[near], step[near], centre, radius, height, ball_radius,
                               grow)
    gap[batch, :, segment] = pair
    return np.min(gap, axis=-1, initial=np.inf).reshape(shape)


def touches(times, points, last, centre, radius, height, ball_radius, grow=None):
    """
    Return whether the ball touches a cylinder (...): ``clearance(...) < 0``, found sooner.

    The ends of the segments near it are tested first (points of the path: they touch where
    their distance is below the ball's radius); only the paths that touch at none of them are
    searched along their segments, as :func:`clearance` does.
    """
    times, points, last, within, shape = _batched(times, points, last)
    batch, segment, start, step, grown, used = _boxed_segments(times, points, last, centre,
                                                               radius, ball_radius, grow, within)
    touched = np.zeros(last.shape, dtype=bool)
    if not used.any():
        return touched.reshape(shape)
    rows, first = np.unique(batch, return_index=True)

    def mark(hit):                                        # (K, N) -> touched (B, N)
        touched[rows] |= np.logical_or.reduceat(hit, first, axis=0)

    mark(used & (cylinder_distance(start + step, centre, grown, height) < ball_radius))
    left = used & ~touched[batch]
    if left.any():
        near = np.zeros(used.shape, dtype=bool)
        near[left] = _may_come_within(start[left], step[left], centre,
                                      grown if grow is None
                                      else np.broadcast_to(grown, used.shape)[left],
                                      height, ball_radius, 0.0)
        if near.any():
            hit = np.zeros(used.shape, dtype=bool)
            hit[near] = _segment_gaps(times, np.broadcast_to(segment[:, None], used.shape)[near],
                                      start[near], step[near], centre, radius, height,
                                      ball_radius, grow) < 0
            mark(hit)
    return touched.reshape(shape)


def _keeper_cylinder(keeper: Keeper):
    """Return the keeper's reach volume as (radius, height, grow) of :func:`clearance`."""
    return (keeper.body_radius + keeper.frame_extension,
            keeper.body_height + keeper.frame_extension, lambda t: reach_distance(t, keeper))


def keeper_clearance(times, points, last, position, keeper: Keeper, ball_radius: float,
                     within=0.0):
    """Return the smallest gap (...) between the ball and the keeper's reach (clearance)."""
    radius, height, grow = _keeper_cylinder(keeper)
    return clearance(times, points, last, position, radius, height, ball_radius, grow, within)


def keeper_touches(times, points, last, position, keeper: Keeper, ball_radius: float):
    """Return whether the ball touches the keeper's reach (...) (:func:`touches`)."""
    radius, height, grow = _keeper_cylinder(keeper)
    return touches(times, points, last, position, radius, height, ball_radius, grow)
