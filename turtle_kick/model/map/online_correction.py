"""
Online correction of the static map from observed shots: recursive least squares with forgetting.

The static map (eq. 24-26) is built from the model; the real robot drifts away from it (the
paper, section V-B, blames its biases on the lever controller and the capacitor voltage). After
each shot the measured initial state q0 (from the ball's observed flight) is compared with the
map's prediction q0_map(u), and the residual r = q0 - q0_map(u) of each corrected component c is
fitted by a linear model in the map's scaled inputs s = scale(u) (duty cycle, lever angle in
[-1, 1] over the box U)::

    r_c ~ theta_c . phi(u),  phi(u) = [1, s_duty, s_lever]

by recursive least squares with a forgetting factor lambda, weighted by the measurement's
variance: theta_n minimises ``sum_i lambda^(n-i) w_i (r_i - theta . phi_i)^2 + lambda^n
(theta - theta_0)^T P_0^-1 (theta - theta_0)`` (the test checks this against the batch solution).
Because phi is the map's own degree-0 and degree-1 monomials in (duty cycle, lever angle), the
corrected map q0_map(u) + correction(u) is again a polynomial of eq. (25): the planner adds
:meth:`OnlineCorrection.coefficients` to the reduced map's coefficients and inverts it as before.

Forgetting: the memory is 1 / (1 - lambda) shots (10 at the default lambda = 0.9). A step in
the bias alone is followed like an exponentially weighted average: after n shots a share
lambda^n of it is still missing, 90 % is learned after ``ceil(ln 0.1 / ln lambda)`` shots
(:func:`shots_to_follow`: 22 at lambda = 0.9). With the three features excited by shots at
random inputs the slopes pick up part of the step for a while: 90 % of it (RMS over the box) is
learned within 1.5 times that number (the test), and not within a quarter of it.

Guards (each leaves a reason in :attr:`OnlineCorrection.reason`):

* non-finite inputs, measurement or variance: the shot is not used;
* an outlier: a residual more than ``gate`` standard deviations from the correction's prediction
  (its own uncertainty plus the measurement's) is not used;
* bounds: an update after which the correction would exceed its bound (15 cm, 1.5 m/s: at the
  shot's inputs, and once established, after 3 shots, at every corner of the box), or, once
  established, move by more than 5 cm or 0.5 m/s in one shot at a corner, is not applied;
* divergence: an update after which the covariance would exceed ``max_covariance`` times the
  prior's (no excitation under forgetting: wind-up) is not applied;
* ``max_rejections`` refused shots in a row mean the world changed or the correction diverged:
  it is reset (a reason in the status) and learns again from the shot that was refused;
* a correction that predicts worse than the map alone is not applied: before each update, the
  shot is predicted with and without the correction (out of sample); while the correction's
  errors over the last ``window`` shots are larger, :meth:`correction` returns zero.
"""
from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass, field
import json
import math
from pathlib import Path

import numpy as np
from turtle_kick.model.map.static_map import OUTPUTS, scale

FORMAT = 'turtle_kick.online_correction'
VERSION = 1
FEATURES = ('bias', 'duty_cycle', 'lever_angle')
#: The components corrected by default: the velocity of q0. Its start position is where the
#: measured flight is compared with the map (turtle_kick.learning), and the spin is left to the
#: map: a track without a bounce barely shows it.
DEFAULT_COMPONENTS = ('vx', 'vy', 'vz')
#: Per component kind: prior standard deviation of each coefficient, measurement noise floor
#: (the map's own fit error and the shot-to-shot spread), bound on the correction, largest
#: change of the correction in one shot.
_POSITION = {'prior': 0.05, 'floor': 0.003, 'bound': 0.15, 'jump': 0.05}      # m
_VELOCITY = {'prior': 0.5, 'floor': 0.02, 'bound': 1.5, 'jump': 0.5}          # m/s
#: Shots after which a correction counts as established: from then on it may not jump.
ESTABLISHED = 3
_SPIN = {'prior': 20.0, 'floor': 2.0, 'bound': 60.0, 'jump': 20.0}            # rad/s


def _kind(component: str) -> dict:
    return _POSITION if component in 'xyz' else _VELOCITY if component.startswith('v') else _SPIN


class CorrectionError(ValueError):
    """A correction file that is malformed, of another version, or for another map."""


def shots_to_follow(forgetting: float, share: float = 0.9) -> int:
    """Shots after which ``share`` of a step change is learned: ceil(ln(1 - share) / ln lambda)."""
    return math.ceil(math.log(1.0 - share) / math.log(forgetting))


