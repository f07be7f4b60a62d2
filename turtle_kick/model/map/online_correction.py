"""
Online correction of the static map from observed shots: a Kalman filter on the correction.

The static map (eq. 24-26) is built from the model; the real robot differs from it and drifts
(the paper, section V-B, blames its biases on the lever controller and the capacitor voltage).
After each shot the measured initial state q0 (from the ball's observed flight) is compared with
the map's prediction q0_map(u). The residual r = q0 - q0_map(u) of each corrected component c is
modelled as linear in the map's scaled inputs s = scale(u) (duty cycle, lever angle in [-1, 1]
over the box U)::

    r_c = theta_c . phi(u) + v,   phi(u) = [1, s_duty, s_lever],   v ~ N(0, R)

and theta_c is estimated by a Kalman filter (RLS with an informative prior, which is the same):

* prior: theta_c ~ N(0, (sigma_c^2 / 3) I), sigma_c the map's own held-out fit error of the
  component (``StaticMap.quality``): before any shot the map is as good as its fit says, so the
  first noisy shots barely move it;
* measurement: R = the flight estimate's variance of the component (its reported covariance)
  + the map's fit error squared (what a linear correction cannot capture) + a small floor;
* process noise: before each shot theta_c += w, w ~ N(0, (q_c^2 / 3) I), q_c the ``drift``
  per shot (parameter, m/s for velocities): the correction at any input changes by up to q_c
  per shot, so old shots fade as the world drifts (no fixed forgetting factor);
* change: when two shots in a row disagree with the filter beyond the ``change_alpha``
  quantile (a component's innovation over its standard deviation beyond the normal quantile,
  two-sided, of change_alpha / C; 2.9 sigma at 0.01 for three components; an outlier counts as
  a disagreement: a false change once in ~10^4 shots) and agree with each other (the second
  within ``gate`` of what the first says with the widened prior; else it is an outlier), the
  world stepped (a worn coil, another ball): the covariance before the first of them is widened
  by the ``change`` prior (0.5 m/s per component) and both are applied.

The correction is *applied* only where it is significant against its own uncertainty: per
component, theta_c^T P_c^-1 theta_c above the chi^2 (3 degrees) quantile of ``significance``;
an insignificant component adds nothing (the map alone). Because phi is the map's own degree-0
and degree-1 monomials, the corrected map q0_map(u) + correction(u) is again a polynomial of
eq. (25): the planner adds :meth:`OnlineCorrection.coefficients` to the reduced map.
:meth:`OnlineCorrection.expected_miss` gives the expected miss with and without it.

Guards (each leaves a reason in :attr:`OnlineCorrection.reason`):

* non-finite inputs, measurement or variance: the shot is not used;
* an outlier: a residual more than ``gate`` standard deviations from the correction's prediction
  (its own uncertainty plus the measurement's) is not used, unless the shot before disagreed
  too (a change, above);
* bounds: an update after which the correction would exceed its bound (15 cm, 2.5 m/s: at the
  shot's inputs, and once established, 3 shots after a reset or a change, at every corner of the
  box), or, once established, move by more than 5 cm or 0.5 m/s in one shot at a corner, is not
  applied;
* divergence: an update after which the covariance would exceed ``max_covariance`` times the
  change prior's is not applied;
* ``max_rejections`` refused shots in a row mean the world changed or the correction diverged:
  it is reset to the change prior (a reason in the status) and learns again from the last shot;
* a correction that predicts worse than the map alone is not applied: before each update, the
  shot is predicted with and without the correction (out of sample); while the correction's
  errors over the last ``window`` shots are larger, :meth:`correction` returns zero.

A saved correction carries a checksum of its content; :meth:`OnlineCorrection.from_dict` refuses
one whose checksum does not match (edited or damaged), and one that fails any guard above.
"""
from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass, field, replace
import hashlib
import json
import math
from pathlib import Path

