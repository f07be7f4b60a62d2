"""
What a shooting experiment measured, in the paper's terms (section V-B, Table I, Fig. 10-13).

Pure numpy, no physics: points on the plate, the statistics of a target's impacts and the
Table-I-style table, and two operations on sampled ball paths (their bounces, and the distance
between two paths: Fig. 10's "absolute error").

Plate coordinates follow the paper's Fig. 12: the plate stands through the target, facing the
robot; ``x`` is sideways, positive to the *right* as seen from the robot (the paper's x; in
base_link that is -y for a target straight ahead), ``z`` the height of the ball centre.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def plate_coordinates(points, target) -> np.ndarray:
    """(sideways, height) on the plate through ``target`` (base_link) of points (..., 3)."""
    target = np.asarray(target, dtype=float)
    heading = np.arctan2(target[1], target[0])
    right = np.array([np.sin(heading), -np.cos(heading)])
    points = np.asarray(points, dtype=float)
    return np.stack([points[..., :2] @ right, points[..., 2]], axis=-1)


def _bounce_samples(z, floor: float) -> np.ndarray:
    """Return the indices of the lowest samples of heights z (N,) within ``floor``: bounces."""
    inner = np.arange(1, len(z) - 1)
    return inner[(z[inner] < z[inner - 1]) & (z[inner] <= z[inner + 1]) & (z[inner] <= floor)]


def sampled_bounces(points, floor: float) -> np.ndarray:
    """
    Return the lowest sample of each arc of a path that comes within ``floor`` of the ground.

    The path is sampled (N, 3); ``floor`` is a ball centre height (pass about the ball radius
    plus a sample's drop). The result is (B, 3).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return points[_bounce_samples(points[:, 2], floor)]


def bounces_before(points, point, floor: float) -> int:
    """
    Count the bounces of a sampled path (N, 3) before its sample nearest ``point`` (3,).

    The bounces as :func:`sampled_bounces` finds them: the arc on which the path passes a
    point, such as its impact on a plate (0: before the first bounce).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    nearest = int(np.argmin(np.linalg.norm(points - np.asarray(point, dtype=float), axis=1)))
    return int(np.sum(_bounce_samples(points[:, 2], floor) < nearest))


def distance_to_path(points, path) -> np.ndarray:
    """
    Return the smallest distance of each point (M, 3) to the polyline ``path`` (N, 3).

    This is Fig. 10's absolute error, which does not care when the ball passes, only whether it
    does.
    """
    points = np.asarray(points, dtype=float)[:, None, :]
    path = np.asarray(path, dtype=float)
    start, segment = path[:-1], np.diff(path, axis=0)
    length2 = np.maximum(np.sum(segment * segment, axis=-1), 1e-300)
    share = np.clip(np.sum((points - start) * segment, axis=-1) / length2, 0.0, 1.0)
    nearest = start + share[..., None] * segment
    return np.linalg.norm(points - nearest, axis=-1).min(axis=1)


@dataclass(frozen=True)
class TargetStats:
    """
    Hold the statistics of a target's impacts on its plate, in metres.

    The mean error (impact - target), the standard deviation and the share within
    ``hit_radius``; NaN where there are too few impacts.
    """

    target: tuple[float, float, float]
    shots: int
    impacts: int
    mean_error: np.ndarray        # (2,) sideways, height
    std: np.ndarray               # (2,)
    covariance: np.ndarray        # (2, 2)
    hits: int
    mean_miss: float              # mean and largest distance impact - target over the impacts
    max_miss: float

    @property
    def hit_rate(self) -> float:
        return self.hits / self.shots if self.shots else float('nan')

    def to_dict(self) -> dict:
        cm = 100.0
        return {'target': list(self.target), 'shots': self.shots, 'impacts': self.impacts,
                'mean_error_x_cm': cm * self.mean_error[0],
                'mean_error_z_cm': cm * self.mean_error[1],
                'std_x_cm': cm * self.std[0], 'std_z_cm': cm * self.std[1],
                'mean_miss_cm': cm * self.mean_miss, 'max_miss_cm': cm * self.max_miss,
                'hits': self.hits, 'hit_rate': self.hit_rate}


def target_stats(target, shots: int, impacts, hit_radius: float) -> TargetStats:
    """
    Compute the statistics of ``impacts`` (K, 3), base_link, of ``shots`` shots at ``target``.

    A shot without an impact counts as a miss.
    """
    target = tuple(float(v) for v in target)
    impacts = np.asarray(impacts, dtype=float).reshape(-1, 3)
    error = plate_coordinates(impacts, target) - plate_coordinates(target, target)
    miss = np.linalg.norm(impacts - np.array(target), axis=-1)
    nan2 = np.full(2, np.nan)
    many = len(impacts) > 1
    return TargetStats(
        target, shots, len(impacts),
        error.mean(axis=0) if len(impacts) else nan2,
        error.std(axis=0, ddof=1) if many else nan2,
        np.cov(error.T) if many else np.full((2, 2), np.nan),
        int(np.sum(miss <= hit_radius)),
        float(miss.mean()) if len(impacts) else float('nan'),
        float(miss.max()) if len(impacts) else float('nan'))


def _cm(metres: float) -> float:
    """Centimetres to one decimal, without a "-0.0"."""
    return round(100.0 * metres, 1) + 0.0


def table(settings: dict[str, list[TargetStats]]) -> str:
    """
    Return a Markdown table like the paper's Table I.

    Per target and setting: mean error (x sideways, z height), spread (one standard deviation)
    in cm and the hit rate.
    """
    names = list(settings)
    head = ['distance [m]', 'height [m]'] + [
        f'{n}: {q}' for n in names for q in ('mean x, z [cm]', 'std x, z [cm]', 'hits')]
    rows = [head, ['---'] * len(head)]
    for index, stats in enumerate(settings[names[0]]):
        row = [f'{np.hypot(*stats.target[:2]):g}', f'{stats.target[2]:g}']
        for name in names:
            s = settings[name][index]
            row += [f'{_cm(s.mean_error[0]):+.1f}, {_cm(s.mean_error[1]):+.1f}',
                    f'{_cm(s.std[0]):.1f}, {_cm(s.std[1]):.1f}', f'{s.hits}/{s.shots}']
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    return '\n'.join('| ' + ' | '.join(c.ljust(w) if c != '---' else '-' * w
                                       for c, w in zip(r, widths)) + ' |' for r in rows)
