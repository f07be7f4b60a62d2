"""
Inputs that put the ball through a target: the inverse of the static map (paper eq. 23).

With the ball offset and capacitor voltage measured, the map reduces to q0(d, theta) of the duty
cycle d and lever angle theta (eq. 25, :meth:`StaticMap.reduce`). The robot can also turn: a turn
by psi about its centre rotates the whole path, so a path reaches the target if its horizontal
distance from the robot centre equals the target's range r while its height equals the target's,
on arc k; psi then lines the two up. That leaves two unknowns and one condition, and the paper's
rule for the free variable (section V-B) closes the system through v_z0, which decides the
height of the arc (apex shot, or the lowest-speed one; see :mod:`turtle_kick.model.ball.aim`).

Two routes:

* ``paper``: the desired q0* from :func:`~turtle_kick.model.ball.aim.aim` (with an assumed spin),
  then argmin over U of L = |v_h(u)| - |v_h*|)^2 + (v_z(u) - v_z*)^2 (eq. 23), Gauss-Newton with
  the map's analytic Jacobian.
* ``direct`` (default): v_z0(u) = v_z0* and the height error at the target's range e(u) = 0,
  solved by Newton on the path itself. It uses the spin and sideways velocity the kicker really
  gives (the kicker couples speed and spin, section II-C), so it hits where the paper's route,
  which must assume a spin, misses after a bounce.

Both start from the best point of a grid over (d, theta) evaluated once per reduced map, and
flag a solution that sits on a bound of U.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.aim import aim, AimLimits
from turtle_kick.model.ball.bounce import tangential_bounce
from turtle_kick.model.ball.flight import time_to_floor
from turtle_kick.model.ball.geometry import first_root_after
from turtle_kick.model.map.air_range import air_path_at_range
from turtle_kick.model.map.static_map import ReducedMap

ROUTES = ('direct', 'paper')
#: Steps of the finite differences of the path with respect to q0 (position, velocity, spin).
_Q_STEPS = np.array([1e-6] * 3 + [1e-6] * 3 + [1e-4] * 3)
#: A path this close to the target [m] counts as through it.
_HIT = 2e-4
#: Weight [s] that makes a launch-speed error comparable to a miss in metres.
_VZ_WEIGHT = 0.1
#: A Newton step longer than this share of the box counts as ill-conditioned.
_MAX_STEP = 0.1


@dataclass(frozen=True)
class Solution:
    """
    Robot inputs for one target and what the map predicts they do.

    ``ball_state`` is q0 in base_link after the robot has turned by ``aim_yaw``; ``miss`` [m]
    the predicted distance from the target in the vertical plane at its range; ``on_bound``
    names the inputs that sit on a bound of U.
    """

    duty_cycle: float
    lever_angle: float
    aim_yaw: float
    ball_state: np.ndarray
    time_of_arrival: float
    miss: float
    on_bound: tuple[str, ...]
    route: str


def rotate(q, yaw):
    """States (..., 9) turned by ``yaw`` about the z axis through the robot centre."""
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.array(q, dtype=float, copy=True)
    for first in (0, 3, 6):
        x, y = out[..., first].copy(), out[..., first + 1].copy()
        out[..., first], out[..., first + 1] = c * x - s * y, s * x + c * y
    return out


def path_at_range(q0, target, bounces: int, ball: Ball):
    """
    Where paths (..., 9) meet the target's range from the robot centre, if on arc ``bounces``.

    Returns ``(height_error, yaw, time, valid)``: the ball's height there minus the target's,
    the turn that lines the crossing up with the target, the time, and whether the crossing
    exists and lies on arc ``bounces``. The planner's inner loop: it works on the state's
    components and only the arc asked for, with the closed form of
    :mod:`turtle_kick.model.ball.trajectory` (tested against it).
    """
    if ball.in_air:                                   # no closed form: integrate (issue 10)
        return air_path_at_range(q0, target, bounces, ball)
    q0 = np.asarray(q0, dtype=float)
    x, y, z, vx, vy, vz, wx, wy, _ = np.moveaxis(q0, -1, 0)
    g, eps = ball.gravity, ball.restitution
    target_range = np.hypot(target[0], target[1])
    t1, s1 = time_to_floor(z, vz, ball.radius, g)
    before = first_root_after(vx * vx + vy * vy, 2 * (x * vx + y * vy),
                              x * x + y * y - target_range ** 2, 0.0)
    if bounces == 0:
        t = before
        valid = before <= t1
        height = z + (vz - 0.5 * g * t) * t
        px, py = x + vx * t, y + vy * t
    else:
        vx1, vy1, _, _ = tangential_bounce(vx, vy, wx, wy, ball)
        bx, by = x + vx * t1, y + vy * t1
        t = t1 + first_root_after(vx1 * vx1 + vy1 * vy1, 2 * (bx * vx1 + by * vy1),
                                  bx * bx + by * by - target_range ** 2, 0.0)
        rebound = eps ** bounces * s1
        start = t1 + 2 * s1 / (g * (1 - eps)) * (eps - eps ** bounces)        # t_k
        tau = t - start
        valid = (before > t1) & (tau >= 0) & (tau < 2 * rebound / g) & (rebound >= ball.rolling_speed)
        height = ball.radius + (rebound - 0.5 * g * tau) * tau
        px, py = bx + vx1 * (t - t1), by + vy1 * (t - t1)
    valid = valid & np.isfinite(t)
    yaw = np.arctan2(target[1], target[0]) - np.arctan2(py, px)
    return height - target[2], (yaw + np.pi) % (2 * np.pi) - np.pi, t, valid


class Inverter:
    """Eq. (23) for one reduced map: target -> (duty cycle, lever angle, yaw)."""

    def __init__(self, reduced: ReducedMap, ball: Ball, limits: AimLimits = AimLimits(),
                 grid: tuple[int, int] = (41, 21), reserve: tuple[float, float] = (0.0, 0.0)):
        """
        ``reserve``: how far the first step keeps (duty cycle, lever angle) from the box's
        upper duty bound and from both lever bounds, so the second step can still make up for
        a lever that settles off its command or a low capacitor.
        """
        self.reduced, self.ball, self.limits = reduced, ball, limits
        self._full_box = (reduced.lower, reduced.upper)
        self._first_step_box = (reduced.lower + [0.0, reserve[1]], reduced.upper - np.asarray(reserve))
        duty = np.linspace(reduced.lower[0], reduced.upper[0], grid[0])
        lever = np.linspace(reduced.lower[1], reduced.upper[1], grid[1])
        self.grid_inputs = np.stack(np.meshgrid(duty, lever, indexing='ij'), -1).reshape(-1, 2)
        self.grid_states = reduced.predict(self.grid_inputs)
        self._grid_speed_h = np.hypot(self.grid_states[:, 3], self.grid_states[:, 4])
        self._span = reduced.upper - reduced.lower

    @staticmethod
    def _clip(u, box):
        return np.clip(u, *box)

    @staticmethod
    def _on_bound(u, box) -> tuple[str, ...]:
        names = ('duty_cycle', 'lever_angle')
        lower, upper = box
        span = upper - lower
        at = (np.abs(u - lower) < 1e-6 * span) | (np.abs(u - upper) < 1e-6 * span)
        return tuple(name for name, flag in zip(names, at) if flag)

    def desired_state(self, target, bounces: int, spin=(0.0, 0.0, 0.0)):
        """q0* of the paper's route: :func:`aim` from the ball's position turned to face the target."""
        ball_range = np.hypot(*self.grid_states[0, 0:2])
        heading = np.arctan2(target[1], target[0])
        start = ball_range * np.array([np.cos(heading), np.sin(heading)])
        # Without air: v_z0* only picks the arc, and the airless aim is cheap (issue 10).
        return aim(np.asarray(target, dtype=float), self.ball.airless(), self.limits, bounces,
                   start, spin)

    def _paper_cost(self, desired):
        """L of eq. (23) over the grid: the horizontal and vertical launch speed errors."""
        want_h, want_z = np.hypot(desired[3], desired[4]), desired[5]
        return (self._grid_speed_h - want_h) ** 2 + (self.grid_states[:, 5] - want_z) ** 2

    def _paper_solve(self, desired, box):
        want_h, want_z = np.hypot(desired[3], desired[4]), desired[5]
        u = self.grid_inputs[np.argmin(self._paper_cost(desired))]
        for _ in range(8):                                   # Gauss-Newton on L (eq. 23)
            q, jac = self.reduced.predict(u), self.reduced.jacobian(u)
            speed_h = np.hypot(q[3], q[4])
            residual = np.array([speed_h - want_h, q[5] - want_z])
            rows = np.stack([(q[3] * jac[3] + q[4] * jac[4]) / speed_h, jac[5]])
            step = np.linalg.lstsq(rows, -residual, rcond=None)[0]
            u = self._clip(u + step, box)
            if np.max(np.abs(step)) < 1e-7:
                break
        return u

    def _error_and_gradient(self, u, target, bounces):
        """
        e(u), de/du (chain rule: finite differences of the path in q0, the map's analytic
        Jacobian) and the map's q0 and Jacobian; None if the path misses arc k.
        """
        q, jac = self.reduced.predict(u), self.reduced.jacobian(u)
        error, _, _, valid = path_at_range(np.vstack([q, q + np.diag(_Q_STEPS)]), target,
                                           bounces, self.ball)
        if not valid[0]:
            return None
        return error[0], (error[1:] - error[0]) / _Q_STEPS @ jac, q, jac

    def _start(self, desired, target, bounces, box):
        """The grid point nearest to solving the direct route's equations, on arc k."""
        error, _, _, valid = path_at_range(self.grid_states, target, bounces, self.ball)
        inside = np.all((self.grid_inputs >= box[0]) & (self.grid_inputs <= box[1]), axis=1)
        valid = valid & inside
        if not valid.any():
            return None
        cost = error ** 2 + (_VZ_WEIGHT * (self.grid_states[:, 5] - desired[5])) ** 2
        return self.grid_inputs[np.argmin(np.where(valid, cost, np.inf))]

    def _direct_solve(self, u, target, bounces: int, want_z: float, box):
        """
        Newton on r(u) = [e(u), T (v_z0(u) - v_z0*)], T = 0.1 s, with a backtracking line
        search that keeps the path on arc k; where it runs into a bound of U, Newton on e alone
        along the input that is still free. Returns u or None.
        """
        free = None                                          # both inputs free

        def residual(found, u):
            error, gradient, q, jac = found
            if free is None:
                return (np.array([error, _VZ_WEIGHT * (q[5] - want_z)]),
                        np.stack([gradient, _VZ_WEIGHT * jac[5]]))
            return np.array([error]), gradient[None, free:free + 1]

        found = self._error_and_gradient(u, target, bounces)
        if found is None:
            return None
        for _ in range(20):
            r, rows = residual(found, u)
            # Only the miss matters for accuracy; v_z0 just picks the arc: 5 cm/s moves its
            # apex by about 2 cm.
            if abs(r[0]) < _HIT and (free is not None or abs(r[1]) < _VZ_WEIGHT * 0.05):
                return u
            step = np.linalg.lstsq(rows, -r, rcond=None)[0]
            if free is not None:
                step = np.eye(2)[free] * step[0]
            elif np.max(np.abs(step) / self._span) > _MAX_STEP:
                # The two conditions are nearly parallel here: a full step would throw u across
                # the box to move v_z0 a little. Hit first: the shortest step that zeroes e.
                step = np.linalg.lstsq(rows[:1], -r[:1], rcond=None)[0]
            target_step = u + step
            if free is None and np.any(self._clip(target_step, box) != target_step):
                free = int(np.argmin(self._clip(target_step, box) != target_step))
                continue
            for _ in range(8):                               # backtracking
                trial = self._clip(u + step, box)
                trial_found = self._error_and_gradient(trial, target, bounces)
                if trial_found is not None and np.linalg.norm(residual(trial_found, trial)[0]) < np.linalg.norm(r):
                    u, found = trial, trial_found
                    break
                step = step / 2
            else:
                return u
        return u

    def solve_duty(self, lever_angle: float, target, bounces: int, duty_cycle: float):
        """
        The second step of a shot: the duty cycle for a lever angle that is now fixed, over
        the whole box.
        """
        box = self._full_box
        u = self._clip(np.array([duty_cycle, lever_angle]), box)
        for _ in range(10):                                  # Newton on e(d)
            found = self._error_and_gradient(u, target, bounces)
            if found is None or abs(found[0]) < _HIT or found[1][0] == 0:
                break
            u = self._clip(np.array([u[0] - found[0] / found[1][0], u[1]]), box)
        return self.evaluate(u, target, bounces, 'direct')

    def evaluate(self, u, target, bounces: int, route: str, box=None) -> Solution | None:
        """
        What inputs u do to the ball; None if the path never reaches the target on arc k.
        ``box`` is the one u was solved in (default: the whole map), for ``on_bound``.
        """
        q = self.reduced.predict(u)
        error, yaw, t, valid = path_at_range(q, target, bounces, self.ball)
        if not valid:
            return None
        return Solution(float(u[0]), float(u[1]), float(yaw), rotate(q, yaw), float(t),
                        float(abs(error)), self._on_bound(u, self._full_box if box is None else box), route)

    def solve(self, target, bounces: int = 0, route: str = 'direct', spin=(0.0, 0.0, 0.0)):
        """
        Inputs for ``target`` (3,) in base_link after ``bounces`` bounces.

        Returns ``(solution, reason)``: a :class:`Solution` (None when unreachable) and why not.
        ``spin`` is the spin the paper's route assumes for q0*.
        """
        if route not in ROUTES:
            raise ValueError(f'route must be one of {ROUTES}')
        box = self._first_step_box
        target = np.asarray(target, dtype=float)
        desired = self.desired_state(target, bounces, spin)
        if not desired.reachable:
            return None, desired.reason
        if route == 'paper':
            u = self._paper_solve(desired.ball_state, box)
        else:
            u = self._start(desired.ball_state, target, bounces, box)
            if u is not None:
                u = self._direct_solve(u, target, bounces, desired.ball_state[5], box)
        solution = None if u is None else self.evaluate(u, target, bounces, route, box)
        if solution is None:
            return None, f'no input in U reaches the target after {bounces} bounce(s)'
        return solution, ''
