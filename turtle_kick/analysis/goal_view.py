"""
The goal seen from the ball for one chosen shot (``turtle-kick plot shot``, the match demo).

:func:`blockers` turns the opponents into the boxes :func:`~turtle_kick.analysis.plots.
shot_figure` draws on the goal plane: the keeper's reach volume at the ball's arrival (body,
frame and the distance it can cover by then: :func:`~turtle_kick.model.shooting.opponents.
reach_distance`) and each field player's body.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from turtle_kick.analysis import plots
from turtle_kick.model.shooting.goal import GOAL
from turtle_kick.model.shooting.opponents import reach_distance


def blockers(chooser, pose, opponents, shot) -> list[tuple[str, float, float, float]]:
    """Return (label, s_low, s_high, top) on the goal line [m] for the keeper and the others."""
    boxes = []
    if opponents.keeper is not None:
        keeper = chooser.keeper
        _, across = pose.to_goal(np.array(opponents.keeper))
        reach = (keeper.body_radius + keeper.frame_extension
                 + float(reach_distance(shot.time_of_arrival, keeper)))
        boxes.append((f'keeper reach at {shot.time_of_arrival:.2f} s', float(across - reach),
                      float(across + reach), keeper.body_height + keeper.frame_extension))
    player = chooser.field_player
    for obstacle in opponents.obstacles:
        _, across = pose.to_goal(np.array(obstacle))
        boxes.append(('robot', float(across - player.body_radius),
                      float(across + player.body_radius), player.body_height))
    return boxes


def goal_view(path, chooser, pose, opponents, shot, shoots: bool, title: str = '') -> Path:
    """Draw ``shot`` (a chooser's candidate) and its draws' crossings seen from the ball."""
    _, s = pose.to_goal(np.array(shot.target))
    verb = 'shoot' if shoots else 'rejected, best'
    return plots.shot_figure(
        path, chooser.goal, chooser.robot.ball.radius, shot.crossings,
        shot.draw_outcomes == GOAL, (float(s), shot.target[2]),
        blockers(chooser, pose, opponents, shot),
        title=title or f'{verb}: {shot.branch}, {shot.bounces} bounce(s), chance '
                       f'{shot.chance:.2f} ({len(shot.crossings)} draws)')
