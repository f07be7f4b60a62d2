"""
The simulated opponents, as the world plays them: a moving truth keeper and standing defenders.

The shot chooser's keeper (:mod:`turtle_kick.model.shooting.opponents`) is a reach envelope: after
its reaction time it may be anywhere within r(t) of where it stood. The truth keeper of this
module is one robot that moves: per shot it draws its own reaction time, top speed and
acceleration (``KeeperSpread`` about the configured keeper), and after the reaction time it runs
straight, accelerating to its top speed, to the point of the ball's ground track nearest to it
(the track from the kick to where the ball crosses the goal plane), where it stops. It saves the
shot if the ball touches its cylinder grown by its frame (sideways and up) before the ball
crosses the goal line. The defenders stand still; a ball that touches one is blocked. The first
touch in time decides; without one the goal plane decides (goal, wide, over, post, short:
:func:`~turtle_kick.model.shooting.goal.mouth_outcome`).

Where the keeper stands before the kick (:func:`keeper_start`), by behaviour: ``centred`` on the
goal's centre line ``centred_depth`` in front of the goal line, ``following`` on the line from the
goal centre to the ball ``following_depth`` out, ``advancing`` on that line ``advance`` out (drawn
per scenario); each with a per-shot jitter of ``start_sd`` per coordinate, never behind its line.
All positions are in one frame (base_link of the shooter, or the goal's); the ball is a sampled
path ``times (M,)``, ``points (M, 3)`` from the kick on.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from turtle_kick.model.shooting.goal import (
    BLOCKED, first_crossing, Goal, GoalPose, mouth_outcome, OUTCOMES, SAVED)
from turtle_kick.model.shooting.opponents import (
    cylinder_distance, FieldPlayer, Keeper, reach_distance)

BEHAVIOURS = ('centred', 'following', 'advancing')


@dataclass(frozen=True)
class KeeperSpread:
    """The truth keeper's per-shot spread (assumed: a keeper varies shot to shot by this much)."""

    reaction_time_sd: float = 0.05     # s
    top_speed_sd: float = 0.2          # m/s
    acceleration_sd: float = 0.5       # m/s^2
    start_sd: float = 0.05             # m, per coordinate of where it stands at the kick
    centred_depth: float = 0.3         # m in front of the goal line
    following_depth: float = 0.5       # m out from the goal centre towards the ball


def draw_keeper(keeper: Keeper, spread: KeeperSpread, rng: np.random.Generator) -> Keeper:
    """Return the truth keeper of one shot: reaction time, top speed, acceleration drawn."""
    return replace(keeper,
                   reaction_time=max(0.05, keeper.reaction_time
                                     + rng.normal(0, spread.reaction_time_sd)),
                   top_speed=max(0.2, keeper.top_speed + rng.normal(0, spread.top_speed_sd)),
                   acceleration=max(0.5, keeper.acceleration
                                    + rng.normal(0, spread.acceleration_sd)))


def keeper_start(pose: GoalPose, ball_xy, behaviour: str, advance: float,
                 spread: KeeperSpread, rng: np.random.Generator) -> np.ndarray:
    """Return where the keeper stands (x, y) at the kick for a behaviour (module docstring)."""
    centre = np.array([pose.x, pose.y])
    towards = np.asarray(ball_xy, dtype=float)[:2] - centre
    towards = towards / max(np.linalg.norm(towards), 1e-9)
    if behaviour == 'centred':
        start = centre + spread.centred_depth * pose.normal
    elif behaviour == 'following':
        start = centre + spread.following_depth * towards
    elif behaviour == 'advancing':
        start = centre + advance * towards
    else:
        raise ValueError(f'behaviour must be one of {BEHAVIOURS}')
    start = start + rng.normal(0.0, spread.start_sd, 2)
    depth = (start - centre) @ pose.normal
    return start - min(depth, 0.0) * pose.normal       # never behind its line


def keeper_track(times, start, goal_point, keeper: Keeper) -> np.ndarray:
    """
    Return the truth keeper's positions (M, 2) at ``times``: still, then straight to the point.

    It waits ``reaction_time``, then accelerates at ``acceleration`` up to ``top_speed`` along
    the straight line to ``goal_point`` and stops there (the distance of
    :func:`~turtle_kick.model.shooting.opponents.reach_distance` along one direction).
    """
    start, goal_point = np.asarray(start, dtype=float), np.asarray(goal_point, dtype=float)
    way = goal_point - start
    length = float(np.linalg.norm(way))
    if length == 0.0:
        return np.broadcast_to(start, (np.size(times), 2)).copy()
    covered = np.minimum(reach_distance(times, keeper), length)
    return start + (covered / length)[:, None] * way


def nearest_on_track(points, last: int, position) -> np.ndarray:
    """Return the point (x, y) of the ball's ground track up to sample ``last`` nearest a spot."""
    track = np.asarray(points, dtype=float)[:last + 2, 0:2]
    a, b = track[:-1], track[1:]
    step = b - a
    share = np.clip(np.sum((np.asarray(position) - a) * step, axis=1)
                    / np.maximum(np.sum(step * step, axis=1), 1e-12), 0.0, 1.0)
    candidates = a + share[:, None] * step
    return candidates[np.argmin(np.linalg.norm(candidates - position, axis=1))]


@dataclass(frozen=True)
class ShotResult:
    """A shot's outcome (a name of OUTCOMES), when it was decided [s], the keeper's track."""

    outcome: str
    time: float
    keeper_track: np.ndarray | None = None


def shot_outcome(times, points, pose: GoalPose, goal: Goal, ball_radius: float,
                 keeper: Keeper | None = None, keeper_at=None,
                 player: FieldPlayer | None = None, defenders=()) -> ShotResult:
    """
    Return the outcome of the ball's sampled path against the truth keeper and the defenders.

    ``keeper`` is the shot's truth keeper (:func:`draw_keeper`) standing at ``keeper_at`` at the
    kick, or None; ``defenders`` (K, 2) stand still with ``player``'s cylinder.
    """
    times, points = np.asarray(times, dtype=float), np.asarray(points, dtype=float)
    t_cross, s, z, index, crossed = first_crossing(times, points, pose)
    code = int(mouth_outcome(s, z, crossed, goal, ball_radius))
    last = int(index) if crossed else times.size - 2
    before = times <= (float(t_cross) if crossed else times[-1])
    touches = []
    track = None
    if keeper is not None and keeper_at is not None:
        spot = nearest_on_track(points, last, keeper_at)
        track = keeper_track(times, keeper_at, spot, keeper)
        reach = keeper.body_radius + keeper.frame_extension
        height = keeper.body_height + keeper.frame_extension
        gap = cylinder_distance(points, (track[:, 0], track[:, 1]), reach, height) - ball_radius
        touches.append((_first(gap < 0, before, times), SAVED))
    for xy in defenders:
        gap = cylinder_distance(points, xy, player.body_radius, player.body_height) - ball_radius
        touches.append((_first(gap < 0, before, times), BLOCKED))
    first = min(touches, default=(np.inf, None))
    if first[1] is not None and np.isfinite(first[0]):
        return ShotResult(OUTCOMES[first[1]], float(first[0]), track)
    return ShotResult(OUTCOMES[code], float(t_cross) if crossed else float(times[-1]), track)


def _first(touch, before, times) -> float:
    hits = np.flatnonzero(touch & before)
    return float(times[hits[0]]) if hits.size else np.inf
