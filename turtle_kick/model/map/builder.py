"""Building the static map from the interaction model (section IV): sample U, shoot, fit."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from turtle_kick.model.map import static_map
from turtle_kick.model.robot import Robot
from turtle_kick.model.robot.kicker import kick


@dataclass(frozen=True)
class MapBox:
    """The part of U the map covers: (min, max) of each input of :data:`static_map.INPUTS`."""

    duty_cycle: tuple[float, float] = (0.15, 1.0)
    lever_angle: tuple[float, float] = (-0.4, 0.5)
    ball_offset_x: tuple[float, float] = (0.0, 0.03)
    ball_offset_y: tuple[float, float] = (-0.02, 0.02)
    capacitor_voltage: tuple[float, float] = (340.0, 420.0)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        pairs = np.array([getattr(self, name) for name in static_map.INPUTS], dtype=float)
        return pairs[:, 0], pairs[:, 1]


def sample_inputs(box: MapBox, count: int, rng: np.random.Generator) -> np.ndarray:
    """Latin-hypercube samples of the box: every input's range evenly covered. (count, 5)."""
    lower, upper = box.bounds()
    strata = (rng.permuted(np.tile(np.arange(count), (len(lower), 1)), axis=1).T
              + rng.random((count, len(lower)))) / count
    return lower + (upper - lower) * strata


def shoot(robot: Robot, inputs, batch: int = 1000,
          progress: Callable[[int], None] | None = None) -> np.ndarray:
    """q0 for each row of inputs (N, 5), shot in batches; ``progress(n)`` after each batch."""
    states = np.empty((inputs.shape[0], 9))
    for start in range(0, inputs.shape[0], batch):
        rows = inputs[start:start + batch]
        states[start:start + batch] = kick(robot, *rows.T).ball_state
        if progress:
            progress(rows.shape[0])
    return states


def build(robot: Robot, box: MapBox, fingerprint: str, shots: int = 12_000,
          held_out: int = 3_000, form=static_map.DEFAULT_FORM, seed: int = 0,
          progress: Callable[[int], None] | None = None) -> static_map.StaticMap:
    """Fit ``form`` to ``shots`` model shots and rate it on ``held_out`` others."""
    rng = np.random.default_rng(seed)
    lower, upper = box.bounds()
    train = sample_inputs(box, shots, rng)
    test = sample_inputs(box, held_out, rng)
    fitted = static_map.fit(form, lower, upper, train, shoot(robot, train, progress=progress),
                            fingerprint)
    quality = static_map.fit_quality(fitted, test, shoot(robot, test, progress=progress))
    return static_map.StaticMap(fitted.form, lower, upper, fitted.coefficients, fingerprint,
                                quality)