@dataclass(frozen=True)
class CorrectionSettings:
    """Forgetting, the corrected components and the guards' thresholds."""

    forgetting: float = 0.9
    components: tuple[str, ...] = DEFAULT_COMPONENTS
    gate: float = 6.0                  # standard deviations
    max_rejections: int = 3            # outliers in a row before a reset
    max_covariance: float = 100.0      # times the prior's trace
    window: int = 10                   # shots of the predicts-better check

    def __post_init__(self):
        if not 0.0 < self.forgetting <= 1.0:
            raise ValueError('the forgetting factor must be in (0, 1]')
        unknown = set(self.components) - set(OUTPUTS)
        if unknown or not self.components:
            raise ValueError(f'components must be some of {OUTPUTS}, not {sorted(unknown)}')


@dataclass(frozen=True)
class Update:
    """What one shot did to the correction: ``applied`` or not, and why."""

    applied: bool
    reason: str
    reset: bool = False


@dataclass
class _State:
    theta: np.ndarray                  # (C, F)
    covariance: np.ndarray             # (C, F, F)
    shots: int = 0
    rejected: int = 0
    in_a_row: int = 0
    resets: int = 0
    errors: deque = field(default_factory=deque)  # (with correction, without), out of sample


class OnlineCorrection:
    """RLS with forgetting of q0 - q0_map(u) on [1, s_duty, s_lever], with guards."""

    def __init__(self, lower, upper, settings: CorrectionSettings = CorrectionSettings(),
                 fingerprint: str = ''):
        """``lower``, ``upper``: the (duty cycle, lever angle) box of the map (its scaling)."""
        self.lower = np.asarray(lower, dtype=float)[:2]
        self.upper = np.asarray(upper, dtype=float)[:2]
        self.settings, self.fingerprint = settings, fingerprint
        self.index = np.array([OUTPUTS.index(c) for c in settings.components])
        kinds = [_kind(c) for c in settings.components]
        self._prior = np.array([k['prior'] for k in kinds]) ** 2
        self._floor = np.array([k['floor'] for k in kinds]) ** 2
        self._bound = np.array([k['bound'] for k in kinds])
        self._jump = np.array([k['jump'] for k in kinds])
        corners = np.array([[a, b] for a in (self.lower[0], self.upper[0])
                            for b in (self.lower[1], self.upper[1])])
        self._corners = self.features(corners)                      # (4, F)
        self.reason = 'no shot yet'
        self._reset_state()

    # -- the model -----------------------------------------------------------------------------
    def features(self, u) -> np.ndarray:
        """phi(u) = [1, s_duty, s_lever] (..., 3) for inputs (..., >=2) (duty, lever, ...)."""
        s = scale(np.asarray(u, dtype=float)[..., :2], self.lower, self.upper)
        return np.concatenate([np.ones(s.shape[:-1] + (1,)), s], axis=-1)

    @property
    def active(self) -> bool:
        """Whether the planner uses the correction: it predicted the recent shots better."""
        errors = self._state.errors
        if not errors:
            return True
        with_it, without = np.sum(np.array(errors), axis=0)
        return bool(with_it <= without)

    def raw_correction(self, u) -> np.ndarray:
        """Return the learned correction (..., 9) at inputs (..., >=2), active or not."""
        phi = self.features(u)
        out = np.zeros(phi.shape[:-1] + (len(OUTPUTS),))
        out[..., self.index] = phi @ self._state.theta.T
        return out

    def correction(self, u) -> np.ndarray:
        """Return what the planner adds to the map (..., 9): zero while not active."""
        out = self.raw_correction(u)
        return out if self.active else np.zeros_like(out)

    def coefficients(self) -> np.ndarray:
        """
        Return what the planner adds to the reduced map, per monomial: (3, 9).

        Rows: the monomials 1, s_duty, s_lever; zero if not active.
        """
        out = np.zeros((len(FEATURES), len(OUTPUTS)))
        if self.active:
            out[:, self.index] = self._state.theta.T
        return out

    @property
    def shots(self) -> int:
        return self._state.shots

    # -- learning ------------------------------------------------------------------------------
    def update(self, u, measured, predicted, variance=None) -> Update:
        """
        Learn from one shot.

        ``u`` (>=2,): duty cycle, lever angle, ...; ``measured``: q0 (9,) from the observed
        flight; ``predicted``: the map's uncorrected q0_map(u) (9,); ``variance`` (9,): the
        measurement's (None: the noise floor only).
        """
        u = np.asarray(u, dtype=float).ravel()
        measured = np.asarray(measured, dtype=float).ravel()
        predicted = np.asarray(predicted, dtype=float).ravel()
        variance = (np.zeros(len(OUTPUTS)) if variance is None
                    else np.asarray(variance, dtype=float).ravel())
        sizes = (measured.size, predicted.size, variance.size)
        if u.size < 2 or sizes != (len(OUTPUTS),) * 3:
            return self._reject('a shot has inputs (2) and states of 9 components', outlier=False)
        used = (u[:2], measured[self.index], predicted[self.index], variance[self.index])
        if not all(np.all(np.isfinite(a)) for a in used):
            return self._reject('non-finite inputs, measurement or variance: shot not used',
                                outlier=False)
        if np.any(variance < 0):
            return self._reject('negative measurement variance: shot not used', outlier=False)
        refused = self._learn(u[:2], (measured - predicted)[self.index],
                              variance[self.index] + self._floor)
        if refused is None:
            return Update(True, self.reason)
        if self._state.in_a_row + 1 < self.settings.max_rejections:
            return self._reject(refused, outlier=True)
        reset = self.reset(f'{self._state.in_a_row + 1} shots in a row refused, the last: '
                           f'{refused}')
        refused = self._learn(u[:2], (measured - predicted)[self.index],
                              variance[self.index] + self._floor)
        if refused is not None:
            self._reject(refused, outlier=True)
        self.reason = f'{reset.reason}; then {self.reason}'
        return Update(refused is None, self.reason, reset=True)

    def _learn(self, u, residual, noise) -> str | None:
        """Apply one shot's residual (C,) if it passes the guards; else return why not."""
        state = self._state
        phi = self.features(u)
        expected = state.theta @ phi
        spread = np.einsum('f,cfg,g->c', phi, state.covariance, phi) + noise
        distance = np.abs(residual - expected) / np.sqrt(spread)
        names = self.settings.components
        if state.shots and np.max(distance) > self.settings.gate:
            return (f'outlier: {names[int(np.argmax(distance))]} is {np.max(distance):.1f} '
                    'sigma from the corrected prediction: shot not used')
        theta, covariance = self._rls(state.theta, state.covariance, phi, residual, noise)
        before, after = self._corners @ state.theta.T, self._corners @ theta.T
        # A few shots cannot pin three coefficients: until established, bound it where shot.
        bounded = after if state.shots >= ESTABLISHED else (theta @ phi)[None, :]
        if np.any(np.abs(bounded) > self._bound):
            worst = int(np.argmax(np.max(np.abs(bounded), axis=0) / self._bound))
            return (f'the correction of {names[worst]} would exceed its bound '
                    f'{self._bound[worst]:g}: not applied')
        if state.shots >= ESTABLISHED and np.any(np.abs(after - before) > self._jump):
            worst = int(np.argmax(np.max(np.abs(after - before), axis=0) / self._jump))
            return (f'the correction of {names[worst]} would jump by more than '
                    f'{self._jump[worst]:g} in one shot: not applied')
        growth = np.trace(covariance, axis1=1, axis2=2) / (len(FEATURES) * self._prior)
        if np.any(growth > self.settings.max_covariance):
            return (f'covariance blow-up ({np.max(growth):.0f} x the prior): too little '
                    'variety in the recent shots')
        weight = 1.0 / noise
        state.errors.append((float(np.sum(weight * (residual - expected) ** 2)),
                             float(np.sum(weight * residual ** 2))))
        while len(state.errors) > self.settings.window:
            state.errors.popleft()
        state.theta, state.covariance = theta, covariance
        state.shots += 1
        state.in_a_row = 0
        self.reason = (f'learned from shot {state.shots}' if self.active else
                       f'learned from shot {state.shots}; not applied: it predicted the last '
                       f'{len(state.errors)} shots worse than the map alone')
        return None

    def _rls(self, theta, covariance, phi, residual, noise):
        """One weighted RLS step with forgetting, per component (shared features)."""
        lam = self.settings.forgetting
        p_phi = covariance @ phi                                     # (C, F)
        gain = p_phi / (lam * noise + p_phi @ phi)[:, None]
        theta = theta + gain * (residual - theta @ phi)[:, None]
        covariance = (covariance - gain[:, :, None] * p_phi[:, None, :]) / lam
        return theta, 0.5 * (covariance + np.swapaxes(covariance, 1, 2))

    def _reject(self, reason: str, outlier: bool) -> Update:
        self._state.rejected += 1
        if outlier:
            self._state.in_a_row += 1
        self.reason = reason
        return Update(False, reason)

    def reset(self, reason: str) -> Update:
        """Forget everything learned (back to the prior), saying why."""
        resets = self._state.resets + 1 if hasattr(self, '_state') else 0
        self._reset_state()
        self._state.resets = resets
        self.reason = f'reset: {reason}'
        return Update(False, self.reason, reset=True)

    def _reset_state(self) -> None:
        n, f = len(self.index), len(FEATURES)
        self._state = _State(np.zeros((n, f)), self._prior[:, None, None] * np.eye(f),
                             errors=deque())

    # -- state ---------------------------------------------------------------------------------
    def summary(self) -> dict:
        """Return the state in short for a status: estimates, their sigmas, counts."""
        state = self._state
        sigma = np.sqrt(np.maximum(np.diagonal(state.covariance, axis1=1, axis2=2), 0.0))
        return {'shots': state.shots, 'rejected': state.rejected, 'resets': state.resets,
                'active': self.active, 'forgetting': self.settings.forgetting,
                'reason': self.reason,
                'estimates': {c: dict(zip(FEATURES, np.round(row, 6).tolist()))
                              for c, row in zip(self.settings.components, state.theta)},
                'sigma': {c: dict(zip(FEATURES, np.round(row, 6).tolist()))
                          for c, row in zip(self.settings.components, sigma)}}

    def to_dict(self) -> dict:
        state = self._state
        return {'format': FORMAT, 'version': VERSION, 'fingerprint': self.fingerprint,
                'features': list(FEATURES), 'lower': self.lower.tolist(),
                'upper': self.upper.tolist(),
                'settings': {**asdict(self.settings),
                             'components': list(self.settings.components)},
                'theta': state.theta.tolist(), 'covariance': state.covariance.tolist(),
                'shots': state.shots, 'rejected': state.rejected, 'resets': state.resets,
                'in_a_row': state.in_a_row, 'errors': [list(e) for e in state.errors],
                'reason': self.reason}

    @classmethod
    def from_dict(cls, data: dict, fingerprint: str | None = None) -> 'OnlineCorrection':
        """Rebuild a saved correction; ``fingerprint``: the map it must belong to."""
        if not isinstance(data, dict) or data.get('format') != FORMAT:
            raise CorrectionError('not a turtle_kick online correction')
        if data.get('version') != VERSION:
            raise CorrectionError(f'online correction version {data.get("version")}, this '
                                  f'turtle_kick reads version {VERSION}')
        if fingerprint is not None and data.get('fingerprint') != fingerprint:
            raise CorrectionError(f'the correction was learned on map {data.get("fingerprint")}, '
                                  f'not on {fingerprint}')
        try:
            raw = dict(data['settings'])
            raw['components'] = tuple(raw['components'])
            settings = CorrectionSettings(**raw)
            result = cls(data['lower'], data['upper'], settings, str(data['fingerprint']))
            theta = np.array(data['theta'], dtype=float)
            covariance = np.array(data['covariance'], dtype=float)
            errors = deque(tuple(float(v) for v in e) for e in data['errors'])
            counts = [int(data[k]) for k in ('shots', 'rejected', 'resets', 'in_a_row')]
        except (KeyError, TypeError, ValueError) as error:
            raise CorrectionError(f'malformed online correction ({error})') from None
        n, f = len(settings.components), len(FEATURES)
        if theta.shape != (n, f) or covariance.shape != (n, f, f):
            raise CorrectionError('malformed online correction (shapes)')
        if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(covariance))):
            raise CorrectionError('malformed online correction (non-finite values)')
        result._state = _State(theta, covariance, errors=errors, **dict(zip(
            ('shots', 'rejected', 'resets', 'in_a_row'), counts)))
        result.reason = f'loaded: {counts[0]} shots learned'
        return result

    def save(self, path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def load(cls, path, fingerprint: str | None = None) -> 'OnlineCorrection':
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, ValueError) as error:
            raise CorrectionError(f'{path}: cannot read the online correction: {error}') from None
        try:
            return cls.from_dict(data, fingerprint)
        except CorrectionError as error:
            raise CorrectionError(f'{path}: {error}') from None
