"""
Calibration from shot logs: observed flights -> each shot's true q0 -> ball entries and map.

For every shot (:mod:`turtle_kick.files.shot_log`) the flight estimator
(:func:`turtle_kick.model.estimation.flight.estimate_flight`) gives the ball state at the first
kept observation (each observation weighted by the camera's noise covariance where the camera
is known; the spin fitted with a prior of :data:`SPIN_SD` around the spin the map predicts for
the shot, which keeps the fit in air out of the local optima of a wrong spin). The map's q0
is the state at the launch, which comes a few milliseconds (the command's way to the kicker,
the kick itself) after the planner's fire: the logged fire stamp cannot place it to better than
v x that delay. So the launch is taken where the seen arc, flown
back (eq. 1), passes closest to the start position the map predicts: a point on the true path,
so the corrected map's q0 flies the path the cameras saw.

Then (a) :func:`fit_ball` combines per-shot fits of ball entries over the tracks that hold a
bounce, and (b) :func:`turtle_kick.model.map.correction.correct` fits the map's residual.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from datetime import datetime, timezone
import json

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar
from turtle_kick.files.shot_log import ShotRecord
from turtle_kick.model.air import forces as air
from turtle_kick.model.ball import Ball
from turtle_kick.model.estimation.flight import estimate_flight, EstimationError
from turtle_kick.model.map.correction import (
    Correction,
    correction_fingerprint,
    rms,
    velocity_errors,
)
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.map.static_map import INPUTS, StaticMap

#: Ball entries fitted with --fit ball: the restitution from tracks with a bounce, and in air the
#: drag below the crisis (the speeds of a kick, 6-12 m/s, are mostly below its 11.7 m/s) and the
#: lift's scale C_L,max (no two balls fly alike; the bounce shows the spin that the lift needs).
BALL_ENTRIES = ('restitution', 'drag_coefficient_subcritical', 'lift_coefficient_max')
#: Entries only a ball in air has.
AIR_ENTRIES = {'drag_coefficient_subcritical', 'lift_coefficient_max'}
#: Entries no track of an unknown launch spin can determine, and why.
NOT_IDENTIFIABLE = {
    'alpha': 'alpha and the launch spin only show together, in the velocity after the first '
             'bounce (eq. 12; later grip bounces keep it): without a measured spin a track '
             'cannot tell them apart (holding the spin at the planned one biased alpha by '
             '0.6 % on the truth robot, its CI excluding the true value)'}
CORRECTION_FORMAT = 'turtle_kick.map_correction'
#: Farthest the seen arc, flown back, may pass from the start position the map predicts [m].
MAX_LAUNCH_DISTANCE = 0.15
#: Largest residual rms of a flight estimate taken, in observation noises: a worse fit (a local
#: optimum of the air model's fit, a second ball) gives a state metres per second off.
MAX_RESIDUAL_NOISE = 2.0
#: rad/s: the standard deviation of the map's predicted spin as the flight estimate's prior (as
#: the online learning's); without it a few fits in air end at a spin of the bound, 150 rad/s.
SPIN_SD = 10.0


@dataclass(frozen=True)
class MeasuredShot:
    """
    One shot's inputs u (5,), its measured q0 (9,) at the launch and the estimate behind it.

    ``measured`` is in the map's frame: base_link before the robot turned by the aim yaw.
    """

    record: ShotRecord
    inputs: np.ndarray
    measured: np.ndarray
    estimate: object
    launch_delay: float      # [s] from the planner's fire to the launch on the seen arc


def flown_back(state, earliest: float, ball: Ball):
    """
    Return the free flight through ``state`` as a function of the time dt in [earliest, 0].

    Airless, the closed form of eq. 1; in air (drag, lift, spin decay of
    :mod:`turtle_kick.model.air.forces`) the flight integrated backwards. No floor: the arc
    before the first observation is a flight.
    """
    q = np.array(state, dtype=float)
    if not ball.in_air:
        def closed_form(dt):
            out = q.copy()
            out[:3] += q[3:6] * dt
            out[2] -= 0.5 * ball.gravity * dt ** 2
            out[5] -= ball.gravity * dt
            return out
        return closed_form
    axis, rate = air.spin_axis_and_rate(*q[6:9])

    def derivative(t, y):
        spin = rate * air.spin_decay(t, ball)
        return [y[3], y[4], y[5], *air.acceleration(y[3], y[4], y[5], axis, spin, ball)]
    flight = solve_ivp(derivative, (0.0, earliest), q[:6], rtol=1e-10, atol=1e-12,
                       dense_output=True)

    def integrated(dt):
        out = q.copy()
        out[:6] = flight.sol(dt)
        out[6:9] = q[6:9] * air.spin_decay(dt, ball)
        return out
    return integrated


def launch_state(state, reference, ball: Ball, earliest: float = -1.0) -> tuple:
    """
    Return the state on the arc through ``state`` closest to ``reference``, and the time to it.

    ``reference`` (3,) is the ball's start position the map predicts; the time from ``state``
    to the returned state is < 0.
    """
    flight = flown_back(state, earliest, ball)

    def distance(dt):
        return float(np.sum((flight(dt)[:3] - reference) ** 2))
    dt = minimize_scalar(distance, bounds=(earliest, 0.0), method='bounded',
                         options={'xatol': 1e-6}).x
    return flight(dt), float(dt)


def _noise(noise, camera) -> dict:
    """Return the estimator's noise keywords: the camera (its own noise) or the noise."""
    return {'noise': noise} if camera is None else {'camera': camera}


