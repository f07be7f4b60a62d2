"""
Benchmark of the flight estimator (doc/estimation.md): accuracy in two worlds, time per estimate.

*Model world*: the estimator's own assumptions (the default ball, isotropic Gaussian noise of
1.5 cm per coordinate, 50 Hz), shots of 6-12 m/s at 14-46 degrees with random spin.
*kicker_sim world*: what kicker_sim publishes with ``robot_file: robot_truth_example.yaml``:
the truth robot's kicks over random duty cycles (0.3-1) and lever angles (its whole range),
flown in the shipped ball's world (``ball.yaml``: real air, FIFA turf) by the integrated path,
seen by the camera model with its defaults (50 Hz, 1.5 cm RMS, twice as much along the ray from
a camera 0.75 m above the robot centre), the same code the node runs, without DDS.
The estimator is given that camera (each point weighted by its ray covariance); the rows
marked "isotropic weighting" give it only the RMS noise, as before the camera was known.
Errors are against the true state at the estimate's time. The Cramer-Rao rows are each shot's
bound at its true state (:func:`~turtle_kick.model.estimation.flight.cramer_rao`, the true noise
covariance): the predicted velocity sd, sqrt(trace C_v) / |v|, says what the track's
information allows; the mean squared velocity error in units of the bound (e^T C_v^-1 e) is 3
for an efficient estimator.
"""
from __future__ import annotations

import copy
import statistics
import time

import numpy as np
from turtle_kick.bench import Measurement
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation import estimate_flight, EstimationError
from turtle_kick.model.estimation.flight import cramer_rao
from turtle_kick.model.estimation.observations import ObservationModel, observe
from turtle_kick.model.robot.kicker import kick

SECTION = 'estimation'
SHORT = 0.3     # s: the goal's track length
PRIOR_SD = 5.0  # rad/s: the spread of the planner's predicted spin used as a prior
FAST = 8.0      # m/s: the speed band of shots at goal


class _Noisy:
    """A flight seen with isotropic Gaussian noise: the estimator's own noise model."""

    def __init__(self, flight, noise, rng):
        self.flight, self.noise, self.rng = flight, noise, rng

    def states_at(self, t):
        state = self.flight.states_at(t).copy()
        state[..., 0:3] += self.rng.normal(0.0, self.noise, state[..., 0:3].shape)
        return state


def _model_shots(count, ball, rng):
    speed, elevation = rng.uniform(6, 12, count), rng.uniform(0.25, 0.8, count)
    yaw = rng.uniform(-0.3, 0.3, count)
    q = np.zeros((count, 9))
    q[:, 0], q[:, 2] = 0.3, ball.radius
    q[:, 3] = speed * np.cos(elevation) * np.cos(yaw)
    q[:, 4] = speed * np.cos(elevation) * np.sin(yaw)
    q[:, 5] = speed * np.sin(elevation)
    q[:, 6:9] = rng.uniform(-20, 20, (count, 3))
    return q


