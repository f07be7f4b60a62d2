"""
The bouncing ball in closed form: bounce times and the state at any time (eq. 15-17, corrected).

The hybrid automaton of Fig. 3 alternates free flight (eq. 1) and grip bounces (eq. 12). Its
run has a closed form, derived here rather than copied from eq. (16-17), which are loose:

* The first impact comes at t_1 = (v_z0 + s_1) / g with impact speed
  s_1 = sqrt(v_z0^2 + 2 g (z_0 - R)) (:func:`~turtle_kick.model.ball.flight.time_to_floor`).
* Bounce k leaves the floor at vertical speed u_k = eps^k s_1, so arc k lasts 2 u_k / g and
  bounce k happens at t_k = t_1 + (2 s_1 / g) eps (1 - eps^(k-1)) / (1 - eps).
* After the first grip bounce the contact point does not slip, and a grip bounce of a ball that
  does not slip leaves its horizontal velocity and spin unchanged: v_h is v_h1 for good (this is
  why eq. 17 only needs the initial state). The horizontal position is piecewise linear:
  p_h(t) = p_h0 + v_h0 t before t_1, p_h(t_1) + v_h1 (t - t_1) after.
* Zeno: the bounce times converge to t_1 + 2 s_1 eps / (g (1 - eps)). The first bounce whose
  rebound speed would fall below ``Ball.rolling_speed`` is the *landing*: from then on the ball
  rolls at z = R with v_h1, slowing at ``Ball.rolling_deceleration`` until it stops
  (:mod:`~turtle_kick.model.ball.rolling`; 0 is the paper's endless roll).

Arc 0 is the flight from the kick to bounce 1; arc k >= 1 follows bounce k. With K the index of
the landing bounce, arcs 1 .. K-1 are flights and arc K is the roll.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from turtle_kick.model.ball import automaton, Ball
from turtle_kick.model.ball.bounce import tangential_bounce
from turtle_kick.model.ball.flight import bounce_spacing, time_to_floor
from turtle_kick.model.ball.rolling import roll_time, rolled
from turtle_kick.model.ball.state import (HORIZONTAL, HORIZONTAL_VELOCITY, POSITION, read_only,
                                          SIZE, VX, VZ, WX, WZ, X, Z)


#: What :meth:`Trajectory._derive` sets, on first use.
_DERIVED = frozenset(('_wz0', '_kick_position', '_kick_velocity', '_kick_spin',
                      'first_impact_time', 'impact_speed', '_first_bounce_point',
                      '_rolling_velocity', '_rolling_spin', '_line_origin', 'landing'))
#: Rows of a long batch that :meth:`Trajectory.state_at` evaluates at once (of 2,048 - 32,768,
#: 8,192 was the fastest here: 5.2 -> 7.6 million states/s on the bench's 100,000 kicks).
_CHUNK = 8192


def landing_bounce(impact_speed, ball: Ball) -> np.ndarray:
    """Index K >= 1 of the first bounce whose rebound eps^K s_1 is below the rolling speed."""
    s1 = np.asarray(impact_speed, dtype=float)
    with np.errstate(divide='ignore', invalid='ignore'):
        bounces_above = np.log(ball.rolling_speed / s1) / np.log(ball.restitution)
    bounces_above = np.where(s1 > 0, bounces_above, -np.inf)
    k = np.floor(np.maximum(bounces_above, 0.0)) + 1.0
    # eps^k s1 >= v_roll exactly at the boundary: floating point may put it one off.
    k = np.where(ball.restitution ** k * s1 >= ball.rolling_speed, k + 1, k)
    return k.astype(np.int64)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """
    Closed-form run of the hybrid automaton (Fig. 3) for a batch of initial states: a value.

    ``q0`` has shape (..., 9) (the batch shape is ``q0.shape[:-1]``; held read-only); every
    per-state quantity below has the batch shape. Times are measured from the kick. The
    questions of :class:`~turtle_kick.model.ball.path.BallPath`; the run's constants are
    derived on first use.
    """

    q0: np.ndarray
    ball: Ball

    def __post_init__(self):
        q0 = np.asarray(self.q0, dtype=float)
        if q0.shape[-1:] != (SIZE,):
            raise ValueError(f'a ball state has 9 components, got shape {q0.shape}')
        if not np.all(np.isfinite(q0)):
            raise ValueError('ball state is not finite')
        object.__setattr__(self, 'q0', read_only(q0))

    def __getattr__(self, name):
        """Derive the run's constants on first use (a long batch's chunks never need them)."""
        if name not in _DERIVED:
            raise AttributeError(f'{type(self).__name__!r} object has no attribute {name!r}')
        self._derive()
        return self.__dict__[name]

    def _derive(self) -> None:
        """Compute the constants of the run: the first impact, bounce 1, the landing."""
        ball = self.ball
        # One contiguous array per component: the batch arithmetic below runs on them.
        x, y, z, vx, vy, vz, wx, wy, wz0 = np.moveaxis(self.q0, -1, 0)
        first_impact_time, impact_speed = time_to_floor(z, vz, ball.radius, ball.gravity)
        first_bounce_point = (x + vx * first_impact_time, y + vy * first_impact_time)
        # Flight changes neither the horizontal velocity nor the spin, so the first bounce acts
        # on them as they were at the kick; later grip bounces keep them (module docstring).
        vx1, vy1, wx1, wy1 = tangential_bounce(vx, vy, wx, wy, ball)
        # The derived constants go around the frozen __setattr__: set once, never changed.
        self.__dict__.update(
            _wz0=wz0, _kick_position=(x, y, z), _kick_velocity=(vx, vy, vz),
            _kick_spin=(wx, wy), first_impact_time=first_impact_time,
            impact_speed=impact_speed, _first_bounce_point=first_bounce_point,
            _rolling_velocity=(vx1, vy1), _rolling_spin=(wx1, wy1),
            # After bounce 1 the horizontal position is a line in t with this intercept.
            _line_origin=tuple(p - v * first_impact_time
                               for p, v in zip(first_bounce_point, (vx1, vy1))),
            landing=landing_bounce(impact_speed, ball))

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.q0.shape[:-1]

    @property
    def first_bounce_point(self) -> np.ndarray:
        """Horizontal position of bounce 1. (..., 2)."""
        return np.stack(self._first_bounce_point, axis=-1)

    @property
    def rolling_velocity(self) -> np.ndarray:
        """Horizontal velocity from bounce 1 on, v_h1. (..., 2)."""
        return np.stack(self._rolling_velocity, axis=-1)

    def _geometric(self, k):
        """eps^k and the time t_k of bounce k from it (valid for 1 <= k <= K)."""
        eps = self.ball.restitution
        power = eps ** k
        return power, self._bounce_time(power)

    def _bounce_time(self, power):
        """t_k = t_1 + c_k s_1 from eps^k."""
        spacing = bounce_spacing(power, self.ball.restitution, self.ball.gravity)
        return self.first_impact_time + spacing * self.impact_speed

    def rebound_speed(self, k) -> np.ndarray:
        """Vertical take-off speed u_k after bounce k (0 from the landing on; v_z0 for k = 0)."""
        k = np.asarray(k)
        u = self.ball.restitution ** k * self.impact_speed
        return np.where(k >= self.landing, 0.0, np.where(k == 0, self._kick_velocity[2], u))

    def bounce_time(self, k) -> np.ndarray:
        """Time t_k of bounce k >= 1 (inf past the landing); 0 for k = 0."""
        k = np.asarray(k)
        _, t_k = self._geometric(k)
        return np.where(k > self.landing, np.inf, np.where(k == 0, 0.0, t_k))

    def arc_duration(self, k) -> np.ndarray:
        """How long arc k lasts (inf for the roll)."""
        k = np.asarray(k)
        flight = 2.0 * self.rebound_speed(k) / self.ball.gravity
        return np.where(k >= self.landing, np.inf,
                        np.where(k == 0, self.first_impact_time, flight))

    def locate(self, t):
        """Arc k at time t (clipped to the landing), with eps^k and t_k (0 for k = 0)."""
        eps = self.ball.restitution
        with np.errstate(divide='ignore', invalid='ignore'):
            zeno = bounce_spacing(0.0, eps, self.ball.gravity) * self.impact_speed
            x = (t - self.first_impact_time) / zeno
            guess = np.floor(np.log1p(-np.minimum(x, 1.0)) / np.log(eps)) + 1.0
        guess = np.where(np.isfinite(guess), guess, self.landing)
        k = np.where(t < self.first_impact_time, 0,
                     np.minimum(guess, self.landing)).astype(np.int64)
        # The logarithm may be one off next to a bounce time: settle on the exact times.
        power, t_k = self._geometric(k)
        late = (k > 0) & (t_k > t)
        k = np.where(late, k - 1, k)
        power = np.where(late, power / eps, power)
        t_k = np.where(late, self._bounce_time(power), t_k)
        t_next = self._bounce_time(power * eps)
        early = (k < self.landing) & (t_next <= t)
        k = np.where(early, k + 1, k)
        power = np.where(early, power * eps, power)
        t_k = np.where(early, t_next, np.where(k == 0, 0.0, t_k))
        return k, power, t_k

    def arc_index(self, t) -> np.ndarray:
        """
        Return the number of bounces at or before time t (the arc the ball is on).

        The number is clipped to the landing.
        """
        return self.locate(np.asarray(t, dtype=float))[0]

    def arc_state(self, k, tau) -> np.ndarray:
        """
        Return the state at time tau after bounce k (after the kick for k = 0).

        Corrected eq. (17). (..., 9).
        """
        k = np.minimum(np.asarray(k), self.landing)
        power, t_k = self._geometric(k)
        return self.state_on_arc(k, power, np.where(k == 0, 0.0, t_k),
                                 np.asarray(tau, dtype=float))

    def state_on_arc(self, k, power, t_k, tau) -> np.ndarray:
        """State at tau after t_k on arc k, given eps^k (from :meth:`locate`). (..., 9)."""
        ball = self.ball
        shape = np.broadcast_shapes(self.batch_shape, k.shape, tau.shape)
        kicked = k == 0
        rolling = k >= self.landing
        u = np.where(rolling, 0.0,
                     np.where(kicked, self._kick_velocity[2], power * self.impact_speed))
        t = t_k + tau
        base = np.where(kicked, self._kick_position[2], ball.radius)
        out = np.empty((SIZE,) + shape)
        if ball.rolling_deceleration > 0:                     # the roll slows (module doc)
            roll_time, factor = rolled(np.hypot(*self._rolling_velocity),
                                       ball.rolling_deceleration, tau)
            t = np.where(rolling, t_k + roll_time, t)
            factor = np.where(rolling, factor, 1.0)
        else:
            factor = 1.0
        for axis in (0, 1):
            out[VX + axis] = np.where(kicked, self._kick_velocity[axis],
                                      self._rolling_velocity[axis])
            out[X + axis] = (np.where(kicked, self._kick_position[axis], self._line_origin[axis])
                             + out[VX + axis] * t)
            out[VX + axis] *= factor
            out[WX + axis] = np.where(kicked, self._kick_spin[axis],
                                      self._rolling_spin[axis] * factor)
        out[Z] = np.where(rolling, ball.radius, base + (u - 0.5 * ball.gravity * tau) * tau)
        out[VZ] = np.where(rolling, 0.0, u - ball.gravity * tau)
        spin_z = ball.spin_z_restitution
        out[WZ] = self._wz0 * (power if spin_z == ball.restitution else spin_z ** k)
        return np.moveaxis(out, 0, -1)

    def state_at(self, t) -> np.ndarray:
        """
        Return the state at time t >= 0 after the kick; t broadcasts against the batch. (..., 9).

        A long flat batch with one time per state runs in chunks of ``_CHUNK`` rows, so that
        the ~150 passes over the batch stay in the cache (the same numbers).
        """
        t = np.asarray(t, dtype=float)
        if np.any(t < 0):
            raise ValueError('times must be >= 0 (measured from the kick)')
        rows = self.q0.shape[0] if self.q0.ndim == 2 else 0
        if rows > 2 * _CHUNK and t.shape in ((), (rows,)):
            t = np.broadcast_to(t, (rows,))
            out = np.empty((rows, SIZE))
            for start in range(0, rows, _CHUNK):
                part = slice(start, start + _CHUNK)
                out[part] = Trajectory(self.q0[part], self.ball).state_at(t[part])
            return out
        k, power, t_k = self.locate(t)
        return self.state_on_arc(k, power, t_k, t - t_k)

    def states_at(self, times, interpolate: bool = False) -> np.ndarray:
        """
        Return the states at each of the times (M,) for every state of the batch: (..., M, 9).

        ``interpolate`` is :class:`~turtle_kick.model.air.trajectory.AirPath`'s
        option; the closed form is exact either way.
        """
        return Trajectory(self.q0[..., None, :], self.ball).state_at(
            np.asarray(times, dtype=float))

    def apex(self, k) -> tuple[np.ndarray, np.ndarray]:
        """Time and centre height of the highest point of arc k (its start if it only falls)."""
        k = np.asarray(k)
        u = np.maximum(self.rebound_speed(k), 0.0)
        rise = u / self.ball.gravity
        start = self.bounce_time(k)
        height = (np.where(k == 0, self._kick_position[2], self.ball.radius)
                  + u * u / (2 * self.ball.gravity))
        return start + rise, height

    def plane_crossing(self, point, normal) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the first time the ball centre reaches a vertical plane, and the state then.

        The plane goes through ``point`` (..., 3) with the horizontal ``normal`` (..., 3), both
        broadcasting against the batch (one plane, or one per path); the crossing is where
        n . (p - point) rises through 0 (the ball already beyond it crosses at t = 0).
        ((...), (..., 9)); inf and NaN where never. Closed form: the horizontal motion is
        linear before and after bounce 1, until the roll slows it (from the landing on).
        """
        point = np.asarray(point, dtype=float)
        normal = np.asarray(normal, dtype=float)[..., HORIZONTAL]
        normal = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
        p0 = self.q0[..., HORIZONTAL] - point[..., HORIZONTAL]
        t1 = self.first_impact_time
        with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
            rate0 = np.sum(self.q0[..., HORIZONTAL_VELOCITY] * normal, -1)
            gap0 = -np.sum(p0 * normal, -1)
            t_before = np.where(gap0 <= 0, 0.0, np.where(rate0 > 0, gap0 / rate0, np.inf))
            rate1 = np.sum(self.rolling_velocity * normal, -1)
            gap1 = -np.sum((self.first_bounce_point - point[..., HORIZONTAL]) * normal, -1)
            t_after = np.where(gap1 <= 0, t1, np.where(rate1 > 0, t1 + gap1 / rate1, np.inf))
            if self.ball.rolling_deceleration > 0:            # the roll slows (module doc)
                landed = self.bounce_time(self.landing)
                roll = roll_time(np.hypot(*self._rolling_velocity),
                                 self.ball.rolling_deceleration, t_after - landed)
                t_after = np.where(t_after > landed, landed + roll, t_after)
        t = np.where(t_before <= t1, t_before, t_after)
        state = self.state_at(np.where(np.isfinite(t), t, 0.0))
        return t, np.where(np.isfinite(t)[..., None], state, np.nan)

    def bounce_events(self, until: float = np.inf) -> automaton.BounceEvents:
        """Return the bounces up to ``until`` and the landing (the automaton run, eq. 12)."""
        return automaton.simulate(self.q0, self.ball, until=until)


def position_after_bounces(q0, k, tau, ball: Ball) -> np.ndarray:
    """Ball position tau after bounce k as a function of the initial state only (eq. 17)."""
    return Trajectory(q0, ball).arc_state(k, tau)[..., POSITION]
