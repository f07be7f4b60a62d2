"""
Positions of a batch of balls in real air at many times before any bounce: the fast flight path.

:class:`~turtle_kick.model.air.trajectory.AirTrajectory` integrates every arc with an 8th
order scheme, finds the bounces and interpolates; its numpy calls cost ~3 ms for one short
track. A track's fit (:mod:`turtle_kick.model.estimation.flight`) evaluates hundreds of them,
mostly of one arc. :func:`flight_positions` answers that question alone: the classic
fourth-order Runge-Kutta scheme (in its Nystroem form, the position by the same quadrature) on
x'' = a(x', t), the force law of :func:`turtle_kick.model.air.forces.acceleration` with the spin
decaying from t = 0 as in ``AirTrajectory``, in equal steps of at most ``max_step``, and the
quintic Hermite interpolant through the nodes' positions, velocities and accelerations. The drag
time scale 1 / (k C_d |v|) ~ 3 s is long against the steps, so it stays within 0.1 mm of
``AirTrajectory`` (tested against scipy's ``solve_ivp``). It knows no floor: the caller
checks that the ball stays above it (in flight the height is concave while the lift is below g,
so the track's own times show a contact).
"""
from __future__ import annotations

import math

import numpy as np
from turtle_kick.model.air.forces import acceleration, spin_axis_and_rate, spin_decay
from turtle_kick.model.air.path_point import MAX_STEP
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.hermite import polyval, quintic
from turtle_kick.model.ball.state import POSITION, SIZE, VELOCITY, WX, WY, WZ


def flight_positions(q0, ball: Ball, times, max_step: float = MAX_STEP) -> np.ndarray:
    """
    Return the positions (..., M, 3) of balls kicked into states q0 (..., 9) at times (M,).

    ``times`` >= 0 [s after the states], in any order; the flight never meets the floor.
    """
    q0 = np.asarray(q0, dtype=float)
    times = np.asarray(times, dtype=float)
    q = q0.reshape(-1, SIZE).T                                # (9, B)
    axis, rate = spin_axis_and_rate(q[WX], q[WY], q[WZ])
    axis = np.stack(axis)
    steps = max(1, math.ceil(float(np.max(times, initial=0.0)) / max_step))
    h = float(np.max(times, initial=0.0)) / steps or max_step

    def accel(t, v):
        return np.stack(acceleration(v[0], v[1], v[2], axis, rate * spin_decay(t, ball), ball))

    p, v = q[POSITION], q[VELOCITY]
    a = accel(0.0, v)
    nodes = [(p, v, a)]
    for i in range(steps):
        t = i * h
        a2 = accel(t + 0.5 * h, v + 0.5 * h * a)
        a3 = accel(t + 0.5 * h, v + 0.5 * h * a2)
        a4 = accel(t + h, v + h * a3)
        p = p + h * v + (h * h / 6.0) * (a + a2 + a3)
        v = v + (h / 6.0) * (a + 2.0 * a2 + 2.0 * a3 + a4)
        a = accel(t + h, v)
        nodes.append((p, v, a))
    node_p, node_v, node_a = (np.stack(x) for x in zip(*nodes))   # (steps + 1, 3, B)
    j = np.clip(np.floor(times / h).astype(int), 0, steps - 1)
    theta = (times - j * h) / h                                    # (M,)
    coefficients = quintic(node_p[j], node_v[j], node_a[j], node_p[j + 1], node_v[j + 1],
                           node_a[j + 1], h)                       # (M, 3, B) each
    positions, _ = polyval(coefficients, theta[:, None, None])
    return np.moveaxis(positions, -1, 0).reshape(q0.shape[:-1] + (times.size, 3))
