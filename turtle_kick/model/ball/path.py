"""
The free ball's path from its initial state: one interface, the one entry point every caller flies.

:class:`BallPath` names the questions a path answers. :func:`ball_path` returns the closed form
(:class:`~turtle_kick.model.ball.trajectory.Trajectory`, the paper's eq. 15-17, exact and fast)
where it holds, that is without air and with every bounce gripping, and the integrated
:class:`~turtle_kick.model.air.trajectory.AirPath` otherwise. Both are immutable values and
answer the same questions with the same shapes.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from turtle_kick.model.air.trajectory import AirPath
from turtle_kick.model.ball import automaton, Ball
from turtle_kick.model.ball.bounce import friction_bounce_components
from turtle_kick.model.ball.flight import time_to_floor
from turtle_kick.model.ball.state import VX, VY, VZ, WX, WY, Z
from turtle_kick.model.ball.trajectory import Trajectory


@runtime_checkable
class BallPath(Protocol):
    """
    The path of a batch of kicked balls, states q0 (..., 9): the questions, by name.

    Times are measured from the kick; (...) is the batch shape ``q0.shape[:-1]``.
    """

    q0: np.ndarray
    ball: Ball

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Return the batch shape (...)."""

    def state_at(self, t) -> np.ndarray:
        """Return the state at times t >= 0, broadcasting against the batch: (shape, 9)."""

    def states_at(self, times, interpolate: bool = False) -> np.ndarray:
        """Return the states at each of the times (M,) for every path: (..., M, 9)."""

    def bounce_time(self, k) -> np.ndarray:
        """Return the time of bounce k >= 1 (inf past the landing, 0 for k = 0): (...)."""

    def bounce_events(self, until: float = np.inf) -> automaton.BounceEvents:
        """Return the bounces up to ``until``: times (N, E), states around them (N, E, 9)."""

    def plane_crossing(self, point, normal) -> tuple[np.ndarray, np.ndarray]:
        """Return the first time (...) and state (..., 9) the centre reaches a vertical plane."""

    def apex(self, k) -> tuple[np.ndarray, np.ndarray]:
        """Return the time and centre height (...) of the highest point of arc k."""

    def arc_index(self, t) -> np.ndarray:
        """Count the bounces at or before time t, up to the landing."""

    @property
    def first_impact_time(self) -> np.ndarray:
        """Return the time of bounce 1 (...)."""

    @property
    def landing(self) -> np.ndarray:
        """Return the index K of the landing bounce (...)."""


def closed_form_holds(q0, ball: Ball) -> bool:
    """
    Whether the closed form describes these states (..., 9): no air, and the first bounce grips.

    Without air a ball whose contact point stops slipping at bounce 1 never slips again
    (flight changes neither v_h nor w), so bounce 1 decides.
    """
    if ball.in_air:
        return False
    if ball.bounce_friction == np.inf:
        return True
    q0 = np.asarray(q0, dtype=float)
    _, speed = time_to_floor(q0[..., Z], q0[..., VZ], ball.radius, ball.gravity)
    slides = friction_bounce_components(q0[..., VX], q0[..., VY], -speed, q0[..., WX],
                                        q0[..., WY], ball)[-1]
    return not np.any(slides)


def ball_path(q0, ball: Ball) -> BallPath:
    """Return the path of the ball kicked into states q0 (..., 9): closed form or integrated."""
    if closed_form_holds(q0, ball):
        return Trajectory(q0, ball)
    return AirPath(q0, ball)


def bounce_events(path: BallPath, until: float) -> automaton.BounceEvents:
    """Return the bounces of a path (of one or more states) up to ``until``, and the landing."""
    return path.bounce_events(until)
