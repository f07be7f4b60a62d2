"""Benchmark of the robot-ball interaction model: one shot and a batch."""
from __future__ import annotations

import statistics

import numpy as np
from turtle_kick.bench import best_time, Measurement, per_call_times
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.robot.kicker import kick

SECTION = 'kicker'


def random_inputs(robot, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``count`` inputs (duty, lever angle, offset x, offset y) uniform over the box U."""
    box = robot.inputs
    return [rng.uniform(*getattr(box, name), count)
            for name in ('duty_cycle', 'lever_angle', 'ball_offset_x', 'ball_offset_y')]


def run(quick: bool) -> list[Measurement]:
    robot = load_robot()
    rng = np.random.default_rng(3)
    one = per_call_times(lambda: kick(robot, 0.8, 0.2, 0.01, 0.005), 20 if quick else 200)
    count = 10_000
    batch = random_inputs(robot, count, rng)
    seconds = best_time(lambda: kick(robot, *batch), 1 if quick else 3)
    return [
        Measurement(SECTION, 'kick: one shot, median', statistics.median(one) * 1e3, 'ms', 5.0),
        Measurement(SECTION, 'kick: shots per second (batch of 10,000 over U)', count / seconds,
                    'kicks/s', 5000.0, 'higher'),
    ]
