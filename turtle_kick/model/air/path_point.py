"""
One path in real air at a target's range, in plain floats: the planner's air evaluation.

:func:`~turtle_kick.model.map.air_range.air_path_at_range` integrates batches with
:class:`~turtle_kick.model.air.trajectory.AirTrajectory` (8th order, ~1e-6 m); on one state
its numpy calls cost ~10 ms. :func:`air_range_point` answers the same question for one state in
~0.03 ms: the classic fourth-order Runge-Kutta scheme on v' = a(v, t) (the force law
:func:`~turtle_kick.model.air.forces.force_law`, bound once per call) with the position by the
same quadrature, in equal steps of at most ``max_step`` up to an estimate of the event (the
floor, or the target's range), then Newton's method on the event with one more step of the
scheme if it is far and a third-order Taylor step onto it. The drag time scale 1 / (k C_d |v|)
~ 3 s is long against a ~1 s flight, so a few steps keep it within 0.1 mm of ``AirTrajectory``
(tested). The bounce is the grip-slip one
(:func:`~turtle_kick.model.ball.bounce.friction_bounce_velocity_and_spin`), the spin decays
from each arc's start as in ``AirTrajectory`` (and not without air), and a ball that lands
(rolls) at or before bounce k never meets the range on arc k (as ``air_path_at_range``).
The flight up to arc k does not depend on the target (:func:`arc_start`): a batch of targets
on the same paths shares it. The Runge-Kutta step is :mod:`~turtle_kick.model.air.flight`'s
scheme in floats (a property test holds them equal to 1e-12 m).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from turtle_kick.model.air.forces import force_law, spin_axis_and_rate
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.bounce import friction_bounce_velocity_and_spin
from turtle_kick.model.ball.flight import fall_time
from turtle_kick.model.ball.geometry import wrap_angle

#: Longest step [s] of the classic Runge-Kutta scheme, here and in
#: :mod:`~turtle_kick.model.air.flight`: up to 0.05 mm off after 0.6 s at 14 m/s with 60 rad/s
#: of spin (0.4 um with 0.1 s steps), against a camera's 15 mm of noise; fourth order in the step.
MAX_STEP = 0.2
#: A Newton correction of the event time longer than this [s] takes a step of the scheme.
_TAYLOR_REACH = 0.02
#: Height [m] above the floor at t from which :func:`path_state` trusts the flight straight to t:
#: within 1e-6 s of a landing it and the flight to the floor (other steps, then Newton on the
#: floor) may disagree on which arc holds t; this keeps their answers the same to the bit.
_LANDING_MARGIN = 1e-4


class RangePoint(NamedTuple):
    """Where one path meets the target's range: the contract of ``air_path_at_range``."""

    height_error: float
    yaw: float
    time: float
    valid: bool
    vertical_velocity: float = math.nan     # of the ball there [m/s]: 0 at an arc's apex


def _if(condition, a, b):
    return a if condition else b