import numpy as np
from scipy.special import chdtri
from turtle_kick.model.map.static_map import OUTPUTS, scale

FORMAT = 'turtle_kick.online_correction'
VERSION = 2
FEATURES = ('bias', 'duty_cycle', 'lever_angle')
#: The components corrected by default: the velocity of q0. Its start position is where the
#: measured flight is compared with the map (turtle_kick.app.learning), and the spin is left to the
#: map: a track without a bounce barely shows it.
DEFAULT_COMPONENTS = ('vx', 'vy', 'vz')
#: Per component kind: the change prior (standard deviation of the correction after a step of
#: the world), the measurement noise floor, the bound on the correction, its largest change in
#: one shot, and the drift per shot relative to a velocity's (a position drifts with ~0.1 s of
#: velocity, a spin with ~40 rad/s per m/s, as the kinds' priors scale).
_POSITION = {'change': 0.05, 'floor': 0.002, 'bound': 0.15, 'jump': 0.05, 'per_drift': 0.1}
_VELOCITY = {'change': 0.5, 'floor': 0.01, 'bound': 2.5, 'jump': 0.5, 'per_drift': 1.0}
_SPIN = {'change': 20.0, 'floor': 1.0, 'bound': 60.0, 'jump': 20.0, 'per_drift': 40.0}
#: Shots after which a correction counts as established: from then on it may not jump.
ESTABLISHED = 3
#: The prior's smallest standard deviation as a share of the floor (a map that fits its model
#: to 1e-6 m/s still has a positive definite prior).
MIN_PRIOR = 0.1
_COUNTS = ('shots', 'rejected', 'resets', 'changes', 'in_a_row', 'steady')


def _kind(component: str) -> dict:
    return _POSITION if component in 'xyz' else _VELOCITY if component.startswith('v') else _SPIN


class CorrectionError(ValueError):
    """A correction file that is malformed, edited, of another version, or for another map."""


@dataclass(frozen=True)
class CorrectionSettings:
    """The filter's drift, prior and tests, the corrected components and the guards."""

    #: m/s per shot: standard deviation of the velocity correction's random walk per shot.
    drift: float = 0.005
    components: tuple[str, ...] = DEFAULT_COMPONENTS
    #: Per component: the map's held-out fit error (None: the kind's floor).
    prior: tuple[float, ...] | None = None
    significance: float = 0.99         # a component is applied above this chi^2 quantile
    change_alpha: float = 0.01         # two in a row beyond 1 - this quantile: a step (0: off)
    gate: float = 6.0                  # standard deviations
    max_rejections: int = 3            # outliers in a row before a reset
    max_covariance: float = 100.0      # times the change prior's trace
    window: int = 10                   # shots of the predicts-better check

    def __post_init__(self):
        unknown = set(self.components) - set(OUTPUTS)
        if unknown or not self.components or len(set(self.components)) != len(self.components):
            raise ValueError(f'components must be distinct ones of {OUTPUTS}, not '
                             f'{list(self.components)}')
        if not (math.isfinite(self.drift) and 0.0 <= self.drift <= 1.0):
            raise ValueError('the drift must be in [0, 1] m/s per shot')
        if self.prior is not None and (len(self.prior) != len(self.components) or not all(
                math.isfinite(p) and p >= 0.0 for p in self.prior)):
            raise ValueError('the prior needs one finite, non-negative value per component')
        if not 0.0 < self.significance < 1.0:
            raise ValueError('significance must be in (0, 1)')
        if not 0.0 <= self.change_alpha < 0.5:
            raise ValueError('change_alpha must be in [0, 0.5) (0: no change test)')
        if not (self.gate > 0 and self.max_covariance > 0 and self.max_rejections >= 1
                and self.window >= 1):
            raise ValueError('gate, max_covariance, max_rejections and window must be positive')


