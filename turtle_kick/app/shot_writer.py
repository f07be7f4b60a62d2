"""
The shot log's bag of one fired shot, with the planned path: what the shot logger's worker does.

Building a bag is ~35 ms of Python (rosbags, :mod:`turtle_kick.files.shot_log`); kick_planner
runs :func:`write_logged_shot` in a worker process
(:class:`~turtle_kick.app.worker_process.Worker`), not on a thread of its own: there a cold
plan with air that started meanwhile took 11-12 ms instead of 0.9 (median; p99 32-42 ms).
"""
from __future__ import annotations

from pathlib import Path

from turtle_kick.app.planner import predicted_path, ShotPlan
from turtle_kick.files.shot_log import ShotRecord, write_shot
from turtle_kick.model.ball import Ball


def write_logged_shot(directory, record: ShotRecord, plan: ShotPlan, ball: Ball,
                      namespace: str) -> Path:
    """Add the plan's predicted path (in ``ball``'s model) to ``record``, write its bag."""
    times, states, _ = predicted_path(plan, ball)
    record.path_times, record.path_positions = times, states[:, :3]
    return write_shot(directory, record, namespace)
