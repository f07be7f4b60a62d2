"""Benchmark of the static map and the planner."""
from __future__ import annotations

import contextlib
import gc
import math
import statistics
import threading
import time

import numpy as np
from turtle_kick.app.learning import FiredShot, LearnSettings, ShotLearner
from turtle_kick.app.learning_worker import MeasureWorker
from turtle_kick.app.planner import Planner
from turtle_kick.bench import Measurement, per_call_times
from turtle_kick.files.static_map_file import load_checked_map, load_map_box, map_fingerprint
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation.observations import ObservationModel, observe
from turtle_kick.model.map.builder import build
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.nodes.heap import freeze_heap

SECTION = 'planner'
BENCH_OFFSET = (0.01, 0.0)     # m: the ball offset of the bench's plans
#: Plans timed with a pause between them, and the pause [s]: the node bench's shortest gap
#: between targets (its air phase's).
COLD_PLANS, COLD_PAUSE = 200, 0.02
#: Learned corrections applied, each followed by a plan.
CORRECTIONS = 50
#: Goals [ms] (median, 99th percentile) of the plans with air that a robot's node meets: cold
#: caches (a target every few hundred ms), and after one bounce.
AIR_COLD_GOALS, AIR_BOUNCE_GOALS = (0.5, 1.0), (1.0, 3.0)


def reference_workload() -> float:
    """
    Run a fixed CPU workload of the plan's kind and return the result (to keep it computed).

    2,000 scalar multiply-adds and square roots in plain Python and 100 numpy calls on arrays
    of ten elements: a yardstick the plan time is divided by, so that it travels between
    machines (its own time is printed next to it).
    """
    total = 0.0
    for i in range(2000):
        x = i * 1e-3
        total += math.sqrt(x * x + 1.0) * 0.5 - x
    small = np.linspace(0.0, 1.0, 10)
    for _ in range(25):
        total += float(np.sqrt(small * small + 1.0).sum()) + float(np.hypot(small, total).max())
    return total


def _plan_times(planner, volts, targets, bounces: int, clock=time.perf_counter,
                jitter=None, pause: float = 0.0) -> np.ndarray:
    """
    Milliseconds of planning each target fresh on ``clock``, sensors updated before each.

    ``pause``: seconds of sleep between two plans (:func:`~turtle_kick.bench.per_call_times`).

    ``jitter``: None (the same readings every time: one reduced map) or a generator that moves
    the ball offset (sd 0.5 mm) and the capacitor voltage (sd 1 V) before each plan, as a real
    handler and capacitor do: a new reduced map for (nearly) every plan.
    """
    stamps = iter(np.arange(len(targets) * 4) * 1e-3)
    count = len(targets)
    readings = np.tile([float(volts[0]), float(volts[1]), 400.0], (count, 1))
    if jitter is not None:                                 # made before the clock runs
        offsets = BENCH_OFFSET + jitter.normal(0.0, 5e-4, (count, 2))
        robot = planner.robot
        readings[:, 0:2] = np.column_stack(potentiometers_from_offset(
            robot.handler, robot.ball.radius, offsets))
        readings[:, 2] += jitter.normal(0.0, 1.0, count)
    readings = iter(readings.tolist())

    def plan_fresh_target(target=iter(targets)):
        now = next(stamps)
        left, right, voltage = next(readings)
        planner.set_potentiometers(left, right, now)
        planner.set_capacitor_voltage(voltage, now)
        planner.plan(next(target), bounces, now)

    plan_fresh_target()                                    # builds the cached reduced map
    return np.array(per_call_times(plan_fresh_target, len(targets) - 1, clock, pause)) * 1e3


def _after_corrections(planner, volts, targets, rng) -> tuple[np.ndarray, np.ndarray]:
    """
    Milliseconds (CPU) of applying a new learned correction, and of the plan that follows it.

    As after each learned shot on a robot: a correction of the launch velocity of a few cm/s,
    then a fresh target. Applying it rebuilds the grid start (after the fire, off the target's
    path); the plan then finds it ready. The sensors stay as they were: on a robot they have
    moved by then, and the plan also builds its fine reduced map (the moving-sensors rows).
    """
    planner.set_potentiometers(float(volts[0]), float(volts[1]), 0.0)
    planner.plan(targets[0], 0, 0.0)                  # builds the air's defect table, once
    freeze_heap()                                     # as the node's (per_call_times)
    applied, planned = [], []
    for target in targets:
        terms = np.zeros((3, 9))
        terms[0, 3:6] = rng.normal(0.0, 0.05, 3)
        start = time.process_time()
        planner.set_correction(terms)
        applied.append(time.process_time() - start)
        start = time.process_time()
        planner.plan(target, 0, 0.0)
        planned.append(time.process_time() - start)
    planner.set_correction(None)
    return np.array(applied) * 1e3, np.array(planned) * 1e3


