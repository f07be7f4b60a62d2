"""
The static map from robot inputs to the ball's initial state (paper section IV, eq. 24-26).

The inputs are u = (duty cycle, lever angle, ball offset x, ball offset y, capacitor voltage);
the paper's map has the first four, and this one adds the capacitor voltage, the error source
the paper names first. Each input is scaled to [-1, 1] over the input box U.

The basis is a product of groups of monomials, each group limited in total degree. The paper's
form (eq. 25-26) is ``((0, 1), 4), ((2, 3), 4)``: a 4th-order polynomial in (u1, u2), eq. (25),
whose 15 coefficients are 4th-order polynomials in (u3, u4), eq. (26). The default form adds
``((4,), 2)``: the coefficients are also quadratic in the voltage. Fixing every input but the
duty cycle and lever angle collapses the map to the paper's matrix P of eq. (25)
(:meth:`StaticMap.reduce`), which is what the planner inverts online.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import functools
from functools import cached_property
import itertools
import json
import operator
from pathlib import Path

import numpy as np

FORMAT = 'turtle_kick.static_map'
VERSION = 1
INPUTS = ('duty_cycle', 'lever_angle', 'ball_offset_x', 'ball_offset_y', 'capacitor_voltage')
OUTPUTS = ('x', 'y', 'z', 'vx', 'vy', 'vz', 'wx', 'wy', 'wz')
PAPER_FORM = (((0, 1), 4), ((2, 3), 4))
DEFAULT_FORM = (((0, 1), 4), ((2, 3), 4), ((4,), 2))


class StaticMapError(ValueError):
    """A map file that is malformed, of another version, or built from other parameters."""


def _group_exponents(indices, degree, n_inputs):
    rows = []
    for powers in itertools.product(range(degree + 1), repeat=len(indices)):
        if sum(powers) <= degree:
            row = [0] * n_inputs
            for index, power in zip(indices, powers):
                row[index] = power
            rows.append(row)
    return np.array(rows, dtype=np.int64)


def exponents(form, n_inputs: int = len(INPUTS)) -> np.ndarray:
    """
    Return the exponents of the product basis of ``form``: (n_terms, n_inputs).

    The basis holds every product of one monomial from each group.
    """
    terms = np.zeros((1, n_inputs), dtype=np.int64)
    for indices, degree in form:
        group = _group_exponents(indices, degree, n_inputs)
        terms = (terms[:, None, :] + group[None, :, :]).reshape(-1, n_inputs)
    return terms


def _power_table(x, powers):
    """x_i^p for every input i and power p up to the largest in ``powers``: (..., n, P+1)."""
    return np.asarray(x, dtype=float)[..., None] ** np.arange(int(powers.max()) + 1)


def monomials(x, powers) -> np.ndarray:
    """Values of the monomials with exponents ``powers`` (T, n) at points x (..., n): (..., T)."""
    table = _power_table(x, powers)
    return table[..., np.arange(powers.shape[1]), powers].prod(axis=-1)


def scale(u, lower, upper) -> np.ndarray:
    """Scale inputs (..., n) to [-1, 1] over the box [lower, upper]."""
    return (2.0 * np.asarray(u, dtype=float) - (upper + lower)) / (upper - lower)


@dataclass(frozen=True)
class StaticMap:
    """q0 ~ m(u) = coefficients^T basis(scale(u)) (eq. 24), for all nine components of q0."""

    form: tuple
    lower: np.ndarray                   # (5,) the input box U
    upper: np.ndarray
    coefficients: np.ndarray            # (n_terms, 9)
    fingerprint: str
    quality: dict
    correction: dict = field(default_factory=dict)   # a measured correction's record, if any

    @property
    def base_fingerprint(self) -> str:
        """Return the fingerprint of the model-built map this one is (or is a correction of)."""
        return self.correction.get('base_fingerprint', self.fingerprint)

    @cached_property
    def powers(self) -> np.ndarray:
        return exponents(self.form)

    def predict(self, u) -> np.ndarray:
        """Predict the initial ball states (..., 9) for inputs (..., 5)."""
        return monomials(scale(u, self.lower, self.upper), self.powers) @ self.coefficients

    def reduce(self, offset_x: float, offset_y: float, voltage: float) -> 'ReducedMap':
        """
        Return the map with the ball offset and voltage fixed.

        This is eq. (25)'s P for the duty cycle and lever angle alone.
        """
        pair_powers, pair_sum = self._pairs
        fixed = scale([0.0, 0.0, offset_x, offset_y, voltage], self.lower, self.upper)
        weights = monomials(fixed[2:], self.powers[:, 2:])                          # (T,)
        reduced = pair_sum @ (weights[:, None] * self.coefficients)
        return ReducedMap(pair_powers, reduced, self.lower[:2], self.upper[:2])

    @cached_property
    def _pairs(self):
        """Return the distinct (duty, lever) exponent pairs and the 0/1 (P, T) sum over each."""
        pairs, slot = np.unique(self.powers[:, :2], axis=0, return_inverse=True)
        pair_sum = np.zeros((pairs.shape[0], self.powers.shape[0]))
        pair_sum[slot.ravel(), np.arange(self.powers.shape[0])] = 1.0
        return pairs, pair_sum

    def to_dict(self, inputs_info: dict | None = None) -> dict:
        return {
            'format': FORMAT, 'version': VERSION,
            'description': 'q0 = C^T b(s), s = (2u - (upper + lower)) / (upper - lower); '
                           'b = products of monomials, one per group, each group of bounded '
                           'total degree',
            'inputs': [{'name': name, 'lower': float(lo), 'upper': float(hi)}
                       for name, lo, hi in zip(INPUTS, self.lower, self.upper)],
            'outputs': list(OUTPUTS),
            'form': [[list(indices), degree] for indices, degree in self.form],
            'exponents': self.powers.tolist(),
            'coefficients': self.coefficients.tolist(),
            'fingerprint': self.fingerprint,
            'quality': self.quality,
            **({'model': inputs_info} if inputs_info else {}),
            **({'correction': self.correction} if self.correction else {}),
        }

    def save(self, path, model_info: dict | None = None) -> None:
        Path(path).write_text(json.dumps(self.to_dict(model_info), indent=1))


def load(path) -> StaticMap:
    """Read a map file (its fingerprint is checked by the caller, who knows the parameters)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise StaticMapError(f'{path}: cannot read the static map: {error}') from None
    if not isinstance(data, dict) or data.get('format') != FORMAT:
        raise StaticMapError(f'{path}: not a turtle_kick static map')
    if data.get('version') != VERSION:
        raise StaticMapError(f'{path}: static map version {data.get("version")}, this turtle_kick '
                             f'reads version {VERSION}; rebuild it with `turtle-kick build-map`')
    try:
        form = tuple((tuple(indices), int(degree)) for indices, degree in data['form'])
        names = [item['name'] for item in data['inputs']]
        lower = np.array([item['lower'] for item in data['inputs']], float)
        upper = np.array([item['upper'] for item in data['inputs']], float)
        coefficients = np.array(data['coefficients'], dtype=float)
        result = StaticMap(form, lower, upper, coefficients, str(data['fingerprint']),
                           data.get('quality', {}), dict(data.get('correction', {})))
    except (KeyError, TypeError, ValueError) as error:
        raise StaticMapError(f'{path}: malformed static map ({error})') from None
    if tuple(names) != INPUTS or coefficients.shape != (len(exponents(form)), len(OUTPUTS)):
        raise StaticMapError(f'{path}: malformed static map (inputs or coefficient shape)')
    if not np.all(np.isfinite(coefficients)):
        raise StaticMapError(f'{path}: {np.count_nonzero(~np.isfinite(coefficients))} '
                             'coefficient(s) not finite; rebuild it with `turtle-kick build-map`')
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower < upper)):
        raise StaticMapError(f'{path}: the input box must be finite with lower < upper')
    return result