class _Arc:
    """One flight arc from (t0, p, v) with the spin w, integrated in floats by ball's law."""

    def __init__(self, t0, p, v, w, ball: Ball, law=None, a=None):
        self.ball, self.t0, self.law = ball, t0, law or force_law(ball, math.exp, math.sqrt)
        self.axis, self.rate = spin_axis_and_rate(*w, math.sqrt)
        # What a step reads, looked up once: the laws, the spin axis and rate, the start.
        self._step_terms = (self.law.acceleration, self.law.spin_decay, *self.axis, self.rate,
                            t0)
        self.w = w
        self.t, self.p, self.v = t0, p, v
        self.a = self._accel(t0, v) if a is None else a     # a: known from an equal arc
        self.a_before, self.h = self.a, 0.0
        self.jerk = (0.0, 0.0, 0.0)
        self._gravity = None if ball.in_air else ball.gravity

    def _accel(self, t, v):
        """Return :func:`~turtle_kick.model.air.forces.acceleration` at velocity v, time t."""
        return self.law.acceleration(*v, *self.axis, self.rate * self.law.spin_decay(t - self.t0))

    def step(self, h):
        """Advance by h with the classic Runge-Kutta scheme."""
        t, (px, py, pz), (vx, vy, vz), k1 = self.t, self.p, self.v, self.a
        if self._gravity is not None:
            # Without air the force is gravity alone, for which the scheme is exact: its
            # answer in closed form (a property test holds the two equal to 1e-12 m).
            g = self._gravity
            self.p = (px + h * vx, py + h * vy, pz + h * (vz - 0.5 * g * h))
            self.v, self.t, self.a_before, self.h = (vx, vy, vz - g * h), t + h, k1, h
            return
        accel, decay, ex, ey, ez, rate, t0 = self._step_terms
        since, half = t - t0, 0.5 * h
        middle, end = rate * decay(since + half), rate * decay(since + h)
        ax, ay, az = k1                                      # the stages in components
        v2x, v2y, v2z = vx + half * ax, vy + half * ay, vz + half * az
        bx, by, bz = accel(v2x, v2y, v2z, ex, ey, ez, middle)
        v3x, v3y, v3z = vx + half * bx, vy + half * by, vz + half * bz
        cx, cy, cz = accel(v3x, v3y, v3z, ex, ey, ez, middle)
        v4x, v4y, v4z = vx + h * cx, vy + h * cy, vz + h * cz
        dx, dy, dz = accel(v4x, v4y, v4z, ex, ey, ez, end)
        sixth = h / 6.0
        self.p = (px + sixth * (vx + 2.0 * (v2x + v3x) + v4x),
                  py + sixth * (vy + 2.0 * (v2y + v3y) + v4y),
                  pz + sixth * (vz + 2.0 * (v2z + v3z) + v4z))
        vx = vx + sixth * (ax + 2.0 * (bx + cx) + dx)
        vy = vy + sixth * (ay + 2.0 * (by + cy) + dy)
        vz = vz + sixth * (az + 2.0 * (bz + cz) + dz)
        self.v, self.t, self.a_before, self.h = (vx, vy, vz), t + h, k1, h
        self.a = accel(vx, vy, vz, ex, ey, ez, end)

    def run(self, duration, max_step) -> float:
        """
        Advance by ``duration`` in equal steps of at most ``max_step``.

        Returns the highest vertical acceleration at the steps' ends (and the start).
        """
        highest = self.a[2]
        if duration <= 0:
            return highest
        steps = max(1, math.ceil(duration / max_step))
        h = duration / steps
        for _ in range(steps):
            self.step(h)
            if self.a[2] > highest:
                highest = self.a[2]
        return highest

    def taylor(self, dt):
        """Return (p, v) a short dt on: third order, the jerk from the last step's ends."""
        (ax, ay, az), (px, py, pz), (vx, vy, vz), (jx, jy, jz) = self.a, self.p, self.v, self.jerk
        half, sixth = 0.5 * dt, dt / 6.0
        return ((px + dt * (vx + dt * (0.5 * ax + sixth * jx)),
                 py + dt * (vy + dt * (0.5 * ay + sixth * jy)),
                 pz + dt * (vz + dt * (0.5 * az + sixth * jz))),
                (vx + dt * (ax + half * jx), vy + dt * (ay + half * jy),
                 vz + dt * (az + half * jz)))

    def settle(self, residual):
        """
        Put the arc on the zero of ``residual(p, v) -> (value, rate)``.

        Newton's method: a step of the scheme while the correction is long, then Newton on the
        Taylor polynomial (no more force evaluations) and one Taylor step onto the zero.
        """
        for _ in range(4):
            value, rate = residual(self.p, self.v)
            dt = -value / rate if rate != 0 else 0.0
            if abs(dt) <= _TAYLOR_REACH:
                break
            self.step(dt)
        if self.h:
            (ax, ay, az), (bx, by, bz), h = self.a, self.a_before, self.h
            self.jerk = ((ax - bx) / h, (ay - by) / h, (az - bz) / h)
        for _ in range(3):
            value, rate = residual(*self.taylor(dt))
            dt -= value / rate if rate != 0 else 0.0
        self.p, self.v = self.taylor(dt)
        self.t += dt

    def spin(self):
        """Return the spin now (decayed since the arc's start)."""
        keep = self.law.spin_decay(self.t - self.t0)
        return tuple(c * keep for c in self.w)


def _floor_residual(radius):
    def residual(p, v):
        return p[2] - radius, v[2]
    return residual


def _range_residual(target_range):
    def residual(p, v):
        r = math.hypot(p[0], p[1])
        return r - target_range, (p[0] * v[0] + p[1] * v[1]) / max(r, 1e-12)
    return residual


def _time_to_floor(arc):
    """Return the vacuum time to the floor from the arc's current state."""
    ball = arc.ball
    return fall_time(max(arc.p[2] - ball.radius, 0.0), arc.v[2], ball.gravity, math.sqrt)[0]


