"""
The hybrid automaton of Fig. 3 run event by event: flight (eq. 1) to the guard z = R_b, then
the reset map (eq. 12, with the grip-slip friction of :mod:`~turtle_kick.model.ball.bounce`;
in vacuum only). It applies the bounce law at every bounce rather than relying on the
closed form's shortcuts, so it is both the list of bounce events a user sees and the reference
the closed form (:mod:`turtle_kick.model.ball.trajectory`) is tested against.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.bounce import friction_bounce
from turtle_kick.model.ball.flight import propagate, time_to_floor


@dataclass(frozen=True)
class BounceEvents:
    """
    Bounces of a batch of N states, padded to E events.

    ``time`` (N, E), ``before`` and ``after`` (N, E, 9); ``count`` (N,) valid events per state
    (the rest are NaN); ``landed`` (N,) whether the last valid event is the landing (the ball
    rolls after it).
    """

    time: np.ndarray
    before: np.ndarray
    after: np.ndarray
    count: np.ndarray
    landed: np.ndarray


def simulate(q0, ball: Ball, max_bounces: int = 64, until: float = np.inf) -> BounceEvents:
    """Bounce events of each state (N, 9), stopping at the landing, ``max_bounces`` or ``until``."""
    q = np.array(q0, dtype=float).reshape(-1, 9)
    n = q.shape[0]
    times = np.full((n, max_bounces), np.nan)
    before = np.full((n, max_bounces, 9), np.nan)
    after = np.full((n, max_bounces, 9), np.nan)
    count = np.zeros(n, dtype=np.int64)
    landed = np.zeros(n, dtype=bool)
    t = np.zeros(n)
    for event in range(max_bounces):
        active = ~landed & (t <= until)
        if not active.any():
            break
        dt, _ = time_to_floor(q[active, 2], q[active, 5], ball.radius, ball.gravity)
        hit = propagate(q[active], dt, ball.gravity)
        hit[:, 2] = ball.radius                      # on the guard exactly
        bounced = friction_bounce(hit, ball)
        lands = bounced[:, 5] < ball.rolling_speed
        bounced[lands, 5] = 0.0
        t_hit = t[active] + dt
        reached = t_hit <= until
        rows = np.flatnonzero(active)[reached]
        times[rows, event] = t_hit[reached]
        before[rows, event] = hit[reached]
        after[rows, event] = bounced[reached]
        count[rows] += 1
        landed[rows] = lands[reached]
        q[rows] = bounced[reached]
        t[rows] = t_hit[reached]
        t[np.flatnonzero(active)[~reached]] = np.inf
    return BounceEvents(times, before, after, count, landed)


def state_at(q0, ball: Ball, t: float, max_bounces: int = 64) -> np.ndarray:
    """State of each state (N, 9) at time t, by stepping from event to event. (N, 9)."""
    q0 = np.array(q0, dtype=float).reshape(-1, 9)
    events = simulate(q0, ball, max_bounces, until=t)
    last = events.count - 1
    rows = np.arange(q0.shape[0])
    start = np.where((last >= 0)[:, None], events.after[rows, np.maximum(last, 0)], q0)
    t_start = np.where(last >= 0, events.time[rows, np.maximum(last, 0)], 0.0)
    dt = t - t_start
    rolling = (last >= 0) & events.landed
    state = propagate(start, dt, ball.gravity)
    roll = start.copy()
    roll[:, 0:3] += start[:, 3:6] * dt[:, None]
    return np.where(rolling[:, None], roll, state)