def measure(record: ShotRecord, base: StaticMap, ball: Ball, noise: float = 0.015,
            camera=None) -> MeasuredShot:
    """
    Measure the q0 of one shot; EstimationError says why a track cannot give it.

    ``noise`` [m] per coordinate, or a ``camera`` (an
    :class:`~turtle_kick.model.estimation.observations.ObservationModel`) whose noise covariance
    weights each observation.
    """
    times = record.observation_times
    if times.size == 0:
        raise EstimationError('no ball observations in the log')
    predicted = rotate(base.predict(record.inputs), record.aim_yaw)
    estimate = estimate_flight(times, record.observation_positions, ball,
                               spin=predicted[6:9], spin_sd=SPIN_SD, **_noise(noise, camera))
    noise = noise if camera is None else camera.noise
    if estimate.residual_rms > MAX_RESIDUAL_NOISE * noise:
        raise EstimationError(f'the flight estimate leaves {estimate.residual_rms:.3f} m rms on '
                              f'its track, more than {MAX_RESIDUAL_NOISE:g} x the noise: not '
                              'trusted')
    q0, dt = launch_state(estimate.state, predicted[:3], ball, -max(1.0, estimate.time + 0.5))
    miss = float(np.linalg.norm(q0[:3] - predicted[:3]))
    if miss > MAX_LAUNCH_DISTANCE:
        raise EstimationError(f'the seen arc, flown back, passes {miss:.2f} m from where the '
                              'ball starts: the track does not begin on the flight from the '
                              'kicker (it starts after a bounce, or is another ball)')
    return MeasuredShot(record, record.inputs, rotate(q0, -record.aim_yaw), estimate,
                        estimate.time + dt)


def measure_all(records, base: StaticMap, ball: Ball, progress=lambda n: None,
                noise: float = 0.015, camera=None):
    """Measure every record: (measured shots, {log path: why it was skipped})."""
    shots, skipped = [], {}
    for record in records:
        try:
            shots.append(measure(record, base, ball, noise, camera))
        except EstimationError as error:
            skipped[str(record.path)] = str(error)
        except ArithmeticError as error:   # a trial state of the air model's fit overflowed
            skipped[str(record.path)] = f'the flight estimate failed ({error!r})'
        progress(1)
    return shots, skipped


# -- (a) ball entries --------------------------------------------------------------------------
def fittable_entries(ball: Ball) -> tuple[str, ...]:
    """Return the entries of :data:`BALL_ENTRIES` this ball has (drag only in air)."""
    names = {f.name for f in fields(ball)} - (set() if ball.in_air else AIR_ENTRIES)
    return tuple(name for name in BALL_ENTRIES if name in names)