def _evaluate(shots, ball, camera, span, rng, isotropic=False, spins=None, spin_sd=None,
              weighted=True, bound=False, true_spin=False):
    """
    Return the errors of the estimates of each shot's first ``span`` s: dict of lists.

    ``true_spin``: the spin held at the true one (at the first observation).
    """
    out = {'velocity': [], 'position': [], 'coordinate': [], 'spin': [], 'seconds': [],
           'refused': 0, 'bounced': [], 'flagged': 0, 'injected': 0, 'false': 0, 'speed': [],
           'bound_velocity': [], 'bound_position': [], 'bound_chi2': []}
    for i, q0 in enumerate(shots):
        flight = ball_path(q0, ball)
        if isotropic:
            times = np.arange(rng.uniform(0, 1 / camera.rate), span, 1 / camera.rate)
            positions = _Noisy(flight, camera.noise, rng).states_at(times)[:, 0:3]
            outlier = np.zeros(times.size, dtype=bool)
        else:
            track = observe(flight, camera, rng)
            keep = track.times <= track.times[0] + span
            times, positions, outlier = (track.times[keep], track.positions[keep],
                                         track.outlier[keep])
        noise = {'camera': camera} if weighted and not isotropic else {'noise': camera.noise}
        spin = None if spins is None else spins[i]
        if true_spin:
            spin = flight.states_at([times[0]])[0, 6:9]
        start = time.perf_counter()
        try:
            estimate = estimate_flight(times, positions, ball, **noise, spin=spin,
                                       spin_sd=spin_sd)
        except EstimationError:
            out['refused'] += 1
            continue
        out['seconds'].append(time.perf_counter() - start)
        truth = flight.states_at([estimate.time])[0]
        error = estimate.state - truth
        speed = np.linalg.norm(truth[3:6])
        out['speed'].append(speed)
        out['velocity'].append(np.linalg.norm(error[3:6]) / speed)
        out['position'].append(np.linalg.norm(error[0:3]))
        out['coordinate'].extend(np.abs(error[0:3]))
        out['bounced'].append(float(np.ravel(flight.first_impact_time)[0]) <= times[-1])
        if estimate.bounces and np.all(np.isfinite(estimate.standard_deviation[6:8])):
            out['spin'].append(np.linalg.norm(error[6:8]))
        if bound:
            inliers = np.setdiff1d(np.arange(times.size), estimate.outliers)
            c = cramer_rao(times[inliers], truth, ball, spin_sd=spin_sd, hold_spin=true_spin,
                           **({'noise': camera.noise} if isotropic else {'camera': camera}))
            out['bound_velocity'].append(np.sqrt(np.trace(c[3:6, 3:6])) / speed)
            out['bound_position'].append(np.sqrt(np.trace(c[0:3, 0:3])))
            out['bound_chi2'].append(error[3:6] @ np.linalg.solve(c[3:6, 3:6], error[3:6]))
        flagged = np.zeros(times.size, dtype=bool)
        flagged[list(estimate.outliers)] = True
        out['injected'] += int(outlier.sum())
        out['flagged'] += int((flagged & outlier).sum())
        out['false'] += int((flagged & ~outlier).sum())
    return out


def _band(out, fast: bool, key: str = 'velocity'):
    """Return the ``key`` values of the shots above (or up to) :data:`FAST`."""
    return [e for e, v in zip(out[key], out['speed']) if (v > FAST) == fast]


def _median(values, scale=1.0):
    return statistics.median(values) * scale if values else float('nan')


