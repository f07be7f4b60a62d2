"""Benchmark of the free-ball model: batch prediction and the inverse."""
from __future__ import annotations

import statistics

import numpy as np
from turtle_kick.bench import best_time, Measurement, per_call_times
from turtle_kick.files.config import load_section
from turtle_kick.model.air.trajectory import AirTrajectory
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.aim import aim
from turtle_kick.model.ball.trajectory import Trajectory

SECTION = 'free ball'


def random_kicks(n: int, ball: Ball, rng: np.random.Generator) -> np.ndarray:
    """
    Return n kicked balls.

    On the floor in front of the robot, 1-12 m/s, up to 60 deg, with spin.
    """
    q = np.zeros((n, 9))
    q[:, 0] = 0.25
    q[:, 2] = ball.radius
    speed = rng.uniform(1.0, 12.0, n)
    elevation = rng.uniform(0.05, np.radians(60), n)
    heading = rng.uniform(-0.5, 0.5, n)
    q[:, 3] = speed * np.cos(elevation) * np.cos(heading)
    q[:, 4] = speed * np.cos(elevation) * np.sin(heading)
    q[:, 5] = speed * np.sin(elevation)
    q[:, 6:9] = rng.uniform(-40.0, 40.0, (n, 3))
    return q


#: Rows per integration of a batch in air (of 1024 - 8192, 4096 was the fastest here).
AIR_CHUNK = 4096


def _air_states(q, ball: Ball, rng: np.random.Generator) -> np.ndarray:
    """Return kicks q (N, 9) in air, each at a random time before its third bounce."""
    out = np.empty_like(q)
    for start in range(0, q.shape[0], AIR_CHUNK):
        path = AirTrajectory(q[start:start + AIR_CHUNK], ball)
        horizon = path.bounce_time(3)
        horizon = np.where(np.isfinite(horizon), horizon, path.landing_time)
        out[start:start + AIR_CHUNK] = path.state_at(rng.uniform(0.0, 1.0, horizon.shape)
                                                     * horizon)
    return out


#: Sampling rate [Hz] of the paths in air, and the sample times evaluated at once.
AIR_SAMPLE_RATE, AIR_SAMPLE_WINDOW = 100.0, 32
#: Rows per integration when sampling paths: a window's stages stay in the cache (of 512 - 8192
#: rows and 4 - 32 samples, 1024 x 32 was the fastest here).
AIR_PATH_CHUNK = 1024


def _air_path_samples(q, ball: Ball) -> int:
    """
    Integrate kicks q (N, 9) in air once each and sample every path at 100 Hz to bounce 3.

    Return the number of samples taken before each kick's third bounce (or its landing): the
    samples after it, which the chunk's common time grid also evaluates, are not counted. The
    kicks are grouped by their flight time without air (closed form), so that a chunk's grid
    fits most of its kicks.
    """
    airless = Trajectory(q, ball.airless())
    order = np.argsort(airless.bounce_time(np.minimum(3, airless.landing)), kind='stable')
    q, counted = q[order], 0
    for start in range(0, q.shape[0], AIR_PATH_CHUNK):
        path = AirTrajectory(q[start:start + AIR_PATH_CHUNK], ball)
        horizon = path.bounce_time(3)
        horizon = np.where(np.isfinite(horizon), horizon, path.landing_time)
        times = np.arange(0.0, float(np.max(horizon)), 1.0 / AIR_SAMPLE_RATE)
        for first in range(0, times.size, AIR_SAMPLE_WINDOW):
            path.states_at(times[first:first + AIR_SAMPLE_WINDOW], interpolate=True)
        counted += int(np.sum(times[None, :] <= horizon[:, None]))
    return counted


def run(quick: bool) -> list[Measurement]:
    ball = Ball()
    rng = np.random.default_rng(1)
    n = 100_000
    q = random_kicks(n, ball, rng)
    # A time on one of the first five arcs (up to 5 bounces before it) for every state.
    trajectory = Trajectory(q, ball)
    horizon = trajectory.bounce_time(np.minimum(5, trajectory.landing))
    times = rng.uniform(0.0, 1.0, n) * horizon
    predict = best_time(lambda: Trajectory(q, ball).state_at(times), 3 if quick else 10)
    target = np.array([5.5, 0.2, 1.008])
    calls = 300 if quick else 3000
    aim0 = per_call_times(lambda: aim(target, ball, bounces=0, ball_position=(0.25, 0.0)), calls)
    aim1 = per_call_times(lambda: aim(target, ball, bounces=1, ball_position=(0.25, 0.0),
                                      spin=(0.0, -20.0, 0.0)), calls // 10)
    targets = np.column_stack([rng.uniform(3, 8, n // 10), rng.uniform(-1, 1, n // 10),
                               rng.uniform(0.2, 2.0, n // 10)])
    aim_batch = best_time(lambda: aim(targets, ball, ball_position=(0.25, 0.0)), 3)
    air = load_section(Ball, 'ball', 'ball.yaml')          # real air on FIFA turf
    air_kicks = q[:n // 10] if quick else q
    single = air_kicks[0]
    air_batch = best_time(lambda: _air_states(air_kicks, air, rng), 1)
    samples = []
    air_paths = best_time(lambda: samples.append(_air_path_samples(air_kicks, air)), 1)
    air_single = per_call_times(lambda: AirTrajectory(single, air).bounce_time(3),
                                20 if quick else 200)
    air_aim = per_call_times(lambda: aim(target, air, bounces=0, ball_position=(0.25, 0.0)),
                             3 if quick else 20)
    return [
        Measurement(SECTION, f'predict with air: states per second (batch of '
                             f'{air_kicks.shape[0]:,} in chunks of {AIR_CHUNK}, a time within '
                             '3 bounces)',
                    air_kicks.shape[0] / air_batch, 'states/s', 1e6, 'higher'),
        Measurement(SECTION, f'predict with air: states per second along the paths (batch of '
                             f'{air_kicks.shape[0]:,} in chunks of {AIR_PATH_CHUNK} grouped by '
                             'flight time, integrated once each, every path sampled at '
                             f'{AIR_SAMPLE_RATE:.0f} Hz until its 3rd bounce, interpolated)',
                    samples[0] / air_paths, 'states/s', 1e6, 'higher'),
        Measurement(SECTION, 'predict with air: one trajectory of 3 bounces, median',
                    statistics.median(air_single) * 1e3, 'ms', 1.0),
        Measurement(SECTION, 'aim k=0 with air: one call, median',
                    statistics.median(air_aim) * 1e3, 'ms'),
        Measurement(SECTION, 'predict: states per second (batch of 100,000, <= 5 bounces)',
                    n / predict, 'states/s', 5e6, 'higher'),
        Measurement(SECTION, 'aim k=0: one call, median', statistics.median(aim0) * 1e6, 'us',
                    50.0),
        Measurement(SECTION, 'aim k=1: one call, median', statistics.median(aim1) * 1e6, 'us'),
        Measurement(SECTION, 'aim k=0: targets per second (batch of 10,000)',
                    targets.shape[0] / aim_batch, 'targets/s', None, 'higher'),
    ]