@dataclass(frozen=True)
class ReducedMap:
    """q0 as a polynomial in (duty cycle, lever angle) alone: eq. (25), q0 = P v(u1, u2)."""

    powers: np.ndarray            # (T, 2)
    coefficients: np.ndarray      # (T, 9), the paper's P transposed
    lower: np.ndarray             # (2,)
    upper: np.ndarray

    def _tables(self, u):
        s = scale(u, self.lower, self.upper)
        top = np.arange(int(self.powers.max()) + 1)
        return s[..., 0:1] ** top, s[..., 1:2] ** top, top

    def predict(self, u) -> np.ndarray:
        """q0 (..., 9) at (duty cycle, lever angle) (..., 2)."""
        duty, lever, _ = self._tables(u)
        return (duty[..., self.powers[:, 0]] * lever[..., self.powers[:, 1]]) @ self.coefficients

    def corrected(self, terms) -> 'ReducedMap':
        """
        Return this map plus a correction linear in the scaled inputs.

        ``terms`` (3, 9): what to add to the coefficients of the monomials 1, s_duty and
        s_lever (:meth:`OnlineCorrection.coefficients
        <turtle_kick.model.map.online_correction.OnlineCorrection.coefficients>`), so that
        predict and jacobian both see q0_map(u) + correction(u).
        """
        coefficients = self.coefficients.copy()
        for row, powers in zip(np.asarray(terms, dtype=float), ((0, 0), (1, 0), (0, 1))):
            coefficients[np.flatnonzero(np.all(self.powers == powers, axis=1))[0]] += row
        return ReducedMap(self.powers, coefficients, self.lower, self.upper)

    def jacobian(self, u) -> np.ndarray:
        """Return d q0 / d (duty cycle, lever angle), analytic: (..., 9, 2)."""
        duty, lever, top = self._tables(u)
        p, q = self.powers[:, 0], self.powers[:, 1]
        lowered = np.maximum(top - 1, 0)
        d_duty = p * duty[..., lowered[p]] * lever[..., q]
        d_lever = duty[..., p] * q * lever[..., lowered[q]]
        scale = 2.0 / (self.upper - self.lower)
        return np.stack([d_duty @ self.coefficients * scale[0],
                         d_lever @ self.coefficients * scale[1]], axis=-1)

    @cached_property
    def _point_tables(self):
        """
        Return the per-map constants of :meth:`point` (shared by maps of the same powers and box).

        Where the monomials and their derivatives are in the flat list [1, s, .., s^P,
        0, 1, 2 s, .., P s^(P-1), 1, t, .., t^P, 0, 1, .., P t^(P-1)] of :meth:`point`, as the
        two factors of each of the (3, T) products.
        """
        return _point_tables(self.powers.tobytes(), self.powers.dtype.str, self.powers.shape,
                             tuple(self.lower.tolist()), tuple(self.upper.tolist()))

    def point(self, duty_cycle: float, lever_angle: float) -> np.ndarray:
        """
        Return q0 and its derivatives in the duty cycle and the lever angle at one input.

        The same numbers as :meth:`predict` and :meth:`jacobian` for one (duty cycle, lever
        angle), for the planner's inner loop: the powers in plain floats and one (3, T) by
        (T, 9) product. Returns a (3, 9) array: q0, d q0 / d duty, d q0 / d lever.
        """
        top, first, second, (slope_s, slope_t), (middle_s, middle_t), (rates_s, rates_t) = (
            self._point_tables)
        s, t = (duty_cycle - middle_s) * slope_s, (lever_angle - middle_t) * slope_t
        ps = list(itertools.accumulate(itertools.repeat(s, top), operator.mul, initial=1.0))
        pt = list(itertools.accumulate(itertools.repeat(t, top), operator.mul, initial=1.0))
        # d s^n / d duty = n slope_s s^(n-1), the factor n slope_s from the table
        powers = np.array([*ps, 0.0, *map(operator.mul, rates_s, ps),
                           *pt, 0.0, *map(operator.mul, rates_t, pt)])
        return (powers[first] * powers[second]) @ self.coefficients


