"""Free flight of the ball under gravity alone (paper eq. 1 and its solution, eq. 15)."""
from __future__ import annotations

import numpy as np
from turtle_kick.model.ball.state import POSITION, SIZE, VELOCITY, VZ, Z


def propagate(q, t, gravity: float) -> np.ndarray:
    """
    State after a free flight of duration ``t`` (eq. 1 integrated; spin is constant).

    ``q`` has shape (..., 9); ``t`` broadcasts against ``q.shape[:-1]``. Returns (..., 9).
    """
    q = np.asarray(q, dtype=float)
    t = np.asarray(t, dtype=float)
    shape = np.broadcast_shapes(q.shape[:-1], t.shape)
    out = np.empty(shape + (SIZE,))
    out[...] = q
    out[..., POSITION] += q[..., VELOCITY] * t[..., None]
    out[..., Z] -= 0.5 * gravity * t * t
    out[..., VZ] -= gravity * t
    return out


def time_to_floor(z, vz, radius: float, gravity: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the time until the ball centre comes down to z = R_b, and its impact speed there.

    The ball centre is at height ``z``, moving up at ``vz``. Solves z + vz t - g t^2 / 2 = R_b
    for its later root, so a ball on the floor moving up returns 2 vz / g. Returns
    ``(t, speed)`` of the broadcast shape; speed >= 0. Raises ValueError for a ball below the
    floor (z < R_b).
    """
    height = np.asarray(z, dtype=float) - radius
    if np.any(height < -1e-12 * max(radius, 1.0)):
        raise ValueError('ball centre below the floor (z < R_b)')
    return fall_time(np.maximum(height, 0.0), vz, gravity)


def fall_time(height, vz, gravity: float, sqrt=np.sqrt):
    """
    Return (t, s): the later root t of height + vz t - g t^2 / 2 = 0, and the speed s there.

    The one definition of the vacuum time to the floor, on floats (pass ``math.sqrt``) or
    arrays; ``height`` >= 0 is the ball centre's above z = R_b.
    """
    speed = sqrt(vz * vz + 2.0 * gravity * height)
    return (vz + speed) / gravity, speed


def bounce_spacing(power, restitution: float, gravity: float):
    """
    Return c_k = 2 (eps - eps^k) / (g (1 - eps)) of the bounce times t_k = t_1 + c_k s_1.

    The one definition of the grip bounces' times, from ``power`` = eps^k (floats or arrays;
    eps^0 = 1 gives bounce 1, 0 the Zeno limit); s_1 is the first impact speed.
    """
    return 2.0 * (restitution - power) / (gravity * (1.0 - restitution))
