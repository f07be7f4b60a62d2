"""
Learning while playing: each fired shot's observed flight updates the map's online correction.

Pure Python and numpy (no ROS): the ``kick_planner`` node hands a :class:`ShotLearner` what it
fired (:class:`FiredShot`) and the ball observations it saw afterwards; the learner

1. keeps the finite observations within ``window`` seconds after the fire, up to the first
   bounce, at most ``max_points`` of them (a flood is thinned evenly in time, so that one
   estimate stays well under a second), and refuses a track that is too short (points,
   seconds);
2. estimates the ball's state at the track's first point with the flight estimator
   (:func:`turtle_kick.model.estimation.flight.estimate_flight`, the spin with a prior around
   the map's predicted spin, each observation weighted by the camera's noise covariance:
   ``ray_ratio`` times more noise along the viewing ray from ``camera`` than across it) and
   refuses a track that it
   cannot fit or that fits too badly (``max_residual``);
3. turns it back into the robot's frame at the kick (the robot had turned by the aim yaw) and
   flies it back (the ball's own model, air included), pre-bounce, to where the map's q0
   starts: the point of the flight whose horizontal position along the flight matches the
   map's predicted start. Matching positions rather than times leaves the latency between the
   fire command and the kick out: a launch a few ms late is the same path;
4. updates the correction (:class:`~turtle_kick.model.map.online_correction.OnlineCorrection`)
   with (inputs, measured q0, the map's uncorrected q0_map(u)) and the estimate's variance.

Every refusal is a :class:`~turtle_kick.model.map.online_correction.Update` with the reason,
which counts the observations left out by reason (:func:`dropped_text`).
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
from turtle_kick.model.air.forces import acceleration, spin_axis_and_rate
from turtle_kick.model.ball import Ball
from turtle_kick.model.estimation.flight import estimate_flight, EstimationError
from turtle_kick.model.estimation.observations import ObservationModel
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.map.online_correction import OnlineCorrection, Update
from turtle_kick.model.map.static_map import StaticMap


#: m above the ball radius at which a falling ball counts as at the floor (a bounce is near).
FLOOR_MARGIN = 0.1
#: Reasons a refusal names one by one (the most frequent); the rest are summed.
MAX_REASONS = 4


@dataclass(frozen=True)
class LearnSettings:
    """Which tracks are good enough to learn from."""

    window: float = 1.2            # s after the fire
    min_points: int = 15
    min_span: float = 0.25         # s between the first and the last kept observation
    #: Most observations one estimate fits: a flood (a 10 kHz bridge, a replayed bag) is
    #: thinned evenly in time to this many. Measured, air, 2 shared cores: a first arc of
    #: 11700 points took 3.9 s, of 14200 with 30 % outliers 11.7 s; thinned to 200, 0.1-0.2 s
    #: and 0.3-0.8 s. A 50 Hz camera's first arc is ~35 points, a 1 kHz one's ~700.
    max_points: int = 200
    max_residual: float = 0.05     # m: RMS of the fit above this is too noisy to learn from
    noise: float = 0.015           # m: the observations' noise, RMS per coordinate
    #: Their noise along the viewing ray over the noise across it (1: isotropic), and where the
    #: camera is (base_link at the fire); kicker_sim's camera by default.
    ray_ratio: float = 2.0
    camera: tuple[float, float, float] = (0.0, 0.0, 0.75)
    #: rad/s: the spin is fitted around the map's predicted one with this prior; without it a
    #: track in air may trade a wrong spin (lift) for a wrong launch angle.
    spin_sd: float = 10.0
    #: Learn from the first arc only: the first bounce (on turf, a grip-slip one) adds the
    #: bounce model's errors, and fits across it fail more often.
    first_arc: bool = True


@dataclass(frozen=True)
class FiredShot:
    """
    What was fired: the five map inputs and when, on the observations' clock.

    ``inputs``: duty cycle, lever angle measured at the fire, ball offset x, y, capacitor
    voltage; ``aim_yaw``: the turn the robot made before the kick (observations are in the
    frame before the turn).
    """

    inputs: tuple[float, float, float, float, float]
    time: float
    aim_yaw: float = 0.0


@dataclass(frozen=True)
class Measurement:
    """What one shot says: inputs (5,), measured q0 (9,), the map's q0_map(u), variance (9,)."""

    inputs: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    variance: np.ndarray


def dropped_text(dropped: dict) -> str:
    """Return ``dropped`` (reason -> count) as one clause, the most frequent first ('' if none)."""
    counts = [(reason, n) for reason, n in Counter(dropped).most_common() if n > 0]
    rest = sum(n for _, n in counts[MAX_REASONS:])
    return ', '.join([f'{n} {reason}' for reason, n in counts[:MAX_REASONS]]
                     + ([f'{rest} for other reasons'] if rest else []))


def start_state(state, reference, ball: Ball, steps: int = 8) -> np.ndarray:
    """
    Return ``state`` (9,) flown along its first arc to the ``reference`` q0 (9,).

    The flight ends where its horizontal position along the flight matches the reference's;
    usually a few tens of ms before the state (backwards in time). It flies the ball's own
    model: eq. (1) without air; with air, RK4 on gravity, drag and Magnus lift
    (:func:`turtle_kick.model.air.forces.acceleration`; the spin is held over so short a time).
    """
    state = np.asarray(state, dtype=float)
    reference = np.asarray(reference, dtype=float)
    out = state.copy()
    for _ in range(3 if ball.in_air else 1):              # re-aim tau on the flown velocity
        velocity = out[3:5]
        tau = -float((out[0:2] - reference[0:2]) @ velocity) / float(velocity @ velocity)
        out = _fly(out, tau, ball, steps)
    return out


