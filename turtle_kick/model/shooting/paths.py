"""
The one adapter from the ball model's paths to sampled paths for the shooting checks.

:func:`sample_paths` flies a batch of initial states with :func:`~turtle_kick.model.ball.path.
ball_path` (the closed form without air, the batch air integrator with it) and samples every path
at common times; the checks of :mod:`~turtle_kick.model.shooting.goal` and
:mod:`~turtle_kick.model.shooting.opponents` take those samples. A path object with its own exact
plane-crossing query can replace this function without touching the checks.
"""
from __future__ import annotations

import numpy as np
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.path import ball_path


def sample_times(until: float, step: float) -> np.ndarray:
    """
    Return the common sample times (M,) from the kick to ``until`` [s], ``step`` apart at most.

    Between samples the arc sags by g step^2 / 8 under gravity (0.5 mm at 20 ms).
    """
    return np.linspace(0.0, until, max(int(np.ceil(until / step)), 1) + 1)


def sample_paths(q0, ball: Ball, times) -> np.ndarray:
    """Return the states (..., M, 9) of the paths of initial states q0 (..., 9) at ``times``."""
    return ball_path(q0, ball).states_at(times, interpolate=True)
