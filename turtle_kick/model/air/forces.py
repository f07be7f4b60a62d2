"""
The ball in real air: drag with its drag crisis, Magnus lift and spin decay (doc/air.md).

The paper leaves the air out (section II-A) and names drag and lift as future work (section VI).
With k = rho A / (2 m) and A = pi R^2 the accelerations are

    a_drag = -k C_d(|v|) |v| v                       (F_d = -1/2 rho C_d A |v| v)
    a_lift =  k C_L(S) |v| (w_hat x v)               (F_L = 1/2 rho C_L A |v|^2 w_hat x v_hat)

with S = R |w| / |v| the spin ratio. C_d(|v|) is a logistic step through the drag crisis,
C_L(S) = C_L,max (1 - exp(-S / S_0)) (sources in ``config/ball.yaml``). In flight the spin
keeps its axis and decays as exp(-t / tau_w), so w_hat is constant on an arc.

Every function works on floats (``math``) and on numpy arrays alike: the single trajectory runs
on floats, where numpy's per-call cost would dominate, and batches run on arrays.
"""
from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.state import SPIN, VELOCITY, Z


class ForceLaw(NamedTuple):
    """The force law of one ball with its constants bound (functions of floats or arrays)."""

    drag_coefficient: Callable       # C_d(|v|)
    lift_coefficient: Callable       # C_L(S)
    acceleration: Callable           # (vx, vy, vz, ex, ey, ez, |w|) -> (ax, ay, az)
    spin_decay: Callable             # duration -> factor the spin keeps


#: The force laws bound so far, (ball, law) by (id(ball), exp, sqrt); cleared when this full.
_LAWS: dict = {}
_LAWS_KEPT = 32


def force_law(ball: Ball, exp=np.exp, sqrt=np.sqrt) -> ForceLaw:
    """
    Return the one definition of the air's forces on ``ball``, its constants bound.

    Every force evaluation calls it; a few laws are kept, by the ball itself (frozen) and
    the functions, so the scalar paths pay for the binding once.
    """
    key = (id(ball), exp, sqrt)
    kept = _LAWS.get(key)
    if kept is not None and kept[0] is ball:
        return kept[1]
    k, g, radius = ball.air_constant, ball.gravity, ball.radius
    low, high = ball.drag_coefficient_subcritical, ball.drag_coefficient_supercritical
    crisis, width = ball.drag_crisis_speed, ball.drag_crisis_width
    lift_max, ratio_scale = ball.lift_coefficient_max, ball.lift_spin_ratio_scale
    in_air, decay_time = ball.in_air, ball.spin_decay_time
    drop = low - high                    # of C_d through the drag crisis

    def drag_coefficient(speed):
        return high + drop / (1.0 + exp((speed - crisis) / width))

    def lift_coefficient(spin_ratio):
        return lift_max * (1.0 - exp(-spin_ratio / ratio_scale))

    def acceleration(vx, vy, vz, ex, ey, ez, spin_rate):
        # C_d and C_L as the two functions above, written out: the inner loop of every path
        # in air, 30 % faster so (test_air_forces holds them equal, bit for bit).
        speed = sqrt(vx * vx + vy * vy + vz * vz)
        drag = k * (high + drop / (1.0 + exp((speed - crisis) / width))) * speed
        lift = k * (lift_max * (1.0 - exp(-(radius * spin_rate / (speed + 1e-300))
                                          / ratio_scale))) * speed
        return (lift * (ey * vz - ez * vy) - drag * vx,
                lift * (ez * vx - ex * vz) - drag * vy,
                lift * (ex * vy - ey * vx) - drag * vz - g)

    def spin_decay(duration):
        if not in_air:
            return 1.0 + 0.0 * duration
        return exp(-duration / decay_time)

    law = ForceLaw(drag_coefficient, lift_coefficient, acceleration, spin_decay)
    if len(_LAWS) >= _LAWS_KEPT:
        _LAWS.clear()
    _LAWS[key] = (ball, law)
    return law


def drag_coefficient(speed, ball: Ball, exp=np.exp):
    """C_d at ``speed`` [m/s]: subcritical below the drag crisis, supercritical above it."""
    return force_law(ball, exp).drag_coefficient(speed)


def lift_coefficient(spin_ratio, ball: Ball, exp=np.exp):
    """C_L at spin ratio S = R |w| / |v| (0 without spin, saturating at C_L,max)."""
    return force_law(ball, exp).lift_coefficient(spin_ratio)


def acceleration(vx, vy, vz, spin_axis, spin_rate, ball: Ball, exp=np.exp, sqrt=np.sqrt):
    """
    Compute the ball's acceleration from gravity, drag and Magnus lift: (ax, ay, az).

    The ball moves at velocity v and spins at ``spin_rate`` |w| about the unit ``spin_axis``
    (ex, ey, ez).
    """
    return force_law(ball, exp, sqrt).acceleration(vx, vy, vz, *spin_axis, spin_rate)


def spin_axis_and_rate(wx, wy, wz, sqrt=np.sqrt):
    """Return the unit spin axis (zero for no spin) and the spin rate |w| of spins."""
    rate = sqrt(wx * wx + wy * wy + wz * wz)
    scale = 1.0 / (rate + 1e-300)
    return (wx * scale, wy * scale, wz * scale), rate


def spin_decay(duration, ball: Ball, exp=np.exp):
    """Factor the spin keeps after ``duration`` of flight in air (1 in vacuum)."""
    return force_law(ball, exp).spin_decay(duration)


def mechanical_energy(q, ball: Ball) -> np.ndarray:
    """Kinetic (translation and spin) plus potential energy of states (..., 9) in J."""
    q = np.asarray(q, dtype=float)
    kinetic = 0.5 * ball.mass * np.sum(q[..., VELOCITY] ** 2, -1)
    spin = 0.5 * ball.inertia * np.sum(q[..., SPIN] ** 2, -1)
    return kinetic + spin + ball.mass * ball.gravity * q[..., Z]