def _time_to_range(arc, target_range):
    """
    Estimate the time to the range: straight-line flight slowed at the drag rate.

    v_h(t) = v_h e^(-lambda t) with lambda = k C_d(|v|) |v| covers d = v_h (1 - e^(-lambda t))
    / lambda; inf if the horizontal speed never gets there.
    """
    x, y, vx, vy, vz = arc.p[0], arc.p[1], arc.v[0], arc.v[1], arc.v[2]
    speed_sq = vx * vx + vy * vy
    if speed_sq == 0:
        return math.inf
    b = x * vx + y * vy
    disc = b * b - speed_sq * (x * x + y * y - target_range * target_range)
    if disc < 0:
        return math.inf
    s = (-b + math.sqrt(disc)) / speed_sq                   # vacuum: the later root
    if s <= 0:
        return 0.0
    speed = math.sqrt(speed_sq + vz * vz)
    rate = arc.ball.air_constant * arc.law.drag_coefficient(speed) * speed
    shrink = rate * s
    if shrink == 0:
        return s                                            # no air: the vacuum time
    return -math.log1p(-shrink) / rate if shrink < 0.9 else s * 3.0


class ArcStart(NamedTuple):
    """
    Where arc k of one path starts, which no target changes: the first part of a range point.

    ``origin`` (x, y, z, v_z) of q0; ``arc`` (t, p, v, w, force law, acceleration) at the start
    of arc k, None if the ball lands (rolls) at or before bounce k; ``farthest`` the largest
    range [m] of the bounce points before it (0 for k = 0): a target no farther than that is
    met on an earlier arc.
    """

    origin: tuple
    arc: tuple | None
    farthest: float


def _kicked(q0, ball: Ball) -> _Arc:
    """Return the first arc of q0 (9 numbers); ValueError for a ball centre below the floor."""
    x, y, z, vx, vy, vz, wx, wy, wz = map(float, q0)
    if z < ball.radius - 1e-12 * max(ball.radius, 1.0):
        raise ValueError('ball centre below the floor (z < R_b)')
    return _Arc(0.0, (x, y, z), (vx, vy, vz), (wx, wy, wz), ball)


def _landed(arc: _Arc, max_step: float) -> _Arc:
    """Fly ``arc`` to the floor (its vacuum time, then Newton on the floor) and return it."""
    arc.run(_time_to_floor(arc), max_step)
    arc.settle(_floor_residual(arc.ball.radius))
    return arc


def _bounced(arc: _Arc) -> _Arc | None:
    """Return the arc after ``arc``'s bounce (eq. 12-14), None if the ball rolls from there."""
    ball = arc.ball
    v, w = friction_bounce_velocity_and_spin(arc.v, arc.spin(), ball, math.sqrt, _if)
    if v[2] < ball.rolling_speed:
        return None
    return _Arc(arc.t, (arc.p[0], arc.p[1], ball.radius), v, w, ball, arc.law)


def arc_start(q0, bounces: int, ball: Ball, max_step: float = MAX_STEP) -> ArcStart:
    """Integrate one path (9 floats) through its first ``bounces`` bounces: eq. (12-14) each."""
    arc = _kicked(q0, ball)
    origin = (*arc.p, arc.v[2])
    farthest = 0.0
    for _ in range(bounces):
        _landed(arc, max_step)
        farthest = max(farthest, math.hypot(arc.p[0], arc.p[1]))
        arc = _bounced(arc)
        if arc is None:
            return ArcStart(origin, None, farthest)         # lands: rolls from here
    return ArcStart(origin, (arc.t, arc.p, arc.v, arc.w, arc.law, arc.a), farthest)


def path_state(q0, t: float, ball: Ball, max_step: float = MAX_STEP):
    """
    Return one path's position, velocity (3 floats each) and arc (bounces before t) at t.

    :func:`arc_start`'s flight in floats through the bounces (eq. 12-14 at each), then the
    arc that holds t flown again from its start up to t; a ball without air falls in exact
    parabolas (the scheme is exact for a constant force). An arc that t may lie on (t within
    its vacuum time to the floor) is flown to t first: where its vertical acceleration is
    negative at every step's end and the ball is above the floor at t (by ``_LANDING_MARGIN``),
    the height is concave and the ball has not landed, so the flight to the floor is not
    needed (the same steps, the same answer). None once the ball rolls before t (the batch path,
    :func:`~turtle_kick.model.ball.path.ball_path`, answers that).
    """
    arc, bounces = _kicked(q0, ball), 0
    while arc is not None:
        start = (arc.t, arc.p, arc.v, arc.w, ball, arc.law, arc.a)
        if t <= arc.t + _time_to_floor(arc):                # likely on this arc: fly it to t
            there = _Arc(*start)
            concave = there.run(t - there.t, max_step) < 0
            if concave and there.p[2] >= ball.radius + _LANDING_MARGIN:
                return there.p, there.v, bounces            # concave, above: not landed
        if t <= _landed(arc, max_step).t:                   # t on this arc: fly it to t
            arc = _Arc(*start)
            arc.run(t - arc.t, max_step)
            return arc.p, arc.v, bounces
        arc, bounces = _bounced(arc), bounces + 1
    return None