def _beside_estimates(planner, volts, targets, worker: str) -> np.ndarray:
    """
    Milliseconds of cold plans (as :data:`COLD_PAUSE` apart) while learning estimates flights.

    ``worker`` 'thread' or 'process': one estimate after another of a fired shot's observed
    flight (:meth:`~turtle_kick.app.learning.ShotLearner.measure`, air, kicker_sim's camera)
    runs all the time on a thread of this process or in a :class:`~turtle_kick.app.\
learning_worker.MeasureWorker` process, as kick_planner's learning runs after each fire.
    """
    learner = ShotLearner(planner.static_map, planner.robot.ball, None, LearnSettings())
    inputs = (0.8, 0.2, *BENCH_OFFSET, 400.0)
    path = ball_path(planner.static_map.predict(np.array(inputs)), planner.robot.ball)
    track = observe(path, ObservationModel(), np.random.default_rng(0))
    shot = FiredShot(inputs, float(track.times[0]) - 0.01)
    observations = (shot, track.times.tolist(), track.positions.tolist(), {})
    stop = threading.Event()
    if worker == 'thread':
        def estimates():
            while not stop.is_set():
                learner.measure(*observations)
        running = threading.Thread(target=estimates)
        running.start()
        done = running.join
    else:
        measure = MeasureWorker(learner)
        measure.warm_up().result()
        measure.submit(*observations).result()             # its imports and first estimate

        def again(_=None):
            if not stop.is_set():
                with contextlib.suppress(RuntimeError):     # shut down meanwhile
                    measure.submit(*observations).add_done_callback(again)
        again()
        done = measure.shutdown
    try:
        return _plan_times(planner, volts, targets, 0, pause=COLD_PAUSE)
    finally:
        stop.set()
        done()


def _collection_pauses(planner, volts, targets) -> tuple[float, float]:
    """
    Milliseconds of a full garbage collection of this process's heap, then of a frozen one.

    The first after the rows before it (the planners, their maps and tables: what a node's
    start leaves, and more); the second after :func:`~turtle_kick.nodes.heap.freeze_heap` (as
    every node does before it spins) and a plan of each target. Unfrozen again afterwards.
    """
    gc.unfreeze()                                     # what the rows before froze
    gc.collect()                                      # the garbage first: the live heap alone
    start = time.perf_counter()
    gc.collect()
    unfrozen = time.perf_counter() - start
    freeze_heap()
    _plan_times(planner, volts, targets, 0)
    start = time.perf_counter()
    gc.collect()
    frozen = time.perf_counter() - start
    gc.unfreeze()
    return unfrozen * 1e3, frozen * 1e3


def _targets(count: int, bounces: int, rng: np.random.Generator) -> np.ndarray:
    """
    Return ``count`` random targets for plans after ``bounces`` bounces.

    k = 0: 3.5-7 m away, 0.4-1.6 m high; k >= 1 further and lower, 4.5-8 m and 0.2-0.6 m (the
    bounce targets of test_planner's kind).
    """
    near, height = ((3.5, 7.0), (0.4, 1.6)) if bounces == 0 else ((4.5, 8.0), (0.2, 0.6))
    return np.column_stack([rng.uniform(*near, count), rng.uniform(-0.5, 0.5, count),
                            rng.uniform(*height, count)])


def _rows(label: str, times, goals=(None, None)) -> list[Measurement]:
    return [Measurement(SECTION, f'{label}: median', float(np.median(times)), 'ms', goals[0]),
            Measurement(SECTION, f'{label}: 99th percentile', float(np.percentile(times, 99)),
                        'ms', goals[1])]