def run(quick: bool) -> list[Measurement]:
    rng = np.random.default_rng(2026)
    count = 12 if quick else 60
    sim_count = 4 if quick else 20          # the integrated path in air: ~1 s per estimate
    ball = Ball()
    camera = ObservationModel()
    model = _evaluate(_model_shots(count, ball, rng), ball, camera, SHORT, rng, isotropic=True)
    truth = load_robot('robot_truth_example.yaml')
    inputs = (rng.uniform(0.3, 1.0, sim_count),
              rng.uniform(*truth.inputs.lever_angle, sim_count))
    shots = kick(truth, *inputs).ball_state
    # The same tracks once more, weighted alike (a copy of the noise stream).
    isotropic = _evaluate(shots, truth.ball, camera, SHORT, copy.deepcopy(rng), weighted=False,
                          bound=True)
    known = _evaluate(shots, truth.ball, camera, SHORT, copy.deepcopy(rng), bound=True,
                      true_spin=True)
    short = _evaluate(shots, truth.ball, camera, SHORT, rng, bound=True)
    # What the planner predicts for the same inputs (its model, robot.yaml) as a spin prior.
    planned = kick(load_robot('robot.yaml'), *inputs).ball_state[:, 6:9]
    primed = _evaluate(shots, truth.ball, camera, SHORT, rng, spins=planned, spin_sd=PRIOR_SD,
                       bound=True)
    free = [v for v, b in zip(short['velocity'], short['bounced']) if not b]
    full = _evaluate(shots, truth.ball, camera, camera.duration, rng)
    faulty = _evaluate(shots, truth.ball, ObservationModel(dropout=0.1, outlier_fraction=0.02),
                       camera.duration, rng)
    n = len(short['velocity'])
    return [
        Measurement(SECTION, f'model world, {SHORT:g} s: velocity error, median',
                    _median(model['velocity'], 100), '%', 1.0),
        Measurement(SECTION, f'model world, {SHORT:g} s: position error per coordinate, median',
                    _median(model['coordinate'], 100), 'cm', 1.0),
        Measurement(SECTION, f'model world, {SHORT:g} s: tracks refused', model['refused'],
                    f'of {count}'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: velocity error, median',
                    _median(short['velocity'], 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: shots within 1 % velocity',
                    100 * np.mean(np.array(short['velocity']) < 0.01), '%'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, isotropic weighting (the same '
                    'tracks): velocity error, median', _median(isotropic['velocity'], 100), '%',
                    1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, isotropic weighting: mean squared '
                    'velocity error in Cramer-Rao units (3: efficient)',
                    statistics.fmean(isotropic['bound_chi2']), '1'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: Cramer-Rao velocity sd '
                    '(sqrt trace / speed), median', _median(short['bound_velocity'], 100), '%',
                    1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: shots whose Cramer-Rao velocity '
                    'sd is below 1 %', 100 * np.mean(np.array(short['bound_velocity']) < 0.01),
                    '%'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: mean squared velocity error in '
                    'Cramer-Rao units (3: efficient)', statistics.fmean(short['bound_chi2']),
                    '1'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, shots above {FAST:g} m/s: velocity '
                    f'error, median (of {len(_band(short, True))})',
                    _median(_band(short, True), 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, shots up to {FAST:g} m/s: velocity '
                    f'error, median (of {len(_band(short, False))})',
                    _median(_band(short, False), 100), '%'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: Cramer-Rao velocity sd, median, '
                    f'shots above / up to {FAST:g} m/s: above',
                    _median(_band(short, True, 'bound_velocity'), 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: Cramer-Rao velocity sd, median, '
                    f'shots above / up to {FAST:g} m/s: up to',
                    _median(_band(short, False, 'bound_velocity'), 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, no bounce in the track: velocity '
                    'error, median', _median(free, 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the planned spin as a prior '
                    f'(sd {PRIOR_SD:g} rad/s): velocity error, median',
                    _median(primed['velocity'], 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the planned spin as a prior: '
                    'shots within 1 % velocity',
                    100 * np.mean(np.array(primed['velocity']) < 0.01), '%'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the spin prior: Cramer-Rao '
                    'velocity sd, median', _median(primed['bound_velocity'], 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the spin prior: mean squared '
                    'velocity error in Cramer-Rao units', statistics.fmean(primed['bound_chi2']),
                    '1'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the true spin held: velocity '
                    'error, median', _median(known['velocity'], 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the true spin held: Cramer-Rao '
                    'velocity sd, median', _median(known['bound_velocity'], 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the true spin held: mean squared '
                    'velocity error in Cramer-Rao units (3: efficient)',
                    statistics.fmean(known['bound_chi2']), '1'),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the true spin held: Cramer-Rao '
                    f'velocity sd, median, shots above {FAST:g} m/s',
                    _median(_band(known, True, 'bound_velocity'), 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the true spin held: Cramer-Rao '
                    f'velocity sd, median, shots up to {FAST:g} m/s',
                    _median(_band(known, False, 'bound_velocity'), 100), '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the true spin held: velocity '
                    f'error, median, shots up to {FAST:g} m/s', _median(_band(known, False), 100),
                    '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the true spin held: position '
                    'error (3-D), median', _median(known['position'], 100), 'cm', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s, the spin prior, shots above '
                    f'{FAST:g} m/s: velocity error, median', _median(_band(primed, True), 100),
                    '%', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: position error (3-D), median',
                    _median(short['position'], 100), 'cm', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: position error per coordinate, '
                    'median', _median(short['coordinate'], 100), 'cm', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: Cramer-Rao position sd (3-D, '
                    'sqrt trace), median', _median(short['bound_position'], 100), 'cm', 1.0),
        Measurement(SECTION, f'kicker_sim world, {SHORT:g} s: tracks refused', short['refused'],
                    f'of {n + short["refused"]}'),
        Measurement(SECTION, f'kicker_sim world, {camera.duration:g} s: velocity error, median',
                    _median(full['velocity'], 100), '%'),
        Measurement(SECTION, f'kicker_sim world, {camera.duration:g} s with a bounce: launch '
                    'spin (w_x, w_y) error, median', _median(full['spin']), 'rad/s'),
        Measurement(SECTION, 'kicker_sim world, 2 % outliers + 10 % dropouts: outliers flagged',
                    100 * faulty['flagged'] / max(faulty['injected'], 1), '%', 100.0, 'higher'),
        Measurement(SECTION, 'kicker_sim world, 2 % outliers + 10 % dropouts: inliers flagged',
                    faulty['false'], 'points'),
        Measurement(SECTION, f'time per estimate, {SHORT:g} s track, median',
                    _median(short['seconds'], 1e3), 'ms'),
        Measurement(SECTION, f'time per estimate, {camera.duration:g} s track, median',
                    _median(full['seconds'], 1e3), 'ms'),
    ]
