"""Benchmark of the shot chooser: one decision with air, keeper and defenders (goal 20 / 50 ms)."""
from __future__ import annotations

import math
import time

import numpy as np
from turtle_kick.app.shooting import KickSpread, Opponents, ShotChooser
from turtle_kick.bench import Measurement, per_call_times
from turtle_kick.files.field_config import load_goal, load_opponents, load_spread
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.shooting.goal import GoalPose

SECTION = 'shooting'
OFFSET, VOLTAGE = (0.01, 0.0), 400.0


def scenarios(count: int, rng: np.random.Generator) -> list[tuple[GoalPose, Opponents]]:
    """
    Random shots: the goal 3-9 m away within +-45 degrees, facing the robot.

    A keeper on its line or up to 1.5 m in front of it, up to 0.5 m off the centre; 0-2
    defenders between 1 m from the robot and 1 m before the keeper, within 1 m of the line.
    """
    out = []
    for _ in range(count):
        distance, bearing = rng.uniform(3.0, 9.0), rng.uniform(-math.pi / 4, math.pi / 4)
        x, y = distance * math.cos(bearing), distance * math.sin(bearing)
        pose = GoalPose(x, y, math.atan2(-y, -x))
        out_front, aside = rng.uniform(0.0, 1.5), rng.uniform(-0.5, 0.5)
        keeper = pose.to_base(aside, 0.0)[0:2] + out_front * pose.normal
        defenders = []
        for _ in range(rng.integers(0, 3)):
            low = 1.0 / distance
            share = rng.uniform(low, max(1.0 - (out_front + 1.0) / distance, low + 0.05))
            side = rng.uniform(-1.0, 1.0) * np.array([-math.sin(bearing), math.cos(bearing)])
            defenders.append(tuple((share * np.array([x, y]) + side).tolist()))
        out.append((pose, Opponents(tuple(keeper.tolist()), obstacles=tuple(defenders))))
    return out


def run(quick: bool) -> list[Measurement]:
    static_map, robot = load_checked_map()                  # ball.yaml: real air on turf
    keeper, player = load_opponents()
    chooser = ShotChooser(static_map, robot, load_goal(), keeper, player,
                          KickSpread.configured(load_spread()))
    start = time.perf_counter()
    chooser.grid(OFFSET, VOLTAGE)
    grid_time = time.perf_counter() - start
    cases = iter(scenarios(10 if quick else 100, np.random.default_rng(20)) * 2)

    def decide():
        pose, opponents = next(cases)
        chooser.choose(pose, OFFSET, VOLTAGE, opponents)

    count = 10 if quick else 100
    wall = np.array(per_call_times(decide, count)) * 1e3
    cpu = np.array(per_call_times(decide, count, time.process_time)) * 1e3
    label = 'decision with air, keeper and 0-2 defenders, grid ready'
    return [
        Measurement(SECTION, f'{label}: median', float(np.median(wall)), 'ms', 20.0),
        Measurement(SECTION, f'{label}: 99th percentile', float(np.percentile(wall, 99)), 'ms',
                    50.0),
        Measurement(SECTION, f'{label}, CPU time: median', float(np.median(cpu)), 'ms', 20.0),
        Measurement(SECTION, f'{label}, CPU time: 99th percentile', float(np.percentile(cpu, 99)),
                    'ms', 50.0),
        Measurement(SECTION, 'the grid of one sensor cell (once per ball offset 5 mm and 10 V)',
                    grid_time * 1e3, 'ms'),
    ]
