"""
A measured correction of the static map: q0 = m(u) + b + A s(u), fitted to observed shots.

The model-built map m (eq. 24-26) is exact for the model robot, not for the real one. Shots of
the real robot give pairs (u, q0 measured); their residuals q0 - m(u) are fitted, per
component of q0, by ridge regression on a bias and the five scaled inputs s = scale(u)
(:func:`~turtle_kick.model.map.static_map.scale`), a low-order model that a few tens of shots
determine. Both the bias and the linear terms are monomials of the map's own basis, so the
corrected map is again a :class:`~turtle_kick.model.map.static_map.StaticMap` (the correction
added to the coefficients of those terms) that the planner inverts exactly as before.

:func:`cross_validate` rates the correction by k-fold cross-validation on held-out shots;
:func:`correct` refuses, with the numbers, a correction that does not lower the held-out error
beyond chance.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import hashlib

import numpy as np
from scipy.special import stdtrit
from turtle_kick.model.map.static_map import scale, StaticMap

#: Components of q0 corrected by default: position and velocity (a flight without bounces
#: holds no information on the spin).
POSITION_VELOCITY = tuple(range(6))
RIDGE_GRID = (1e-4, 1e-3, 1e-2, 1e-1, 1.0)
#: Confidence that a correction lowers the held-out error before it is taken.
SIGNIFICANCE = 0.95


class CorrectionRefused(ValueError):
    """A correction that does not beat the uncorrected map on held-out shots."""


@dataclass(frozen=True)
class Residual:
    """The correction b + A s: ``coefficients`` (6, 9), row 0 the bias, row 1 + i input i."""

    coefficients: np.ndarray
    ridge: float

    def predict(self, static_map: StaticMap, inputs) -> np.ndarray:
        """Return the corrected map at inputs (..., 5): (..., 9)."""
        return static_map.predict(inputs) + _features(static_map, inputs) @ self.coefficients


def _features(static_map: StaticMap, inputs) -> np.ndarray:
    s = scale(inputs, static_map.lower, static_map.upper)
    return np.concatenate([np.ones(s.shape[:-1] + (1,)), s], axis=-1)


def fit_residual(static_map: StaticMap, inputs, measured, ridge: float,
                 components=POSITION_VELOCITY) -> Residual:
    """
    Ridge fit of the residual measured - m(u) for inputs (N, 5), measured q0 (N, 9).

    The penalty ``ridge`` * N * |A|^2 (the bias is not penalised) keeps inputs that barely vary
    over the shots (a steady capacitor voltage) from taking a large, extrapolating weight.
    """
    inputs, measured = np.asarray(inputs, dtype=float), np.asarray(measured, dtype=float)
    features = _features(static_map, inputs)
    residuals = measured - static_map.predict(inputs)
    penalty = ridge * len(inputs) * np.diag([0.0] + [1.0] * (features.shape[1] - 1))
    solution = np.linalg.solve(features.T @ features + penalty, features.T @ residuals)
    coefficients = np.zeros((features.shape[1], residuals.shape[1]))
    coefficients[:, list(components)] = solution[:, list(components)]
    return Residual(coefficients, float(ridge))


def velocity_errors(predicted, measured) -> np.ndarray:
    """|v predicted - v measured| per shot (N,) [m/s]."""
    difference = np.asarray(predicted)[..., 3:6] - np.asarray(measured)[..., 3:6]
    return np.linalg.norm(difference, axis=-1)


def folds(count: int, k: int, seed: int = 0) -> list[np.ndarray]:
    """``k`` disjoint held-out index sets covering ``count`` shots (a seeded shuffle)."""
    order = np.random.default_rng(seed).permutation(count)
    return [np.sort(part) for part in np.array_split(order, k)]


def cross_validate(static_map: StaticMap, inputs, measured, ridge: float, k: int = 5,
                   components=POSITION_VELOCITY, seed: int = 0) -> dict:
    """
    Cross-validate k-fold: each shot's velocity error before and after the correction.

    The correction is fitted to the other folds. Returns {'before': (N,), 'after': (N,)} [m/s].
    """
    inputs, measured = np.asarray(inputs, dtype=float), np.asarray(measured, dtype=float)
    before = velocity_errors(static_map.predict(inputs), measured)
    after = np.empty_like(before)
    for held_out in folds(len(inputs), k, seed):
        train = np.setdiff1d(np.arange(len(inputs)), held_out)
        residual = fit_residual(static_map, inputs[train], measured[train], ridge, components)
        after[held_out] = velocity_errors(residual.predict(static_map, inputs[held_out]),
                                          measured[held_out])
    return {'before': before, 'after': after}


def rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


@dataclass(frozen=True)
class Correction:
    """The chosen correction, the corrected map and its cross-validated errors."""

    residual: Residual
    corrected: StaticMap
    validation: dict        # ridge -> {'before': rms, 'after': rms} [m/s]
    before: np.ndarray      # (N,) held-out velocity errors of the base map, chosen ridge
    after: np.ndarray       # (N,) and of the correction


def correct(static_map: StaticMap, inputs, measured, k: int = 5,
            components=POSITION_VELOCITY, ridges=RIDGE_GRID, seed: int = 0) -> Correction:
    """
    Choose the ridge by k-fold cross-validation, fit on all shots, add to the map.

    Raises :class:`CorrectionRefused` with the held-out numbers unless the correction lowers the
    held-out squared velocity errors beyond chance: a one-sided paired t-test of the per-shot
    difference at :data:`SIGNIFICANCE` (the ridge is the best of several on the same folds, so
    a lower RMS alone would often be luck).
    """
    inputs, measured = np.asarray(inputs, dtype=float), np.asarray(measured, dtype=float)
    if len(inputs) < max(k, 2 * 6):
        raise CorrectionRefused(f'{len(inputs)} shots cannot determine a correction of 6 terms '
                                f'per component with {k}-fold cross-validation: need at least '
                                f'{max(k, 12)}')
    runs = {ridge: cross_validate(static_map, inputs, measured, ridge, k, components, seed)
            for ridge in ridges}
    validation = {ridge: {'before': rms(run['before']), 'after': rms(run['after'])}
                  for ridge, run in runs.items()}
    best = min(validation, key=lambda ridge: validation[ridge]['after'])
    gain = runs[best]['before'] ** 2 - runs[best]['after'] ** 2         # per shot, m^2/s^2
    spread = np.std(gain, ddof=1) / np.sqrt(len(gain))
    if not np.mean(gain) > stdtrit(len(gain) - 1, SIGNIFICANCE) * spread:
        raise CorrectionRefused(
            f'the correction does not beat the uncorrected map on held-out shots beyond chance '
            f'(one-sided paired t-test at {SIGNIFICANCE:g}): RMS initial velocity error '
            f'{validation[best]["after"]:.4f} m/s corrected vs '
            f'{validation[best]["before"]:.4f} m/s uncorrected ({len(inputs)} shots, {k}-fold)')
    residual = fit_residual(static_map, inputs, measured, best, components)
    return Correction(residual, apply(static_map, residual), validation,
                      runs[best]['before'], runs[best]['after'])


def apply(static_map: StaticMap, residual: Residual) -> StaticMap:
    """
    Return the map with the residual added to its constant and linear terms.

    The result predicts exactly what :meth:`Residual.predict` does.
    """
    powers = static_map.powers
    coefficients = static_map.coefficients.copy()
    units = [np.zeros(powers.shape[1], dtype=np.int64)] + list(np.eye(powers.shape[1],
                                                                      dtype=np.int64))
    for row, exponent in zip(residual.coefficients, units):
        (term,) = np.nonzero(np.all(powers == exponent, axis=1))[0]
        coefficients[term] += row
    return replace(static_map, coefficients=coefficients)


def correction_fingerprint(base_fingerprint: str, residual: np.ndarray) -> str:
    """Return the corrected map's fingerprint: its base's + a hash of the correction."""
    digest = hashlib.sha256(base_fingerprint.encode() + np.ascontiguousarray(
        residual, dtype='<f8').tobytes()).hexdigest()[:8]
    return f'{base_fingerprint}+cal-{digest}'