def flight_point(q0, duration: float, ball: Ball, max_step: float = MAX_STEP):
    """
    Return one ball's position and velocity (3 floats each) ``duration`` [s] after q0 (9).

    :func:`~turtle_kick.model.air.flight.flight_positions` for one state and one time, in
    floats (its Runge-Kutta nodes: the position equal to 1e-12 m, tested); it knows no floor
    either.
    """
    x, y, z, vx, vy, vz, wx, wy, wz = map(float, q0)
    arc = _Arc(0.0, (x, y, z), (vx, vy, vz), (wx, wy, wz), ball)
    arc.run(duration, max_step)
    return arc.p, arc.v


def air_range_point(q0, target, bounces: int, ball: Ball, max_step: float = MAX_STEP):
    """
    Return one path's (9 floats) height error, yaw, time and vertical velocity at the range.

    The numbers of :func:`~turtle_kick.model.map.air_range.air_path_at_range` for one state, to
    ~0.1 mm: the first time the ball centre is the target's range from the robot centre, valid
    if that is on arc ``bounces``, and the ball's vertical velocity there.
    """
    return range_point_from(arc_start(q0, bounces, ball, max_step), target, bounces, ball,
                            max_step)


def range_point_from(start: ArcStart, target, bounces: int, ball: Ball,
                     max_step: float = MAX_STEP) -> RangePoint:
    """Finish :func:`air_range_point` from its :func:`arc_start` (which targets may share)."""
    tx, ty, tz = map(float, target)
    target_range = math.hypot(tx, ty)
    invalid = RangePoint(math.nan, math.nan, math.inf, False)
    x, y, z, vz = start.origin
    if math.hypot(x, y) >= target_range:                    # already there: arc 0 at t = 0
        if bounces:
            return invalid
        return RangePoint(z - tz, _yaw(tx, ty, x, y), 0.0, True, vz)
    if start.arc is None or start.farthest >= target_range:
        return invalid                                      # lands, or met on an earlier arc
    t, p, v, w, law, a = start.arc
    arc = _Arc(t, p, v, w, ball, law, a)
    to_range = _time_to_range(arc, target_range)
    if not to_range < 1.5 * _time_to_floor(arc) + 0.1:
        return invalid                                      # the floor comes long before
    arc.run(to_range, max_step)
    arc.settle(_range_residual(target_range))
    px, py, pz = arc.p
    if pz < ball.radius:
        return invalid                                      # bounced before the range
    return RangePoint(pz - tz, _yaw(tx, ty, px, py), arc.t, True, arc.v[2])


class ApexPoint(NamedTuple):
    """The apex of one path's arc k (:func:`arc_apex`): where its vertical velocity is zero."""

    distance: float      # horizontal distance of the ball centre from the robot centre [m]
    height: float        # of the ball centre [m]
    time: float          # since the kick [s]
    x: float             # the ball centre's horizontal position [m]
    y: float


def arc_apex(q0, bounces: int, ball: Ball, max_step: float = MAX_STEP) -> ApexPoint | None:
    """Return the apex of arc ``bounces`` of one path (9 floats); None if the ball rolls first."""
    return apex_from(arc_start(q0, bounces, ball, max_step), ball, max_step)


def apex_from(start: ArcStart, ball: Ball, max_step: float = MAX_STEP) -> ApexPoint | None:
    """
    Finish :func:`arc_apex` from its :func:`arc_start`.

    Arc k flown for the vacuum time to its apex (v_z / g: the air's drag and lift make it a
    little shorter) and put on v_z = 0 by :meth:`_Arc.settle` (Newton, the rate the vertical
    acceleration). An arc that starts falling (arc 0 of a downward kick) has its apex at its
    start.
    """
    if start.arc is None:
        return None
    arc = _Arc(*start.arc[0:4], ball, *start.arc[4:6])
    if arc.v[2] > 0:
        arc.run(arc.v[2] / ball.gravity, max_step)
        arc.settle(lambda p, v: (v[2], arc.a[2]))
    (x, y, z), t = arc.p, arc.t
    return ApexPoint(math.hypot(x, y), z, t, x, y)


def _yaw(tx, ty, px, py):
    """Return the turn that lines the crossing (px, py) up with the target, in [-pi, pi)."""
    return wrap_angle(math.atan2(ty, tx) - math.atan2(py, px))