def fit_ball(shots, ball: Ball, entries=None, progress=lambda n: None, noise: float = 0.015,
             camera=None) -> dict:
    """
    Fit ball entries on every track with a bounce, combining the shots by inverse variance.

    Returns {entry: {'value', 'std', 'ci95': [lo, hi], 'shots', 'spread'}}; ``spread`` is the
    standard deviation of the per-shot values (compare with ``std`` x sqrt(shots)). The launch
    spin is fitted with them (:data:`NOT_IDENTIFIABLE`).
    """
    entries = tuple(entries or fittable_entries(ball))
    values: dict[str, list] = {name: [] for name in entries}
    for shot in shots:
        progress(1)
        if not shot.estimate.bounces:
            continue
        record = shot.record
        try:
            fitted = estimate_flight(record.observation_times, record.observation_positions,
                                     ball, fit_ball=entries, spin=shot.estimate.state[6:9],
                                     spin_sd=SPIN_SD, **_noise(noise, camera))
        except (EstimationError, ArithmeticError):
            continue
        for name, (value, std) in fitted.parameters.items():
            if np.isfinite(std) and std > 0:
                values[name].append((value, std))
    result = {}
    for name, pairs in values.items():
        if not pairs:
            continue
        value, std = np.array(pairs).T
        weights = 1.0 / std ** 2
        mean = float(np.sum(weights * value) / np.sum(weights))
        sigma = float(np.sqrt(1.0 / np.sum(weights)))
        result[name] = {'value': mean, 'std': sigma, 'ci95': [mean - 1.96 * sigma,
                                                              mean + 1.96 * sigma],
                        'shots': len(pairs), 'spread': float(np.std(value))}
    return result


def ball_file_text(source_entries: dict, fitted: dict, provenance: dict) -> str:
    """Return a ball.yaml with the fitted values, their provenance in each ``source``."""
    lines = ['# Ball parameters fitted by `turtle-kick calibrate` from '
             f'{provenance["shots"]} shot log(s) on {provenance["date"]}.',
             f'# Logs: {", ".join(provenance["logs"])}', 'ball:']
    for name, entry in source_entries.items():
        entry = dict(entry)
        if name in fitted:
            fit = fitted[name]
            entry['value'] = round(fit['value'], 6)
            entry['source'] = (f'fitted by turtle-kick calibrate from {fit["shots"]} bounced '
                               f'tracks of {provenance["shots"]} shot logs, {provenance["date"]}, '
                               f'95 % CI [{fit["ci95"][0]:.4f}, {fit["ci95"][1]:.4f}]')
        lines.append(f'  {name}: ' + json.dumps(entry))
    return '\n'.join(lines) + '\n'


# -- (b) the map -------------------------------------------------------------------------------
def corrected_map_dict(base: StaticMap, correction: Correction, provenance: dict) -> dict:
    """Return the corrected map file's content: a map plus its ``correction`` block."""
    residual = correction.residual
    fingerprint = correction_fingerprint(base.fingerprint, residual.coefficients)
    corrected = correction.corrected
    data = type(corrected)(corrected.form, corrected.lower, corrected.upper,
                           corrected.coefficients, fingerprint, base.quality).to_dict()
    data['correction'] = {
        'format': CORRECTION_FORMAT, 'base_fingerprint': base.fingerprint,
        'model': 'q0 = m(u) + R^T [1, s(u)]: ridge on a bias and the scaled inputs',
        'terms': ['1', *(f's_{name}' for name in INPUTS)],
        'residual': residual.coefficients.tolist(), 'ridge': residual.ridge,
        'held_out_velocity_rms': {'before': rms(correction.before),
                                  'after': rms(correction.after)},
        **provenance,
    }
    return data


def provenance(records) -> dict:
    return {'logs': [str(record.path) for record in records], 'shots': len(records),
            'date': datetime.now(timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')}


def velocity_table(static_map: StaticMap, corrected: StaticMap | None, shots) -> dict:
    """Per shot: measured and predicted initial velocity before (and after) the correction."""
    inputs = np.array([shot.inputs for shot in shots])
    measured = np.array([shot.measured for shot in shots])
    table = {'measured': measured[:, 3:6], 'before': static_map.predict(inputs)[:, 3:6]}
    table['error_before'] = velocity_errors(static_map.predict(inputs), measured)
    if corrected is not None:
        table['after'] = corrected.predict(inputs)[:, 3:6]
        table['error_after'] = velocity_errors(corrected.predict(inputs), measured)
    return table