def run(quick: bool) -> list[Measurement]:
    count = 200 if quick else 2000
    rng = np.random.default_rng(3)
    static_map, robot = load_checked_map(ball_file='ball_paper.yaml')
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, BENCH_OFFSET)
    targets = _targets(count, 0, rng)
    times = _plan_times(planner, volts, targets, 0)
    cpu_times = _plan_times(planner, volts, targets, 0, time.process_time)
    bounce_times = _plan_times(planner, volts, _targets(count // 4, 1, rng), 1)
    air_map, air_robot = load_checked_map()                  # ball.yaml: real air on turf
    air_planner = Planner(air_map, air_robot)
    air_targets = _targets(max(count // 4, 50), 0, rng)
    air_times = _plan_times(air_planner, volts, air_targets, 0)
    air_cpu_times = _plan_times(air_planner, volts, air_targets, 0, time.process_time)
    air_bounce = _plan_times(air_planner, volts, _targets(max(count // 40, 20), 1, rng), 1,
                             time.process_time)
    moving = _plan_times(planner, volts, targets[: count // 2], 0, time.process_time, rng)
    air_moving = _plan_times(air_planner, volts, air_targets, 0, time.process_time, rng)
    # As in the node, where targets come tens of milliseconds apart: other work and the idle
    # core have pushed the planner's code and tables out of the caches by then.
    cold = _plan_times(planner, volts, targets[:COLD_PLANS], 0, pause=COLD_PAUSE)
    air_cold = _plan_times(air_planner, volts, air_targets[:COLD_PLANS], 0, pause=COLD_PAUSE)
    beside = {worker: _beside_estimates(air_planner, volts, air_targets[:COLD_PLANS], worker)
              for worker in ('thread', 'process')}
    applied, after_correction = _after_corrections(planner, volts, targets[:CORRECTIONS], rng)
    air_applied, air_after = _after_corrections(air_planner, volts, air_targets[:CORRECTIONS],
                                                rng)
    unfrozen, frozen = _collection_pauses(air_planner, volts, air_targets[:100])
    reference = statistics.median(per_call_times(reference_workload, 50 if quick else 300)) * 1e3
    median = float(np.median(times))
    results = [
        *_rows('plan, fresh target', times, (0.3, 1.0)),
        *_rows('plan, fresh target, CPU time of this process', cpu_times, (0.3, 1.0)),
        *_rows('plan, fresh target after 1 bounce', bounce_times),
        *_rows('plan with air (ball.yaml), fresh target', air_times, (0.3, 1.0)),
        *_rows('plan with air (ball.yaml), fresh target, CPU time of this process',
               air_cpu_times, (0.3, 1.0)),
        *_rows('plan with air (ball.yaml), fresh target after 1 bounce, CPU time',
               air_bounce, AIR_BOUNCE_GOALS),
        *_rows('plan, fresh target and moving sensors (a new reduced map per plan), CPU time',
               moving),
        *_rows('plan with air (ball.yaml), fresh target and moving sensors, CPU time',
               air_moving),
        *_rows(f'plan, fresh target, {COLD_PAUSE * 1e3:g} ms after the last (cold caches)',
               cold),
        *_rows(f'plan with air (ball.yaml), fresh target, {COLD_PAUSE * 1e3:g} ms after the '
               'last (cold caches)', air_cold, AIR_COLD_GOALS),
        *[row for worker, times in beside.items() for row in _rows(
            'the same while learning estimates flights ' + (
                'on a thread' if worker == 'thread' else "in a worker process (kick_planner's)"),
            times)],
        *_rows('applying a new learned correction (after a fire), CPU time', applied),
        *_rows('plan, fresh target, first after a new learned correction, CPU time',
               after_correction),
        *_rows('with air (ball.yaml): applying a new learned correction, CPU time', air_applied),
        *_rows('plan with air (ball.yaml), fresh target, first after a new learned correction, '
               'CPU time', air_after),
        Measurement(SECTION, 'a full garbage collection of this process (the planners, '
                    'their maps and tables), wall clock', unfrozen, 'ms'),
        Measurement(SECTION, 'the same after freeze_heap() (every node, before it spins) and '
                    '100 plans with air', frozen, 'ms'),
        Measurement(SECTION, 'CPU reference workload (2,000 Python flops + 100 numpy calls), '
                    'median', reference, 'ms'),
        Measurement(SECTION, 'plan, fresh target: median / CPU reference workload',
                    median / reference, 'x'),
    ]
    if not quick:
        box = load_map_box()
        start = time.perf_counter()
        build(robot, box, map_fingerprint(robot, box, static_map.form), form=static_map.form)
        results.append(Measurement(SECTION, 'build-map (12,000 + 3,000 shots, fit)',
                                   time.perf_counter() - start, 's', 30.0))
    return results
