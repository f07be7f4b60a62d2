"""
The rolling ball: constant rolling-resistance deceleration until it stops (doc/air.md).

The paper's ball rolls on forever after its landing (Fig. 3). On a real field it slows at a
roughly constant ``rolling_deceleration`` a (FIFA's ball-roll test; ``config/ball.yaml``): a ball
that starts rolling at speed v stops after v / a, having rolled v^2 / (2 a).
"""
from __future__ import annotations

import numpy as np


def rolled(speed, deceleration: float, tau):
    """
    Effective time and speed factor of a roll that started at ``speed`` tau ago.

    The ball has moved ``v_start * effective_time`` along its direction and now moves at
    ``v_start * factor``: effective_time = tau_s - a tau_s^2 / (2 v), factor = 1 - a tau_s / v
    with tau_s = min(tau, v / a). Without deceleration they are (tau, 1) exactly.
    """
    tau = np.asarray(tau, dtype=float)
    if deceleration == 0:
        return tau, np.ones_like(tau)
    speed = np.asarray(speed, dtype=float)
    rate = deceleration / np.maximum(speed, 1e-300)               # 1 / stopping time
    moving = np.minimum(tau, 1.0 / rate)
    return moving - 0.5 * rate * moving * moving, 1.0 - rate * moving


def roll_time(speed, deceleration: float, effective):
    """
    Time tau after the roll's start at which :func:`rolled`'s effective time reaches ``effective``.

    The inverse of effective = tau - a tau^2 / (2 v) on the rolling part, tau = 2 e / (1 +
    sqrt(1 - 2 a e / v)); inf beyond the stop (e > v / (2 a)), e itself without deceleration.
    """
    effective = np.asarray(effective, dtype=float)
    if deceleration == 0:
        return effective
    rate = deceleration / np.maximum(np.asarray(speed, dtype=float), 1e-300)
    with np.errstate(invalid='ignore'):
        root = np.sqrt(1.0 - 2.0 * rate * effective)
    return np.where(root >= 0, 2.0 * effective / (1.0 + root), np.inf)