def _fly(state, tau: float, ball: Ball, steps: int) -> np.ndarray:
    """Return ``state`` (9,) after ``tau`` (either sign) of free flight, no bounce."""
    out = state.copy()
    if not ball.in_air:
        g = ball.gravity
        out[0:3] = state[0:3] + state[3:6] * tau - [0.0, 0.0, 0.5 * g * tau ** 2]
        out[5] = state[5] - g * tau
        return out
    axis, rate = spin_axis_and_rate(*state[6:9])

    def derivative(y):
        return np.concatenate([y[3:6], acceleration(*y[3:6], axis, rate, ball)])

    y, h = state[0:6].copy(), tau / steps
    for _ in range(steps):
        k1 = derivative(y)
        k2 = derivative(y + 0.5 * h * k1)
        k3 = derivative(y + 0.5 * h * k2)
        k4 = derivative(y + h * k3)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    out[0:6] = y
    return out


class ShotLearner:
    """A fired shot + its observations -> an update of the online correction."""

    def __init__(self, static_map: StaticMap, ball: Ball, correction: OnlineCorrection,
                 settings: LearnSettings = LearnSettings()):
        self.static_map, self.ball = static_map, ball
        self.correction, self.settings = correction, settings

    def track(self, shot: FiredShot, times, positions, dropped: Counter | None = None):
        """
        Return the observations to fit (times (M,), positions (M, 3)), sorted by time.

        The finite ones inside the window, up to the first bounce, at most ``max_points``
        (thinned evenly in time). Those left out are counted by reason into ``dropped``.
        """
        s, dropped = self.settings, Counter() if dropped is None else dropped
        times = np.asarray(times, dtype=float).reshape(-1)
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        finite = np.isfinite(times) & np.all(np.isfinite(positions), axis=1)
        keep = finite & (times >= shot.time) & (times <= shot.time + s.window)
        dropped['non-finite'] += int(np.count_nonzero(~finite))
        dropped['outside the window'] += int(np.count_nonzero(finite & ~keep))
        order = np.argsort(times[keep], kind='stable')
        times, positions = times[keep][order], positions[keep][order]
        if s.first_arc and times.size:
            # Up to the first bounce: past the apex, the first point near the floor.
            low = positions[:, 2] < self.ball.radius + FLOOR_MARGIN
            after_apex = np.arange(times.size) > np.argmax(positions[:, 2])
            ends = np.flatnonzero(low & after_apex)
            if ends.size:
                dropped['after the first bounce'] += times.size - int(ends[0])
                times, positions = times[:ends[0]], positions[:ends[0]]
        if times.size > s.max_points:
            grid = np.linspace(times[0], times[-1], s.max_points)
            pick = np.unique(np.searchsorted(times, grid))
            dropped[f'over max_points {s.max_points}'] += times.size - pick.size
            times, positions = times[pick], positions[pick]
        return times, positions

    def learn(self, shot: FiredShot, times, positions) -> Update:
        """Estimate the shot's q0 from its observations and update the correction with it."""
        return self.update(self.measure(shot, times, positions))

    def measure(self, shot: FiredShot, times, positions,
                dropped: dict | None = None) -> Measurement | Update:
        """
        Return what the shot's observations say of its q0, or why they say nothing.

        ``dropped`` counts, by reason, the shot's observations left out before (e.g. by the
        node: another frame); a refusal names them with those the track leaves out. Leaves the
        correction alone, so that it can run in a worker process (:meth:`update` then applies it
        where the correction is used).
        """
        s = self.settings
        inputs = np.asarray(shot.inputs, dtype=float)
        if inputs.shape != (5,) or not np.all(np.isfinite(inputs)):
            return Update(False, 'the fired inputs are not 5 finite numbers: shot not used')
        dropped = Counter(dropped or {})
        times, positions = self.track(shot, times, positions, dropped)

        def refuse(reason: str) -> Update:
            text = dropped_text(dropped)
            return Update(False, f'{reason}{"; dropped " + text if text else ""}: shot not used')
        span = float(times[-1] - times[0]) if times.size else 0.0
        if times.size < s.min_points or span < s.min_span:
            return refuse(f'track too short: {times.size} points over {span:.2f} s '
                          f'(need {s.min_points} over {s.min_span:g} s)')
        predicted = self.static_map.predict(inputs)
        spin = rotate(predicted, shot.aim_yaw)[6:9]
        try:
            camera = ObservationModel(noise=s.noise, ray_ratio=s.ray_ratio, camera=s.camera)
            estimate = estimate_flight(times, positions, self.ball, camera=camera, spin=spin,
                                       spin_sd=s.spin_sd)
        except (EstimationError, ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
            # ArithmeticError: e.g. an overflow where the fit tried an absurd state in air
            return refuse(f'no flight estimate: {error or type(error).__name__}')
        if not (estimate.residual_rms <= s.max_residual):
            dropped['outliers of the estimate'] += len(estimate.outliers)
            return refuse(f'track too noisy: fit residual {100 * estimate.residual_rms:.1f} cm '
                          f'RMS (limit {100 * s.max_residual:g} cm)')
        measured = start_state(rotate(estimate.state, -shot.aim_yaw), predicted, estimate.ball)
        return Measurement(inputs, measured, predicted, np.diag(estimate.covariance).copy())

    def update(self, measurement: Measurement | Update) -> Update:
        """Apply a :meth:`measure` result to the correction (a refusal passes through)."""
        if isinstance(measurement, Update):
            return measurement
        m = measurement
        return self.correction.update(m.inputs[:2], m.measured, m.predicted, m.variance)
