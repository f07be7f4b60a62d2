"""
The goal: its plane, its mouth, and where a sampled ball path crosses the plane.

A goal stands at ``centre`` (x, y), the middle of its mouth on the floor in base_link, and faces
``yaw``: n = (cos yaw, sin yaw) points from the goal line into the field. A point p has the goal
coordinates d = (p - c) . n (in front of the goal line when d > 0), s = (p - c) . t along the line
(t = (-sin yaw, cos yaw)) and its height z.

The ball scores where its centre crosses the plane d = 0 with |s| <= W / 2 - R and z <= H - R
(the whole ball inside the mouth: it touches neither post nor bar). There is no floor margin: the
centre of a ball on the floor is at z = R, and a ball rolling or bouncing over the line is in.
Within the frame's thickness P plus a ball radius it hits a post or the bar (``post``), beyond
it the shot is ``wide`` or ``over``; a ball that stops before the line is ``short``.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

GOAL, SAVED, BLOCKED, WIDE, OVER, POST, SHORT = range(7)
#: The outcome codes' names (index = code).
OUTCOMES = ('goal', 'saved', 'blocked', 'wide', 'over', 'post', 'short')


@dataclass(frozen=True)
class Goal:
    """The goal's size (config/field.yaml): inner width and height, post thickness, depth [m]."""

    inner_width: float
    inner_height: float
    post_thickness: float
    depth: float


@dataclass(frozen=True)
class GoalPose:
    """Where the goal is in base_link: the mouth's centre on the floor (x, y) and its facing."""

    x: float
    y: float
    yaw: float

    @property
    def normal(self) -> np.ndarray:
        return np.array([math.cos(self.yaw), math.sin(self.yaw)])

    @property
    def along(self) -> np.ndarray:
        return np.array([-math.sin(self.yaw), math.cos(self.yaw)])

    def to_goal(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Return (d, s) of points (..., >=2): distance in front of the line, offset along it."""
        rel = np.asarray(points, dtype=float)[..., 0:2] - np.array([self.x, self.y])
        return rel @ self.normal, rel @ self.along

    def to_base(self, s, z) -> np.ndarray:
        """Return the base_link points (..., 3) on the goal plane at offsets s and heights z."""
        s, z = np.broadcast_arrays(np.asarray(s, dtype=float), np.asarray(z, dtype=float))
        xy = np.array([self.x, self.y]) + s[..., None] * self.along
        return np.concatenate([xy, z[..., None]], axis=-1)


def first_crossing(times, points, pose: GoalPose):
    """
    Return the first crossing of the goal plane by sampled paths, linear between samples.

    ``times`` (M,), ``points`` (..., M, 3). Returns ``(t, s, z, index, crossed)`` (...): the
    time, the offset along the line and the height at the crossing, the index of the last
    sample in front of the line (-1 if none) and whether the path crosses from the field side.
    A path that starts behind the line never crosses.
    """
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    normal = pose.normal
    d = (points[..., 0] - pose.x) * normal[0] + (points[..., 1] - pose.y) * normal[1]
    behind = d <= 0.0
    crossed = behind.any(axis=-1) & ~behind[..., 0]
    after = np.argmax(behind, axis=-1)
    before = np.maximum(after - 1, 0)

    def take(a, i):
        return np.take_along_axis(a, i[..., None], axis=-1)[..., 0]

    d0, d1 = take(d, before), take(d, after)
    share = np.where(crossed, d0 / np.where(d0 - d1 > 0, d0 - d1, 1.0), 0.0)
    p0 = np.take_along_axis(points, before[..., None, None], axis=-2)[..., 0, :]   # (..., 3)
    p1 = np.take_along_axis(points, after[..., None, None], axis=-2)[..., 0, :]
    at = p0 + share[..., None] * (p1 - p0)
    t = np.where(crossed, times[before] + share * (times[after] - times[before]), np.inf)
    return (t, np.where(crossed, pose.to_goal(at)[1], np.nan),
            np.where(crossed, at[..., 2], np.nan), np.where(crossed, before, -1), crossed)


def mouth_outcome(s, z, crossed, goal: Goal, ball_radius: float) -> np.ndarray:
    """Return the outcome code (...) of crossings at (s, z): GOAL, WIDE, OVER, POST or SHORT."""
    half, height, post = goal.inner_width / 2, goal.inner_height, goal.post_thickness
    r = ball_radius
    s, z = np.abs(np.nan_to_num(s, nan=np.inf)), np.nan_to_num(z, nan=np.inf)
    inside = (s <= half - r) & (z <= height - r)
    frame = (s < half + post + r) & (z < height + post + r)
    wide = s >= half + post + r
    out = np.where(inside, GOAL, np.where(frame, POST, np.where(wide, WIDE, OVER)))
    return np.where(crossed, out, SHORT)
