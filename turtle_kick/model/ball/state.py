"""
The ball state q = [x y z vx vy vz wx wy wz] (paper eq. 1): its parts by name.

A state is a 9-vector, a batch of states an array (..., 9): position (3), velocity (3) and
spin (3) in base_link, the last axis indexed with the names below (``q[..., VZ]``,
``q[..., POSITION]``) instead of bare numbers.
"""
from __future__ import annotations

import math

import numpy as np

#: Number of components of a state.
SIZE = 9
#: Components.
X, Y, Z, VX, VY, VZ, WX, WY, WZ = range(SIZE)
#: Parts: position, velocity and spin (3 each).
POSITION, VELOCITY, SPIN = slice(X, Z + 1), slice(VX, VZ + 1), slice(WX, WZ + 1)
#: Horizontal parts: position, velocity and spin on the floor's plane (2 each).
HORIZONTAL, HORIZONTAL_VELOCITY = slice(X, Y + 1), slice(VX, VY + 1)
HORIZONTAL_SPIN = slice(WX, WY + 1)


def turned(q, yaw: float) -> tuple:
    """
    Return one state (9 floats) turned by ``yaw`` [rad] about the z axis through the origin.

    Position, velocity and spin alike (a turn of the robot about its centre turns its kick);
    :func:`~turtle_kick.model.map.inversion.rotate` is the same for batches (tested equal).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    x, y, z, vx, vy, vz, wx, wy, wz = q
    return (c * x - s * y, s * x + c * y, z, c * vx - s * vy, s * vx + c * vy, vz,
            c * wx - s * wy, s * wx + c * wy, wz)


def read_only(array) -> np.ndarray:
    """Return a read-only view of an array: what a path holds (the caller's array is untouched)."""
    view = np.asarray(array).view()
    view.flags.writeable = False
    return view
