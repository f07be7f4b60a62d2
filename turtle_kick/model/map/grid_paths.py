"""
A fixed batch of paths met by many targets: the inverter's grid, with the per-path part done once.

:func:`~turtle_kick.model.map.inversion.path_at_range` on the inverter's grid (861 states) is
about 40 numpy passes, most of them over quantities that do not depend on the target: the
first impact (eq. 15), the bounce point and the velocity after the grip bounce (eq. 12-14), and
the coefficients of the range equations |p + v s|^2 = r^2. :class:`GridPaths` computes those
once per reduced map and leaves ~20 passes per target. The closed form is the airless one
(section II); it agrees with ``path_at_range`` wherever the path starts inside the target's
range (tested), and calls a path that starts outside it invalid.
"""
from __future__ import annotations

import numpy as np
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.bounce import tangential_bounce
from turtle_kick.model.ball.flight import bounce_spacing, time_to_floor


class GridPaths:
    """Height errors at a target's range of the paths from fixed states (N, 9), on arc k."""

    def __init__(self, states, ball: Ball):
        q = np.asarray(states, dtype=float)
        x, y, z, vx, vy, vz, wx, wy = (np.ascontiguousarray(q[:, i]) for i in range(8))
        self.ball = ball
        self.z, self.vz = z, vz
        self.t1, self.s1 = time_to_floor(z, vz, ball.radius, ball.gravity)
        # Flight: |p + v s|^2 = r^2 is a s^2 + b s + (c - r^2) = 0, a > 0.
        self._flight = self._range_terms(x, y, vx, vy)
        vx1, vy1, _, _ = tangential_bounce(vx, vy, wx, wy, ball)
        bx, by = x + vx * self.t1, y + vy * self.t1
        self._after_bounce = self._range_terms(bx, by, vx1, vy1)

    @staticmethod
    def _range_terms(x, y, vx, vy):
        a = vx * vx + vy * vy
        b = 2.0 * (x * vx + y * vy)
        start_sq = x * x + y * y
        return (b * b, -b / (2.0 * a), 1.0 / (4.0 * a * a), 1.0 / a, start_sq,
                float(start_sq.max(initial=-np.inf)))

    @staticmethod
    def _crossing(terms, range_sq):
        """Time to reach the range from inside it (the later root); nan from outside."""
        b_sq, middle, inverse_4a_sq, inverse_a, start_sq, farthest_sq = terms
        gap = start_sq - range_sq                            # < 0 inside the range

        def later_root():
            return middle + np.sqrt((b_sq - 4.0 * gap / inverse_a) * inverse_4a_sq)

        if range_sq > farthest_sq:     # all inside: b^2 - 4 a gap > 0, the root is real
            return later_root()
        with np.errstate(invalid='ignore'):
            root = later_root()
        return np.where(gap < 0, root, np.nan)

    def height_error(self, target, bounces: int):
        """``(height_error, valid)`` (N,) as ``path_at_range`` gives them for ``target`` (3,)."""
        ball = self.ball
        g, eps = ball.gravity, ball.restitution
        range_sq = float(target[0]) ** 2 + float(target[1]) ** 2
        before = self._crossing(self._flight, range_sq)
        if bounces == 0:
            error = self.z + (self.vz - 0.5 * g * before) * before - float(target[2])
            return error, before <= self.t1
        sigma = self._crossing(self._after_bounce, range_sq)
        power = eps ** bounces
        spacing = bounce_spacing(power, eps, g)             # t_k = t_1 + spacing s_1
        rebound = power * self.s1
        tau = sigma - spacing * self.s1
        error = ball.radius + (rebound - 0.5 * g * tau) * tau - float(target[2])
        with np.errstate(invalid='ignore'):
            valid = ((before > self.t1) & (tau >= 0) & (tau < 2.0 * rebound / g)
                     & (rebound >= ball.rolling_speed))
        return error, valid