def prior_from_map(quality: dict, components=DEFAULT_COMPONENTS) -> tuple[float, ...] | None:
    """Return the map's held-out fit error (rms) per component, or None if it has none."""
    try:
        values = tuple(float(quality[c]['rms']) for c in components)
    except (KeyError, TypeError, ValueError):
        return None
    return values if all(math.isfinite(v) and v >= 0 for v in values) else None


@dataclass(frozen=True)
class Update:
    """What one shot did to the correction: ``applied`` or not, and why."""

    applied: bool
    reason: str
    reset: bool = False


#: How many of the last learned shots' residuals :attr:`OnlineCorrection.misses` keeps (not
#: saved with the correction: after a restart they are gathered again).
MISSES_KEPT = 50


@dataclass
class _State:
    theta: np.ndarray                  # (C, F)
    covariance: np.ndarray             # (C, F, F)
    shots: int = 0
    rejected: int = 0
    resets: int = 0
    changes: int = 0
    in_a_row: int = 0
    steady: int = 0                    # shots since the last reset or change
    errors: deque = field(default_factory=deque)  # (with correction, without), out of sample
    #: The learned shots' residuals from the corrected prediction before each (C,), out of
    #: sample: what the correction does not know (the kick's spread for the shot chooser).
    misses: deque = field(default_factory=lambda: deque(maxlen=MISSES_KEPT))
    #: The last shot, applied or refused as an outlier: (phi, residual, noise, theta and
    #: covariance before it, whether it disagreed beyond the change quantile and is not part of
    #: a change already), for a change's replay.
    last: tuple | None = None