@functools.lru_cache(maxsize=8)
def _point_tables(powers: bytes, dtype: str, shape, lower: tuple, upper: tuple):
    """Return :meth:`ReducedMap._point_tables` for powers (an array's bytes) and a box."""
    powers = np.frombuffer(powers, dtype=dtype).reshape(shape)
    lower, upper = np.array(lower), np.array(upper)
    top = int(powers.max())
    width = top + 1
    p, q = powers[:, 0], powers[:, 1]
    first = np.stack([p, width + p, p])                           # s^p, d s^p, s^p
    second = np.stack([2 * width + q, 2 * width + q, 3 * width + q])   # t^q, t^q, d t^q
    slopes = (2.0 / (upper - lower)).tolist()
    middles = ((upper + lower) / 2.0).tolist()
    rates = tuple([n * slope for n in range(1, top + 1)] for slope in slopes[:2])
    return top, first, second, slopes, middles, rates


def fit(form, lower, upper, inputs, states, fingerprint: str) -> StaticMap:
    """Least-squares fit of the product basis to model shots: inputs (N, 5), states (N, 9)."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    basis = monomials(scale(inputs, lower, upper), exponents(form))
    coefficients, *_ = np.linalg.lstsq(basis, np.asarray(states, dtype=float), rcond=None)
    return StaticMap(tuple(form), lower, upper, coefficients, fingerprint, {})


def fit_quality(static_map: StaticMap, inputs, states) -> dict:
    """
    Compute the fit quality per component on held-out shots.

    Per component: R^2, RMS error, and the RMS error as a share of the RMS ball speed.
    """
    predicted = static_map.predict(inputs)
    states = np.asarray(states, dtype=float)
    error = predicted - states
    rms = np.sqrt(np.mean(error ** 2, axis=0))
    spread = np.sum((states - states.mean(axis=0)) ** 2, axis=0)
    with np.errstate(divide='ignore', invalid='ignore'):
        r2 = np.where(spread > 0, 1.0 - np.sum(error ** 2, axis=0) / spread, np.nan)
    speed = float(np.sqrt(np.mean(np.sum(states[:, 3:6] ** 2, axis=1))))
    return ({name: {'r2': float(r2[i]), 'rms': float(rms[i]),
                    'rms_over_speed': float(rms[i] / speed) if speed > 0 else None}
             for i, name in enumerate(OUTPUTS)}
            | {'rms_speed': speed, 'shots': int(states.shape[0])})
