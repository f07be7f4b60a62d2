"""Benchmark of the static map and the planner (issue: the static map and the shot planner)."""
from __future__ import annotations

import time

import numpy as np
from turtle_kick.bench import Measurement, per_call_times
from turtle_kick.model.map.builder import build
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.planner import Planner
from turtle_kick.static_map_file import load_checked_map, load_map_box, map_fingerprint

SECTION = 'planner'


def _plan_times(ball_file: str, count: int):
    """Milliseconds per plan of fresh random targets (k = 0) with the ball of ``ball_file``."""
    static_map, robot = load_checked_map(ball_file=ball_file)
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, (0.01, 0.0))
    rng = np.random.default_rng(3)
    targets = np.column_stack([rng.uniform(3.5, 7.0, count), rng.uniform(-0.5, 0.5, count),
                               rng.uniform(0.4, 1.6, count)])
    clock = iter(np.arange(count * 4) * 1e-3)

    def plan_fresh_target(target=iter(targets)):
        now = next(clock)
        planner.set_potentiometers(float(volts[0]), float(volts[1]), now)
        planner.set_capacitor_voltage(400.0, now)
        planner.plan(next(target), 0, now)

    plan_fresh_target()                                    # builds the cached reduced map
    return np.array(per_call_times(plan_fresh_target, count - 1)) * 1e3, static_map, robot


def run(quick: bool) -> list[Measurement]:
    count = 200 if quick else 2000
    times, static_map, robot = _plan_times('ball_paper.yaml', count)
    air, _, _ = _plan_times('ball.yaml', max(count // 20, 20))
    results = [
        Measurement(SECTION, 'plan, fresh target: median', float(np.median(times)), 'ms', 0.3),
        Measurement(SECTION, 'plan, fresh target: 99th percentile', float(np.percentile(times, 99)), 'ms', 1.0),
        Measurement(SECTION, 'plan with air (ball.yaml), fresh target: median',
                    float(np.median(air)), 'ms', 0.3),
    ]
    if not quick:
        box = load_map_box()
        start = time.perf_counter()
        build(robot, box, map_fingerprint(robot, box, static_map.form), form=static_map.form)
        results.append(Measurement(SECTION, 'build-map (12,000 + 3,000 shots, fit)',
                                   time.perf_counter() - start, 's', 30.0))
    return results
