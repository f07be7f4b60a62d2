"""
The grip bounce of a spinning ball on the floor (paper eq. 2-14, in vector form).

With n = (0, 0, 1) the floor normal, the impulse balance (eq. 3-8) and the no-slip condition
at take-off (eq. 10-11) give, in any right-handed z-up frame (doc/design.md, frames):

    v_t+ = (v_t + alpha R (w x n)) / (1 + alpha)
    v_z+ = -eps_z v_z-
    w_t+ = (n x v_t+) / R,           w_z+ = eps_w w_z-      (eq. 9)

Derivation: the friction impulse J_t at the contact point -R n gives m (v_t+ - v_t) = J_t and
alpha m R^2 (w+ - w) = (-R n) x J_t. The tangential angular momentum about the contact point,
alpha m R^2 w_t + m R (n x v_t), is therefore conserved; with v_C = v_t - R (w x n) = 0 after
the bounce this yields the formulas above. The paper's T matrix (eq. 14) is this map written
out in its own frame.
"""
from __future__ import annotations

import numpy as np
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.state import SPIN, VX, VY, VZ, WX, WY, WZ


def tangential_bounce(vx, vy, wx, wy, ball: Ball):
    """
    Horizontal velocity and spin after a grip bounce, component by component (eq. 12-14).

    (w x n) = (w_y, -w_x) and (n x v) = (-v_y, v_x) for n = (0, 0, 1). Returns
    ``(vx+, vy+, wx+, wy+)``.
    """
    a, r = ball.alpha, ball.radius
    vx_after = (vx + a * r * wy) / (1.0 + a)
    vy_after = (vy - a * r * wx) / (1.0 + a)
    return vx_after, vy_after, -vy_after / r, vx_after / r


def grip_bounce(q, ball: Ball) -> np.ndarray:
    """State just after a grip bounce from the state just before it (eq. 12). (..., 9)."""
    q = np.asarray(q, dtype=float)
    out = q.copy()
    out[..., VX], out[..., VY], out[..., WX], out[..., WY] = tangential_bounce(
        q[..., VX], q[..., VY], q[..., WX], q[..., WY], ball)
    out[..., VZ] = -ball.restitution * q[..., VZ]
    out[..., WZ] = ball.spin_z_restitution * q[..., WZ]
    return out


def friction_bounce_components(vx, vy, vz, wx, wy, ball: Ball, sqrt=np.sqrt, where=np.where):
    """
    Horizontal velocity and spin after a grip-slip bounce (Garwin 1969; Cross 2002).

    Gripping needs the friction impulse J_grip = -m alpha / (1 + alpha) v_C against the contact
    point's slip v_C = v_t - R (w x n) (it is what the grip bounce above applies). Friction
    gives at most mu (1 + eps) m |v_z| (Coulomb over the whole contact). Where J_grip needs
    more, the ball slides through the contact and gets exactly that impulse against v_C:
    v_t+ = v_t + J / m, w+ = w - (n x J) / (alpha m R). Otherwise it grips (eq. 12-14, the
    formulas of :func:`tangential_bounce`, so a large mu is the paper's bounce exactly). The two
    agree on the boundary. Returns ``(vx+, vy+, wx+, wy+, slides)``; works on floats too.
    """
    a, r = ball.alpha, ball.radius
    grip = tangential_bounce(vx, vy, wx, wy, ball)
    slip_x, slip_y = vx - r * wy, vy + r * wx
    slip = sqrt(slip_x * slip_x + slip_y * slip_y)
    with np.errstate(invalid='ignore'):
        limit = ball.bounce_friction * (1.0 + ball.restitution) * abs(vz)
        slides = a / (1.0 + a) * slip > limit                  # False for mu = inf, v_z = 0
    scale = limit / (slip + 1e-300) if ball.bounce_friction < np.inf else 0.0
    jx, jy = -scale * slip_x, -scale * slip_y
    slid = (vx + jx, vy + jy, wx + jy / (a * r), wy - jx / (a * r))
    return tuple(where(slides, s, g) for s, g in zip(slid, grip)) + (slides,)


def friction_bounce_velocity_and_spin(v, w, ball: Ball, sqrt=np.sqrt, where=np.where):
    """
    Return the velocity and spin (vx, vy, vz), (wx, wy, wz) just after a grip-slip bounce.

    The one application of the bounce, on floats too: the horizontal parts by
    :func:`friction_bounce_components`, v_z+ = -eps_z v_z-, w_z+ = eps_w w_z- (eq. 9).
    """
    (vx, vy, vz), (wx, wy, wz) = v, w
    ux, uy, rx, ry, _ = friction_bounce_components(vx, vy, vz, wx, wy, ball, sqrt, where)
    return (ux, uy, -ball.restitution * vz), (rx, ry, ball.spin_z_restitution * wz)


def friction_bounce(q, ball: Ball) -> np.ndarray:
    """State just after a grip-slip bounce from the state just before it. (..., 9)."""
    q = np.asarray(q, dtype=float)
    out = q.copy()
    (out[..., VX], out[..., VY], out[..., VZ]), (out[..., WX], out[..., WY], out[..., WZ]) = (
        friction_bounce_velocity_and_spin((q[..., VX], q[..., VY], q[..., VZ]),
                                          (q[..., WX], q[..., WY], q[..., WZ]), ball))
    return out


def bounce_matrix(ball: Ball) -> np.ndarray:
    """Return the 9x9 state transition B of eq. (13), so that q+ = B q- (eq. 12), in base_link."""
    return grip_bounce(np.eye(9), ball).T


def contact_angular_momentum(q, ball: Ball) -> np.ndarray:
    """
    Angular momentum about the floor contact point, alpha m R^2 w + m R (n x v). (..., 3).

    Only its horizontal components are conserved by a bounce (the normal impulse has an arm).
    """
    q = np.asarray(q, dtype=float)
    n_cross_v = np.stack([-q[..., VY], q[..., VX], np.zeros_like(q[..., VX])], axis=-1)
    return ball.mass * ball.radius * (ball.alpha * ball.radius * q[..., SPIN] + n_cross_v)