class OnlineCorrection:
    """A Kalman filter of q0 - q0_map(u) on [1, s_duty, s_lever], with guards."""

    def __init__(self, lower, upper, settings: CorrectionSettings = CorrectionSettings(),
                 fingerprint: str = ''):
        """``lower``, ``upper``: the (duty cycle, lever angle) box of the map (its scaling)."""
        self.lower, self.upper = _box(lower), _box(upper)
        self.settings, self.fingerprint = settings, fingerprint
        self.index = np.array([OUTPUTS.index(c) for c in settings.components])
        kinds = [_kind(c) for c in settings.components]
        floor = np.array([k['floor'] for k in kinds])
        fit = np.zeros(len(kinds)) if settings.prior is None else np.array(settings.prior)
        f = len(FEATURES)
        prior = floor if settings.prior is None else np.maximum(fit, MIN_PRIOR * floor)
        self._prior = prior ** 2 / f                                       # per coefficient
        self._change = np.array([k['change'] for k in kinds]) ** 2 / f
        self._drift = (settings.drift * np.array([k['per_drift'] for k in kinds])) ** 2 / f
        self._noise = floor ** 2 + fit ** 2
        self._bound = np.array([k['bound'] for k in kinds])
        self._jump = np.array([k['jump'] for k in kinds])
        self._significant = chdtri(f, 1.0 - settings.significance)
        self._disagree = math.sqrt(chdtri(1, settings.change_alpha / len(kinds)))
        corners = np.array([[a, b] for a in (self.lower[0], self.upper[0])
                            for b in (self.lower[1], self.upper[1])])
        self._corners = self.features(corners)                      # (4, F)
        self.reason = 'no shot yet'
        self._state = self._fresh(self._prior)

    @classmethod
    def for_map(cls, static_map, settings: CorrectionSettings = CorrectionSettings()):
        """Return a fresh correction of ``static_map`` with its held-out fit error as prior."""
        prior = settings.prior or prior_from_map(static_map.quality, settings.components)
        return cls(static_map.lower, static_map.upper, replace(settings, prior=prior),
                   static_map.fingerprint)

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

    @property
    def significant(self) -> np.ndarray:
        """Per component (C,): whether its correction differs from zero beyond its uncertainty."""
        theta, covariance = self._state.theta, self._state.covariance
        statistic = np.einsum('cf,cf->c', theta, np.linalg.solve(covariance, theta[..., None])[
            ..., 0])
        return statistic > self._significant

    def _applied(self) -> np.ndarray:
        """Return the mask (C,) of the components the planner gets."""
        return self.significant & self.active

    def raw_correction(self, u) -> np.ndarray:
        """Return the learned correction (..., 9) at inputs (..., >=2), applied or not."""
        phi = self.features(u)
        out = np.zeros(phi.shape[:-1] + (len(OUTPUTS),))
        out[..., self.index] = phi @ self._state.theta.T
        return out

    def correction(self, u) -> np.ndarray:
        """Return what the planner adds to the map (..., 9): only the applied components."""
        phi = self.features(u)
        out = np.zeros(phi.shape[:-1] + (len(OUTPUTS),))
        out[..., self.index] = phi @ (self._state.theta * self._applied()[:, None]).T
        return out

    def coefficients(self) -> np.ndarray:
        """
        Return what the planner adds to the reduced map, per monomial: (3, 9).

        Rows: the monomials 1, s_duty, s_lever; zero for the components not applied.
        """
        out = np.zeros((len(FEATURES), len(OUTPUTS)))
        out[:, self.index] = (self._state.theta * self._applied()[:, None]).T
        return out

    def expected_miss(self, u, time_of_flight: float) -> tuple[float, float]:
        """
        Return the expected miss [m] at the target with the correction as applied, and without.

        The expected squared error of q0 at inputs ``u`` is, per component, its variance
        phi P phi^T where the correction is applied, and that plus its mean squared where not
        (the truth is N(mean, variance) after the shots seen); a velocity error flies for
        ``time_of_flight`` (a linearisation that leaves out drag and gravity), a position
        error as it is; the spin is left out.
        """
        phi = self.features(u)
        mean = self._state.theta @ phi
        variance = np.einsum('f,cfg,g->c', phi, self._state.covariance, phi)
        lever = np.array([time_of_flight if c.startswith('v') else 0.0 if c.startswith('w')
                          else 1.0 for c in self.settings.components]) ** 2
        without = variance + mean ** 2
        with_it = np.where(self._applied(), variance, without)
        return float(np.sqrt(lever @ with_it)), float(np.sqrt(lever @ without))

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
        shot = (self.features(u[:2]), (measured - predicted)[self.index],
                variance[self.index] + self._noise)
        refused = self._learn(*shot)
        if refused is None:
            return Update(True, self.reason)
        if self._state.in_a_row + 1 < self.settings.max_rejections:
            return self._reject(refused, outlier=True)
        reset = self.reset(f'{self._state.in_a_row + 1} shots in a row refused, the last: '
                           f'{refused}')
        refused = self._learn(*shot)
        if refused is not None:
            self._reject(refused, outlier=True)
        self.reason = f'{reset.reason}; then {self.reason}'
        return Update(refused is None, self.reason, reset=True)

    def _learn(self, phi, residual, noise) -> str | None:
        """Apply one shot (features, residual (C,), noise (C,)) if it passes the guards."""
        state = self._state
        names = self.settings.components
        predicted = _widen(state.covariance, self._drift)
        expected = state.theta @ phi
        spread = np.einsum('f,cfg,g->c', phi, predicted, phi) + noise
        distance = np.abs(residual - expected) / np.sqrt(spread)
        disagrees = float(np.max(distance)) > self._disagree
        change = disagrees and state.last is not None and state.last[5]
        if change:        # two in a row: widen before the last, apply it; does this one agree?
            last_phi, last_residual, last_noise, theta, covariance, _ = state.last
            covariance = _widen(covariance, self._change)
            theta, covariance = self._kalman(theta, covariance, last_phi, last_residual,
                                             last_noise)
            covariance = _widen(covariance, self._drift)
            spread = np.einsum('f,cfg,g->c', phi, covariance, phi) + noise
            change = np.max(np.abs(residual - theta @ phi) / np.sqrt(spread)) <= self.settings.gate
        if not change and np.max(distance) > self.settings.gate:
            # kept as the last disagreement: a second one in a row is a step, not an outlier
            state.last = (phi, residual, noise, state.theta, predicted, True)
            return (f'outlier: {names[int(np.argmax(distance))]} is {np.max(distance):.1f} '
                    'sigma from the corrected prediction: shot not used')
        if change:
            theta, covariance = self._kalman(theta, covariance, phi, residual, noise)
        else:
            theta, covariance = self._kalman(state.theta, predicted, phi, residual, noise)
        before, after = self._corners @ state.theta.T, self._corners @ theta.T
        # A few shots cannot pin three coefficients: until established, bound it where shot.
        established = state.steady >= ESTABLISHED and not change
        bounded = after if established else (theta @ phi)[None, :]
        if np.any(np.abs(bounded) > self._bound):
            worst = int(np.argmax(np.max(np.abs(bounded), axis=0) / self._bound))
            return (f'the correction of {names[worst]} would exceed its bound '
                    f'{self._bound[worst]:g}: not applied')
        if established and np.any(np.abs(after - before) > self._jump):
            worst = int(np.argmax(np.max(np.abs(after - before), axis=0) / self._jump))
            return (f'the correction of {names[worst]} would jump by more than '
                    f'{self._jump[worst]:g} in one shot: not applied')
        growth = np.trace(covariance, axis1=1, axis2=2) / (len(FEATURES) * self._change)
        if np.any(growth > self.settings.max_covariance):
            return (f'covariance blow-up ({np.max(growth):.0f} x the change prior): too little '
                    'variety in the recent shots')
        weight = 1.0 / noise
        state.errors.append((float(np.sum(weight * (residual - expected) ** 2)),
                             float(np.sum(weight * residual ** 2))))
        while len(state.errors) > self.settings.window:
            state.errors.popleft()
        state.misses.append(residual - expected)
        state.last = (phi, residual, noise, state.theta, predicted, disagrees and not change)
        state.theta, state.covariance = theta, covariance
        state.shots += 1
        state.changes += bool(change)
        state.steady = 0 if change else state.steady + 1
        state.in_a_row = 0
        said = f'learned from shot {state.shots}' + (
            ' (a step of the world: two shots in a row disagreed with the correction)'
            if change else '')
        applied = [c for c, a in zip(names, self._applied()) if a]
        self.reason = (f'{said}; applied: {", ".join(applied)}' if applied
                       else f'{said}; not applied: ' + (
                           'not significant against its uncertainty' if self.active else
                           f'it predicted the last {len(state.errors)} shots worse than the '
                           'map alone'))
        return None

    @staticmethod
    def _kalman(theta, covariance, phi, residual, noise):
        """One Kalman measurement update per component (shared features), Joseph form."""
        p_phi = covariance @ phi                                     # (C, F)
        gain = p_phi / (p_phi @ phi + noise)[:, None]
        theta = theta + gain * (residual - theta @ phi)[:, None]
        keep = np.eye(len(phi)) - gain[:, :, None] * phi[None, None, :]
        covariance = (keep @ covariance @ np.swapaxes(keep, 1, 2)
                      + noise[:, None, None] * gain[:, :, None] * gain[:, None, :])
        return theta, 0.5 * (covariance + np.swapaxes(covariance, 1, 2))

    def _reject(self, reason: str, outlier: bool) -> Update:
        self._state.rejected += 1
        if outlier:
            self._state.in_a_row += 1
        self.reason = reason
        return Update(False, reason)

    def reset(self, reason: str) -> Update:
        """Forget everything learned, back to the change prior (the world moved), saying why."""
        resets = self._state.resets + 1
        self._state = self._fresh(self._change)
        self._state.resets = resets
        self.reason = f'reset: {reason}'
        return Update(False, self.reason, reset=True)

    def _fresh(self, per_coefficient) -> _State:
        n, f = len(self.index), len(FEATURES)
        return _State(np.zeros((n, f)), per_coefficient[:, None, None] * np.eye(f))

    # -- state ---------------------------------------------------------------------------------
    @property
    def misses(self) -> np.ndarray:
        """
        Return the residuals (n, C) of the last learned shots from the corrected prediction.

        Each is measured minus the corrected map before that shot (components as ``settings``,
        at most :data:`MISSES_KEPT`, since the last reset), oldest first.
        """
        return np.array(self._state.misses, dtype=float).reshape(-1, len(self.index))

    def summary(self) -> dict:
        """Return the state in short for a status: estimates, their sigmas, counts."""
        state = self._state
        sigma = np.sqrt(np.maximum(np.diagonal(state.covariance, axis1=1, axis2=2), 0.0))
        names = self.settings.components
        return {'shots': state.shots, 'rejected': state.rejected, 'resets': state.resets,
                'changes': state.changes, 'active': self.active,
                'applied': [c for c, a in zip(names, self._applied()) if a],
                'drift': self.settings.drift, 'reason': self.reason,
                'estimates': {c: dict(zip(FEATURES, np.round(row, 6).tolist()))
                              for c, row in zip(names, state.theta)},
                'sigma': {c: dict(zip(FEATURES, np.round(row, 6).tolist()))
                          for c, row in zip(names, sigma)}}

    def to_dict(self) -> dict:
        state = self._state
        settings = asdict(self.settings) | {'components': list(self.settings.components)}
        if self.settings.prior is not None:
            settings['prior'] = list(self.settings.prior)
        data = {'format': FORMAT, 'version': VERSION, 'fingerprint': self.fingerprint,
                'features': list(FEATURES), 'lower': self.lower.tolist(),
                'upper': self.upper.tolist(), 'settings': settings,
                'theta': state.theta.tolist(), 'covariance': state.covariance.tolist(),
                **{k: getattr(state, k) for k in _COUNTS},
                'errors': [list(e) for e in state.errors], 'reason': self.reason}
        return data | {'checksum': _checksum(data)}

    @classmethod
    def from_dict(cls, data: dict, fingerprint: str | None = None, lower=None,
                  upper=None) -> 'OnlineCorrection':
        """
        Rebuild a saved correction, refusing one that a learned correction could not be.

        ``fingerprint``: the map it must belong to; ``lower``, ``upper``: that map's box. A
        correction whose checksum does not match its content (edited or damaged), whose box is
        not the map's, or that fails a guard of learning (bounds, a covariance that is not
        positive definite or beyond its limit, negative counts) raises :class:`CorrectionError`.
        """
        if not isinstance(data, dict) or data.get('format') != FORMAT:
            raise CorrectionError('not a turtle_kick online correction')
        if data.get('version') != VERSION:
            raise CorrectionError(f'online correction version {data.get("version")}, this '
                                  f'turtle_kick reads version {VERSION}')
        if fingerprint is not None and data.get('fingerprint') != fingerprint:
            raise CorrectionError(f'the correction was learned on map {data.get("fingerprint")}, '
                                  f'not on {fingerprint}')
        content = {k: v for k, v in data.items() if k != 'checksum'}
        if data.get('checksum') != _checksum(content):
            raise CorrectionError('its checksum does not match its content: edited or damaged '
                                  '(a learned correction is not edited by hand)')
        try:
            raw = dict(data['settings'])
            raw['components'] = tuple(raw['components'])
            if raw.get('prior') is not None:
                raw['prior'] = tuple(float(p) for p in raw['prior'])
            settings = CorrectionSettings(**raw)
            result = cls(data['lower'], data['upper'], settings, str(data['fingerprint']))
            theta = np.array(data['theta'], dtype=float)
            covariance = np.array(data['covariance'], dtype=float)
            errors = deque(tuple(float(v) for v in e) for e in data['errors'])
            counts = {k: data[k] for k in _COUNTS}
        except CorrectionError:
            raise
        except (KeyError, TypeError, ValueError) as error:
            raise CorrectionError(f'malformed online correction ({error})') from None
        result._check(theta, covariance, errors, counts, lower, upper)
        result._state = _State(theta, covariance, errors=errors, **counts)
        result.reason = f'loaded: {counts["shots"]} shots learned'
        return result

    def _check(self, theta, covariance, errors, counts, lower, upper) -> None:
        """Raise :class:`CorrectionError` unless a loaded state passes the guards of learning."""
        n, f = len(self.settings.components), len(FEATURES)
        problems = []
        if theta.shape != (n, f) or covariance.shape != (n, f, f):
            raise CorrectionError('malformed online correction (shapes)')
        if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(covariance))):
            raise CorrectionError('malformed online correction (non-finite values)')
        if not np.all(self.lower < self.upper):
            problems.append('its input box is empty (lower >= upper)')
        for box, given in (('lower', lower), ('upper', upper)):
            if given is not None and not np.allclose(getattr(self, box), _box(given)):
                problems.append(f"its input box ({box}) is not the map's")
        if any(type(v) is not int or v < 0 for v in counts.values()):
            problems.append('its shot counts are not non-negative integers')
        if any(len(e) != 2 or not all(math.isfinite(v) and v >= 0 for v in e) for e in errors):
            problems.append('its recent errors are not pairs of non-negative numbers')
        symmetric = np.allclose(covariance, np.swapaxes(covariance, 1, 2), rtol=1e-9,
                                atol=1e-15)
        if not symmetric or np.any(np.linalg.eigvalsh(covariance) <= 0):
            problems.append('its covariance is not symmetric positive definite')
        elif np.any(np.trace(covariance, axis1=1, axis2=2) / (f * self._change)
                    > self.settings.max_covariance):
            problems.append('its covariance is beyond the divergence guard')
        worst = np.max(np.abs(self._corners @ theta.T), axis=0)
        if np.any(worst > self._bound):
            c = int(np.argmax(worst / self._bound))
            problems.append(f'its correction of {self.settings.components[c]} reaches '
                            f'{worst[c]:.3g}, beyond the bound {self._bound[c]:g}')
        if problems:
            raise CorrectionError('refused: ' + '; '.join(problems))

    def save(self, path) -> None:
        """Write the correction to ``path`` atomically (a temporary file, then a rename)."""
        path = Path(path)
        temporary = path.with_name(f'.{path.name}.tmp')
        temporary.write_text(json.dumps(self.to_dict(), indent=1))
        temporary.replace(path)

    @classmethod
    def load(cls, path, fingerprint: str | None = None, lower=None,
             upper=None) -> 'OnlineCorrection':
        """Read a saved correction (see :meth:`from_dict`); any problem is a CorrectionError."""
        try:
            data = json.loads(Path(path).read_text(encoding='utf-8'))
        except (OSError, ValueError) as error:   # UnicodeDecodeError is a ValueError
            raise CorrectionError(f'{path}: cannot read the online correction: {error}') from None
        try:
            return cls.from_dict(data, fingerprint, lower, upper)
        except CorrectionError as error:
            raise CorrectionError(f'{path}: {error}') from None


def _widen(covariance, per_coefficient) -> np.ndarray:
    """Return ``covariance`` (C, F, F) plus ``per_coefficient`` (C,) times the identity."""
    return covariance + per_coefficient[:, None, None] * np.eye(covariance.shape[-1])


def _box(values) -> np.ndarray:
    """Return the (duty cycle, lever angle) corner of a box: 2 finite numbers, or raise."""
    try:
        box = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise CorrectionError('malformed online correction (the input box)') from None
    if box.size < 2 or not np.all(np.isfinite(box[:2])):
        raise CorrectionError('malformed online correction (the input box needs the duty '
                              'cycle and the lever angle)')
    return box[:2]


def _checksum(data: dict) -> str:
    """Return the SHA-256 of ``data`` in canonical JSON (sorted keys, no spaces)."""
    text = json.dumps(data, sort_keys=True, separators=(',', ':'), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()
