"""
Benchmark of shooting on the move (doc/moving.md): the two steps from a driving, turning robot.

CPU time of this process (the machine is shared): step 1 (:meth:`MovingPlanner.plan
<turtle_kick.app.moving_shot.MovingPlanner.plan>`, the lever angle for the pose predicted at
the fire) and step 2 (:meth:`~turtle_kick.app.moving_shot.MovingPlanner.refine`, the duty cycle
and heading for the pose measured at the fire, 50 ms later than predicted) for random targets
and twists up to 3 m/s and 2 rad/s, without and with air; and the same at rest, where both are
the standing planner's.
"""
from __future__ import annotations

import time

import numpy as np
from turtle_kick.app.moving_shot import MotionSettings, MovingPlanner
from turtle_kick.app.planner import Planner
from turtle_kick.bench import Measurement
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.robot.motion import predict_pose
from turtle_kick.nodes.heap import freeze_heap

SECTION = 'moving'
OFFSET = (0.01, 0.0)          # m: the ball offset, as the planner bench's
FIRE_DELAY, LATE = 0.2, 0.05  # s: the plan's expected time to the fire, and the fire's delay


def _shots(moving: MovingPlanner, targets, twists, bounces: int = 0):
    """Return the CPU milliseconds of step 1 and of step 2 for each reachable target."""
    freeze_heap()                                     # as the node's (per_call_times)
    robot = moving.planner.robot
    volts = [float(v) for v in potentiometers_from_offset(robot.handler, robot.ball.radius,
                                                          OFFSET)]
    first, second = [], []
    for i, (target, twist) in enumerate(zip(targets.tolist(), twists)):
        start = 10.0 * (i + 1)                            # one shot every 10 s
        moving.planner.set_potentiometers(*volts, start)
        moving.set_odometry(np.zeros(3), twist, start)
        clock = time.process_time()
        plan = moving.plan(target, bounces, start)
        first.append(time.process_time() - clock)
        if not plan.reachable:
            continue
        fire = start + FIRE_DELAY + LATE
        moving.planner.set_potentiometers(*volts, fire)
        for stamp in np.linspace(fire - 0.1, fire, 11).tolist():
            moving.planner.set_lever_angle(plan.shot.lever_angle, stamp)
        moving.set_odometry(predict_pose(np.zeros(3), twist, fire - start), twist, fire)
        clock = time.process_time()
        moving.refine(plan, fire)
        second.append(time.process_time() - clock)
    return np.array(first) * 1e3, np.array(second) * 1e3


def _rows(label: str, times) -> list[Measurement]:
    return [Measurement(SECTION, f'{label}: median', float(np.median(times)), 'ms'),
            Measurement(SECTION, f'{label}: 99th percentile', float(np.percentile(times, 99)),
                        'ms')]


def run(quick: bool) -> list[Measurement]:
    count = 40 if quick else 300
    rng = np.random.default_rng(21)
    targets = np.column_stack([rng.uniform(3.5, 7.0, count), rng.uniform(-0.5, 0.5, count),
                               rng.uniform(0.5, 1.5, count)])
    speed, heading = rng.uniform(1.0, 3.0, count), rng.uniform(-np.pi, np.pi, count)
    twists = np.column_stack([speed * np.cos(heading), speed * np.sin(heading),
                              rng.uniform(-2.0, 2.0, count)])
    # After one bounce: fewer (a plan in air takes ~10 ms), further and lower (the planner
    # bench's one-bounce targets).
    bounce_count = 10 if quick else 60
    bounce_targets = np.column_stack([rng.uniform(4.5, 7.0, bounce_count),
                                      rng.uniform(-0.5, 0.5, bounce_count),
                                      rng.uniform(0.2, 0.5, bounce_count)])
    results = []
    for ball_file, label in (('ball_paper.yaml', ''), ('ball.yaml', ' with air (ball.yaml)')):
        static_map, robot = load_checked_map(ball_file=ball_file)
        moving = MovingPlanner(Planner(static_map, robot), MotionSettings(fire_delay=FIRE_DELAY))
        _shots(moving, targets[:2], np.zeros((2, 3)))     # builds the reduced map, once
        for name, shown in (('at rest', np.zeros_like(twists)), ('moving', twists)):
            first, second = _shots(moving, targets, shown)
            results += _rows(f'step 1{label}, robot {name}, CPU time', first)
            results += _rows(f'step 2{label}, robot {name}, CPU time', second)
        first, second = _shots(moving, bounce_targets, twists[:len(bounce_targets)], 1)
        results += _rows(f'step 1{label}, robot moving, after 1 bounce, CPU time', first)
        results += _rows(f'step 2{label}, robot moving, after 1 bounce, CPU time', second)
    return results
