"""
How a robot's camera sees a flight: the ball-centre track a vision system reports.

A camera at ``camera`` (base_link; default 0.75 m above the robot centre, where an MSL robot
carries its omnivision mirror or stereo pair) captures frames at ``rate``; the first one comes at
a random phase within a frame period after ``blind_time`` (the ball is hidden by the robot
itself right after the kick), so frames are not synchronised with the kick. Each frame sees the
true ball centre plus Gaussian noise that is ``ray_ratio`` times larger along the viewing ray
(camera -> ball: the range comes from the ball's apparent size or the stereo disparity, the
bearing from its image position) than across it:

    Sigma = s_c^2 (I - u u^T) + (ray_ratio s_c)^2 u u^T,   s_c = noise sqrt(3 / (2 + ray_ratio^2))

so that ``noise`` is the RMS error per coordinate, sqrt(trace(Sigma) / 3) (default 1.5 cm: 1.06 cm
across the ray, 2.12 cm along it with the default ratio 2). A frame is lost with probability
``dropout``; a kept one is an outlier with probability ``outlier_fraction``: a misdetection
(another ball, a robot's shiny part) 1-4 m away horizontally, at a height between the floor and
1 m. The capture times are the stamps; ``latency`` is when each observation is reported after
its capture (the publisher uses it, the track does not).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

OUTLIER_DISTANCE = (1.0, 4.0)   # m, horizontal distance of a misdetection from the ball
OUTLIER_HEIGHT = 1.0            # m, highest misdetection


@dataclass(frozen=True)
class ObservationModel:
    """Rate [Hz], noise [m], ray ratio, latency [s], probabilities, duration [s], camera [m]."""

    rate: float = 50.0
    noise: float = 0.015
    ray_ratio: float = 2.0
    latency: float = 0.0
    dropout: float = 0.0
    outlier_fraction: float = 0.0
    duration: float = 1.5
    blind_time: float = 0.0
    camera: tuple[float, float, float] = (0.0, 0.0, 0.75)

    def __post_init__(self):
        if not (self.rate > 0 and self.duration > 0 and self.ray_ratio > 0):
            raise ValueError('rate, duration and ray_ratio must be > 0')
        if not (self.noise >= 0 and self.latency >= 0 and self.blind_time >= 0):
            raise ValueError('noise, latency and blind_time must be >= 0')
        for name in ('dropout', 'outlier_fraction'):
            if not 0 <= getattr(self, name) < 1:
                raise ValueError(f'{name} must be in [0, 1)')

    @property
    def across_ray_noise(self) -> float:
        """s_c [m], the standard deviation across the viewing ray."""
        return self.noise * np.sqrt(3.0 / (2.0 + self.ray_ratio ** 2))

    def covariance(self, positions) -> np.ndarray:
        """Return the noise covariance Sigma of observations at positions (..., 3). (..., 3, 3)."""
        ray = np.asarray(positions, dtype=float) - self.camera
        u = ray / np.linalg.norm(ray, axis=-1, keepdims=True)
        along = np.einsum('...i,...j->...ij', u, u)
        s_c = self.across_ray_noise
        return s_c ** 2 * (np.eye(3) - along) + (self.ray_ratio * s_c) ** 2 * along


class Track(NamedTuple):
    """Capture times [s after the kick] (N,), seen positions (N, 3), which are outliers (N,)."""

    times: np.ndarray
    positions: np.ndarray
    outlier: np.ndarray


def observe(flight, model: ObservationModel, rng: np.random.Generator) -> Track:
    """
    Return the track a camera sees of ``flight``: anything with ``states_at(t)`` -> (N, 9).

    ``flight`` is the true ball's path of one state (what
    :func:`~turtle_kick.model.ball.path.ball_path` returns), times measured from the kick.
    """
    period = 1.0 / model.rate
    first = model.blind_time + rng.uniform(0.0, period)
    times = np.arange(first, model.duration, period)
    times = times[rng.uniform(size=times.size) >= model.dropout]
    truth = np.asarray(flight.states_at(times))[..., 0:3].reshape(times.size, 3)
    ray = truth - model.camera
    u = ray / np.linalg.norm(ray, axis=-1, keepdims=True)
    xi = rng.normal(size=truth.shape)
    along = np.sum(xi * u, axis=-1, keepdims=True) * u
    s_c = model.across_ray_noise
    seen = truth + s_c * (xi - along) + model.ray_ratio * s_c * along
    outlier = rng.uniform(size=times.size) < model.outlier_fraction
    count = int(outlier.sum())
    bearing = rng.uniform(0.0, 2 * np.pi, count)
    distance = rng.uniform(*OUTLIER_DISTANCE, count)
    seen[outlier, 0] = truth[outlier, 0] + distance * np.cos(bearing)
    seen[outlier, 1] = truth[outlier, 1] + distance * np.sin(bearing)
    seen[outlier, 2] = rng.uniform(0.0, OUTLIER_HEIGHT, count)
    return Track(times, seen, outlier)
