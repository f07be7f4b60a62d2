"""
The bouncing ball in real air, integrated: flight with drag and lift, grip-slip bounces, roll.

With air the closed form of :mod:`turtle_kick.model.ball.trajectory` is gone. The forces depend
on the velocity and the spin only (:mod:`turtle_kick.model.air.forces`), so each arc integrates
v' = a(v, t) with the 8th-order Dormand-Prince tableau (DOP853's, fixed steps) and the position
by the same quadrature. The drag time scale 1 / (k C_d |v|) ~ 3 s is long against an arc, so an
arc takes equal steps of at most ``max_step`` (and at least ``min_steps``) over its vacuum
duration, and more while the ball is still above the floor; a slow lob takes shorter steps,
since |v| has complex-time branch points |v_h| / g from the apex. The bounce is located
exactly: the first step that ends below the floor brackets it, the quintic Hermite
interpolant of (z, v_z, a_z) at the step's ends gives its time by Newton's method, one more
step of the scheme from the step's start to that time gives the state there, a second-order
Taylor step puts it on the floor exactly, and the grip-slip bounce resets it for the next arc.

Every row of a batch steps in lockstep with its own step size, on (3, N) blocks with the stages
in one (stages, 3, N) array and the nodes preallocated. A single state runs the same scheme
(:func:`_step`) on floats (``math``), where numpy's per-call cost would dominate. The result is
an immutable :class:`AirPath` (:func:`integrate_air_path`): its arcs, integrated arc by arc as
far as the questions asked need (a longer path is a new value). A state at a time is one step
of the scheme from the node before it (full order); a batch of whole paths can instead be
interpolated with the same quintic Hermite polynomial between the nodes and their steps'
midpoints (``states_at(times, interpolate=True)``: within ~4e-7 m of those steps, one step per
node instead of one per state). The spin keeps its axis and decays exponentially on an arc.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
import math

import numpy as np
from turtle_kick.model.air import dop853_tableau
from turtle_kick.model.air.forces import acceleration, force_law, spin_axis_and_rate, spin_decay
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.bounce import friction_bounce_velocity_and_spin
from turtle_kick.model.ball.flight import fall_time, time_to_floor
from turtle_kick.model.ball.hermite import polyval, quintic
from turtle_kick.model.ball.rolling import roll_time, rolled
from turtle_kick.model.ball.state import (HORIZONTAL, HORIZONTAL_VELOCITY, POSITION, read_only,
                                          SIZE, SPIN, VELOCITY, VX, VY, VZ, WX, WY, WZ, X, Y, Z)

#: The tableau (DOP853's): the nodes c_i, the weights a_ij (a square matrix) and b_i.
_TABLEAU_C = list(dop853_tableau.C)
_WEIGHTS_A = np.array([row + (0.0,) * (len(_TABLEAU_C) - len(row)) for row in dop853_tableau.A])
_WEIGHTS_B = np.array(dop853_tableau.B)
#: Safety bound on the steps of one arc (a backspin lob flies longer than in vacuum).
_MAX_STEPS_FACTOR = 6
_NEWTON_ITERATIONS = 8
#: Longest step in units of |v_h| / g, the distance of |v|'s branch points from the real axis:
#: 2.5 left 1.3e-6 m against solve_ivp on a 2 m/s lob from 1 m (|v_h| 1.5 m/s); 1.5 keeps
#: 2.4e-7 m on 120 random slow kicks (1-3.5 m/s, up to 1 m high, any friction).
_BRANCH_POINT_STEP = 1.5
#: Shortest step [s]: where the horizontal speed vanishes (a vertical lob) |v| has a kink.
_SHORTEST_STEP = 0.05
#: Batches of at most this many rows integrate their arcs one row at a time on floats.
_ROWS_ON_FLOATS = 16


class _Floats:
    """The arithmetic back end of a single state: Python floats, the stages lists of 3-tuples."""

    exp, sqrt = staticmethod(math.exp), staticmethod(math.sqrt)
    #: The tableau as sparse rows [(stage, weight)] for the stage sums below.
    a = [[(j, float(w)) for j, w in enumerate(row) if w != 0] for row in _WEIGHTS_A]
    b = [(i, float(w)) for i, w in enumerate(_WEIGHTS_B) if w != 0]

    @staticmethod
    def where(condition, a, b):
        return a if condition else b

    @staticmethod
    def first_stage(v, accel):
        """Return the stages' velocities and accelerations, holding the step's start."""
        return [tuple(v)], [tuple(accel)]

    @staticmethod
    def set_stage(velocities, accelerations, i, w, k):
        velocities.append(w)
        accelerations.append(k)

    @staticmethod
    def stage_times(t, arc_start, h):
        """Return the stages' times since the arc's start."""
        return [t + c * h - arc_start for c in _TABLEAU_C]

    @classmethod
    def quadrature(cls, p, v, h, velocities, accelerations):
        """Return p + h sum_i b_i w_i and v + h sum_i b_i k_i."""
        return (cls.axpy(p, h, cls.combine(cls.b, velocities)),
                cls.axpy(v, h, cls.combine(cls.b, accelerations)))

    @staticmethod
    def combine(weights, stages):
        """Return sum_j w_j k_j over the sparse ``weights`` [(j, w_j)] (a 3-tuple)."""
        sx = sy = sz = 0.0
        for j, w in weights:
            kx, ky, kz = stages[j]
            sx, sy, sz = sx + w * kx, sy + w * ky, sz + w * kz
        return sx, sy, sz

    @staticmethod
    def axpy(x, h, y):
        """Return x + h y of 3-tuples."""
        return x[0] + h * y[0], x[1] + h * y[1], x[2] + h * y[2]


class _Arrays:
    """
    The arithmetic back end of a batch: (3, ...) arrays, the stages one (stages, 3, ...) array.

    Since sum(b) = 1, the position's quadrature p + h sum_i b_i w_i is p + h v + h^2 (b A) k:
    one weighted sum over the stages' accelerations, their velocities are not kept.
    """

    exp, sqrt, where = staticmethod(np.exp), staticmethod(np.sqrt), staticmethod(np.where)
    a = [_WEIGHTS_A[i, :i] for i in range(len(_TABLEAU_C))]
    b, ba = _WEIGHTS_B, _WEIGHTS_B @ _WEIGHTS_A

    @staticmethod
    def first_stage(v, accel):
        """Return the stages' velocities (not kept) and accelerations, from the step's start."""
        accelerations = np.empty((len(_TABLEAU_C),) + np.shape(accel))
        accelerations[0] = accel
        return None, accelerations

    @staticmethod
    def set_stage(velocities, accelerations, i, w, k):
        accelerations[i, 0], accelerations[i, 1], accelerations[i, 2] = k

    @staticmethod
    def stage_times(t, arc_start, h):
        """Return the stages' times since the arc's start."""
        since = t - arc_start
        return [since + c * h for c in _TABLEAU_C]

    @classmethod
    def quadrature(cls, p, v, h, velocities, accelerations):
        """Return p + h v + h^2 sum_i (b A)_i k_i and v + h sum_i b_i k_i."""
        return (p + h * v + (h * h) * cls.combine(cls.ba, accelerations),
                v + h * cls.combine(cls.b, accelerations))

    @staticmethod
    def combine(weights, stages):
        """
        Return sum_j w_j k_j over the first len(weights) stages: (3, ...).

        einsum's own loop, not BLAS: a threaded matrix-vector product is slower on a loaded
        machine.
        """
        flat = stages.reshape(stages.shape[0], -1)[:len(weights)]
        return np.einsum('i,ij->j', weights, flat).reshape(stages.shape[1:])

    @staticmethod
    def axpy(x, h, y):
        """Return x + h y of (3, ...) arrays, h broadcasting against (...)."""
        return x + h * y


def _step(t, p, v, accel, h, arc_start, axis, rate, ball, xp):
    """
    Take one step of the tableau (DOP853's, fixed h) on v' = a(v, t); return (p, v) at t + h.

    The one definition of the scheme, on floats (``xp`` = ``_Floats``: p, v, ``accel`` at the
    step's start and the unit spin ``axis`` 3-tuples) or on a batch (``_Arrays``: (3, ...)
    arrays, t, h, ``arc_start`` and ``rate`` broadcasting against (...)). The position by the
    same quadrature, p + h sum_i b_i w_i over the stages' velocities w_i; the back ends write
    it and the stage times in two equal forms, kept so that neither one's numbers change
    (test_ball_paths proves them equal).
    """
    law = force_law(ball, xp.exp, xp.sqrt)
    force, decay = law.acceleration, law.spin_decay
    ex, ey, ez = axis
    velocities, accelerations = xp.first_stage(v, accel)
    times = xp.stage_times(t, arc_start, h)
    for i in range(1, len(_TABLEAU_C)):
        w = xp.axpy(v, h, xp.combine(xp.a[i], accelerations))
        xp.set_stage(velocities, accelerations, i, w,
                     force(w[0], w[1], w[2], ex, ey, ez, rate * decay(times[i])))
    return xp.quadrature(p, v, h, velocities, accelerations)


def _stack(components):
    """Return three components (arrays or floats) as one (3, ...) array."""
    return np.stack(np.broadcast_arrays(*components))


def _integrate_arc(t0, p, v, spin, h, done, ball: Ball, steps: int, xp):
    """
    Integrate one arc from (t0, p, v); return its nodes (t, p, v, a), node index first.

    Steps h until every row not ``done`` is below the floor. A row that is down repeats its
    last node (a step of length 0) while the others go on; only the rows still up are stepped.
    """
    if xp is not _Floats:
        return _integrate_arc_block(t0, p, v, spin, h, done, ball, steps)
    axis, rate = spin
    law = force_law(ball, xp.exp, xp.sqrt)
    t, accel = t0, law.acceleration(*v, *axis, rate)
    nodes = ([t], [p], [v], [accel])
    down = done
    for _ in range(_MAX_STEPS_FACTOR * steps):
        if down:
            break
        p, v = _step(t, p, v, accel, h, t0, axis, rate, ball, xp)
        t = t + h
        accel = law.acceleration(*v, *axis, rate * law.spin_decay(t - t0))
        for values, value in zip(nodes, (t, p, v, accel)):
            values.append(value)
        down = p[2] < ball.radius
    return nodes


def _integrate_arc_block(t0, p, v, spin, h, done, ball: Ball, steps: int):
    """
    Integrate one arc of a batch; return its nodes as arrays (m, n) and (m, 3, n).

    The nodes are preallocated; each step copies the last node and overwrites the rows still
    up with their step (all rows at once while all are up, no indexing).
    """
    n = h.shape[0]
    capacity = _MAX_STEPS_FACTOR * steps + 1
    times, positions = np.empty((capacity, n)), np.empty((capacity, 3, n))
    velocities, accelerations = np.empty((capacity, 3, n)), np.empty((capacity, 3, n))
    axis, rate = _stack(spin[0]), spin[1]
    start = np.broadcast_to(t0, (n,))
    times[0], positions[0], velocities[0] = start, _stack(p), _stack(v)
    accelerations[0] = acceleration(*velocities[0], axis, rate, ball)
    down = np.array(done, dtype=bool)
    count = 1
    while count < capacity and not down.all():
        s = count - 1
        up = None if not down.any() else np.flatnonzero(~down)
        pick = (lambda x: x) if up is None else (lambda x: x[..., up])
        t_up, h_up, start_up, rate_up, axis_up = (
            pick(x) for x in (times[s], h, start, rate, axis))
        p_up, v_up = _step(t_up, pick(positions[s]), pick(velocities[s]), pick(accelerations[s]),
                           h_up, start_up, axis_up, rate_up, ball, _Arrays)
        t_up = t_up + h_up
        a_up = acceleration(*v_up, axis_up, rate_up * spin_decay(t_up - start_up, ball), ball)
        for nodes, value in ((times, t_up), (positions, p_up), (velocities, v_up),
                             (accelerations, a_up)):
            if up is None:
                nodes[count] = value
            else:
                nodes[count] = nodes[s]
                nodes[count][..., up] = value
        down |= positions[count, 2] < ball.radius
        count += 1
    return times[:count], positions[:count], velocities[:count], accelerations[:count]


def _bracket(heights, radius, xp):
    """Index j of each row's first step that ends below the floor (its last step if none)."""
    if xp is _Floats:
        return next((j for j in range(len(heights) - 1) if heights[j + 1] < radius),
                    len(heights) - 2)
    below = np.stack(heights[1:]) < radius
    return np.where(below.any(0), np.argmax(below, 0), len(heights) - 2)


def _take(values, j, xp):
    """Node j (per row for arrays) of a list over nodes of values or 3-tuples."""
    if xp is _Floats:
        return values[j]
    rows = np.arange(values.shape[-1])
    return values[j, rows] if values.ndim == 2 else values[j, :, rows].T


def _impact(nodes, spin, ball: Ball, xp):
    """Index j of the bracketing step, and time, position, velocity at z = R (module doc)."""
    times, positions, velocities, accelerations = nodes
    if len(times) < 2:
        return 0 * times[0] - 1, times[0], positions[0], velocities[0]
    j = _bracket([p[2] for p in positions], ball.radius, xp)
    t0, p0, v0, a0 = (_take(x, j, xp) for x in nodes)
    t1, p1, v1, a1 = (_take(x, j + 1, xp) for x in nodes)
    h = t1 - t0
    coefficients = quintic(p0[2] - ball.radius, v0[2], a0[2], p1[2] - ball.radius, v1[2],
                           a1[2], h)
    theta = 1.0 + 0.0 * h
    for _ in range(_NEWTON_ITERATIONS):            # from the step's end: monotone (z concave)
        value, slope = polyval(coefficients, theta)
        theta = theta - value / xp.where(slope != 0, slope, 1.0)
    # The re-start: one step of the scheme itself to the impact (the interpolant only times it).
    axis, rate = spin
    p, v = _step(t0, p0, v0, a0, theta * h, times[0], axis, rate, ball, xp)
    t = t0 + theta * h
    # The interpolant's error left z a little off R: a second-order Taylor step onto the floor.
    a = acceleration(*v, axis, rate * spin_decay(t - times[0], ball, xp.exp), ball, xp.exp,
                     xp.sqrt)
    dt = -(p[2] - ball.radius) / xp.where(v[2] != 0, v[2], -1.0)
    dt = -(p[2] - ball.radius) / xp.where(v[2] + a[2] * dt != 0, v[2] + 0.5 * a[2] * dt, -1.0)
    p = tuple(p[c] + (v[c] + 0.5 * a[c] * dt) * dt for c in range(3))
    v = tuple(v[c] + a[c] * dt for c in range(3))
    return j, t + dt, (p[0], p[1], 0.0 * p[2] + ball.radius), v


def _node_before(times, t):
    """
    Return (rows (N, 1), i (N, Q)): each row's last node at or before each of its times t.

    ``times`` (N, m) are each row's node times, non-decreasing; i is clipped to [0, m - 2], so
    that node i + 1 exists. One sorted search for all rows: row r is shifted by 2 r span.
    """
    span = max(float(np.max(times[np.isfinite(times)], initial=0.0)), float(t.max())) + 1.0
    n, count = times.shape
    offset = np.arange(n)[:, None] * (2 * span)
    i = np.searchsorted((times + offset).ravel(), (t + offset).ravel(), 'right').reshape(t.shape)
    return np.arange(n)[:, None], np.clip(i - 1 - np.arange(n)[:, None] * count, 0, count - 2)


def _rows(components) -> np.ndarray:
    """Return components (floats, or (N,) arrays) as one (N, c) array, a row per state."""
    return np.column_stack(np.broadcast_arrays(*components))


@dataclass(frozen=True)
class _Front:
    """Where every row's next arc starts: time, position, velocity, spin, and who has landed."""

    t: object                    # a float, or (N,) for a batch
    p: tuple                     # 3 floats, or 3 (N,) arrays
    v: tuple
    w: tuple
    landed: np.ndarray           # (N,) bool, read-only


@dataclass(frozen=True, eq=False)
class _Arc:
    """
    One arc of every row, integrated: its nodes, and the bounce at its end (read-only).

    ``nodes`` (t, p, v, a) node index first; ``step`` the bracketing step j of the bounce;
    ``impact`` (t, p, v, w) just before it; ``time`` (N,) its time (inf where the row had landed
    before); ``before``, ``after`` (N, 9) the states around it; ``lands`` (N,) where it is the
    landing. :attr:`block` and :attr:`refined` are made on first use, once.
    """

    nodes: tuple
    step: object
    impact: tuple
    axis: tuple
    rate: object
    spin: tuple
    time: np.ndarray
    before: np.ndarray
    after: np.ndarray
    lands: np.ndarray
    ball: Ball

    @cached_property
    def block(self) -> tuple:
        """Return the nodes as (N, m) times and (N, m, 3) p, v, a, w; the impact after step j."""
        times, positions, velocities, accelerations = self.nodes
        t_hit, p_hit, v_hit, w_hit = self.impact
        n = self.time.shape[0]
        keep = spin_decay(t_hit - times[0], self.ball)
        a_hit = acceleration(*v_hit, self.axis, self.rate * keep, self.ball)
        count = len(times)
        t = np.reshape(np.array(times, dtype=float).T, (n, count))
        spin_keep = spin_decay(t - t[:, :1], self.ball)
        block = [t]
        for values in (positions, velocities, accelerations):
            block.append(np.asarray(values, dtype=float).reshape(count, 3, n).transpose(2, 0, 1))
        block.append(_rows(self.spin)[:, None, :] * spin_keep[..., None])
        after = np.arange(count)[None, :] > np.reshape(self.step, (-1, 1))
        hit = [np.reshape(t_hit, (-1, 1))] + [_rows(value)[:, None]
                                              for value in (p_hit, v_hit, a_hit, w_hit)]
        return tuple(read_only(np.where(after if b.ndim == 2 else after[..., None], hv, b))
                     for b, hv in zip(block, hit))

    @cached_property
    def refined(self) -> tuple:
        """
        Return the nodes with the scheme's own midpoint of every step between them (N, 2m - 1).

        One step of the tableau from each node over half its step (and the force there): the
        quintic Hermite interpolant on half steps is 2^6 = 64 times closer than on whole ones.
        """
        nt, npos, nvel, nacc, nspin = self.block
        t0 = nt[:, :-1]
        h = nt[:, 1:] - t0
        half = np.where(np.isfinite(h) & (h > 0), 0.5 * h, 0.0)
        spin = nspin[:, :-1]
        axis, rate = spin_axis_and_rate(*np.moveaxis(spin, -1, 0))
        axis = np.array(axis)
        p, v = _step(t0, np.moveaxis(npos[:, :-1], -1, 0), np.moveaxis(nvel[:, :-1], -1, 0),
                     np.moveaxis(nacc[:, :-1], -1, 0), half, t0, axis, rate, self.ball, _Arrays)
        keep = spin_decay(half, self.ball)
        a = np.stack(acceleration(*v, axis, rate * keep, self.ball))
        middle = (t0 + half, np.moveaxis(p, 0, -1), np.moveaxis(v, 0, -1), np.moveaxis(a, 0, -1),
                  spin * keep[..., None])
        refined = []
        for whole, mid in zip(self.block, middle):
            both = np.empty((whole.shape[0], 2 * whole.shape[1] - 1) + whole.shape[2:])
            both[:, 0::2], both[:, 1::2] = whole, mid
            refined.append(read_only(both))
        return tuple(refined)


def _arc_row_by_row(front: _Front, spin, h, done, ball: Ball, steps: int):
    """
    Integrate a small batch's arc one row at a time on floats; return its nodes and impact.

    The same scheme and bounce as the batch's back end (:func:`_integrate_arc`,
    :func:`_impact`), assembled as it returns them: nodes (m, n) and (m, 3, n), a row that is
    down repeating its last node. A step of the arrays back end costs ~0.5 ms whatever the
    rows, one row on floats ~30 us: a few rows (a Jacobian's) are faster so.
    """
    axis, rate = spin
    n = h.shape[0]
    start = np.broadcast_to(front.t, (n,)).tolist()
    p, v, axis = (np.reshape(np.stack(np.broadcast_arrays(*x)), (3, n)).T.tolist()
                  for x in (front.p, front.v, axis))
    rates, steps_h, downs = (np.broadcast_to(x, (n,)).tolist() for x in (rate, h, done))
    rows, impacts = [], []
    for r in range(n):
        row_spin = (tuple(axis[r]), rates[r])
        nodes = _integrate_arc(start[r], tuple(p[r]), tuple(v[r]), row_spin, steps_h[r],
                               downs[r], ball, steps, _Floats)
        rows.append(nodes)
        impacts.append(_impact(nodes, row_spin, ball, _Floats))
    count = max(len(nodes[0]) for nodes in rows)
    padded = [[values + [values[-1]] * (count - len(values)) for values in nodes]
              for nodes in rows]
    times = np.array([nodes[0] for nodes in padded]).T
    vectors = (np.array([nodes[k] for nodes in padded]).transpose(1, 2, 0) for k in (1, 2, 3))
    j, t_hit, p_hit, v_hit = zip(*impacts)
    return (times, *vectors), (np.array(j, dtype=int), np.array(t_hit),
                               tuple(np.array(c) for c in zip(*p_hit)),
                               tuple(np.array(c) for c in zip(*v_hit)))


def _next_arc(front: _Front, ball: Ball, max_step: float, min_steps: int, xp):
    """Integrate every row's next arc from ``front``; return it and the front after its bounce."""
    done = bool(front.landed[0]) if xp is _Floats else front.landed.copy()
    axis, rate = spin_axis_and_rate(*front.w, xp.sqrt)
    t_est, _ = fall_time(xp.where(front.p[Z] > ball.radius, front.p[Z] - ball.radius, 0.0),
                         front.v[Z], ball.gravity, xp.sqrt)
    # |v| has branch points at the apex +- i |v_h| / g (complex time): steps of a few
    # |v_h| / g at most keep a slow lob as accurate as a fast kick.
    speed_h = xp.sqrt(front.v[X] ** 2 + front.v[Y] ** 2)
    longest = np.minimum(max_step, np.maximum(_BRANCH_POINT_STEP * speed_h / ball.gravity,
                                              _SHORTEST_STEP))
    steps = np.maximum(min_steps, np.ceil(t_est / longest))
    h = xp.where(done, 0.0, t_est / steps)
    if xp is _Arrays and h.shape[0] <= _ROWS_ON_FLOATS:
        nodes, (j, t_hit, p_hit, v_hit) = _arc_row_by_row(front, (axis, rate), h, done, ball,
                                                          int(np.max(steps)))
    else:
        nodes = _integrate_arc(front.t, front.p, front.v, (axis, rate), h, done, ball,
                               int(np.max(steps)), xp)
        j, t_hit, p_hit, v_hit = _impact(nodes, (axis, rate), ball, xp)
    keep = spin_decay(t_hit - front.t, ball, xp.exp)
    w_hit = tuple(w * keep for w in front.w)
    (vx, vy, vz), after_w = friction_bounce_velocity_and_spin(v_hit, w_hit, ball, xp.sqrt,
                                                              xp.where)
    lands = np.reshape((vz < ball.rolling_speed) & ~np.asarray(done), -1)
    after_v = (vx, vy, xp.where(vz < ball.rolling_speed, 0.0, vz))
    if xp is _Floats:
        nodes = tuple(tuple(values) for values in nodes)
    arc = _Arc(nodes, j, (t_hit, p_hit, v_hit, w_hit), axis, rate, front.w,
               read_only(np.where(done, np.inf, np.reshape(t_hit, -1))),
               read_only(_rows((*p_hit, *v_hit, *w_hit))),
               read_only(_rows((*p_hit, *after_v, *after_w))),
               read_only(lands), ball)
    return arc, _Front(t_hit, p_hit, after_v, after_w, read_only(front.landed | lands))


def _covers(arcs, front: _Front, until, bounces: int) -> bool:
    """Whether every row is integrated past time ``until`` (N,) and ``bounces``, or landed."""
    landed = front.landed
    if bounces > len(arcs) and not np.all(landed):
        return False
    end = arcs[-1].time if arcs else 0.0
    return bool(np.all(landed | (end > until)))


@dataclass(frozen=True, eq=False)
class AirPath:
    """
    Integrated path of the ball in air for a batch of initial states (..., 9): a value.

    The questions of :class:`~turtle_kick.model.ball.path.BallPath`, answered as
    :class:`~turtle_kick.model.ball.trajectory.Trajectory` answers them in closed form; times are
    measured from the kick. ``arcs`` are the arcs integrated so far (:func:`integrate_air_path`);
    a question that needs more is answered on :meth:`extended`, which returns a new path and
    leaves this one as it is. The last such extension is kept (``_longer``, a cache: no answer
    depends on it), so questions asked one after another integrate every arc once, as far as
    they need. ``AirPath(q0, ball)`` starts with no arc.
    """

    q0: np.ndarray
    ball: Ball
    max_step: float = 0.3
    min_steps: int = 2
    arcs: tuple = ()
    front: _Front | None = None
    _longer: list = field(default_factory=list, repr=False)

    def __post_init__(self):
        if self.front is not None:
            return
        q0 = np.asarray(self.q0, dtype=float)
        if q0.shape[-1:] != (SIZE,):
            raise ValueError(f'a ball state has 9 components, got shape {q0.shape}')
        if not np.all(np.isfinite(q0)):
            raise ValueError('ball state is not finite')
        flat = q0.reshape(-1, SIZE)
        time_to_floor(flat[:, Z], flat[:, VZ], self.ball.radius, self.ball.gravity)  # z >= R
        n = flat.shape[0]
        pick = (lambda c: float(flat[0, c])) if n == 1 else (lambda c: flat[:, c].copy())
        p, v, w = (tuple(pick(c) for c in range(part.start, part.stop))
                   for part in (POSITION, VELOCITY, SPIN))
        for name, value in (('q0', read_only(q0)), ('max_step', float(self.max_step)),
                            ('min_steps', int(self.min_steps)),
                            ('front', _Front(pick(X) * 0.0, p, v, w,
                                             read_only(np.zeros(n, dtype=bool))))):
            object.__setattr__(self, name, value)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.q0.shape[:-1]

    @property
    def _n(self) -> int:
        return self.front.landed.shape[0]

    @property
    def _xp(self):
        return _Floats if self._n == 1 else _Arrays

    # -- integration ---------------------------------------------------------------------

    def covers(self, until=-np.inf, bounces: int = 0) -> bool:
        """Whether every row is integrated past time ``until`` (N,) and ``bounces``, or landed."""
        return _covers(self.arcs, self.front, until, bounces)

    def extended(self, until=-np.inf, bounces: int = 0) -> AirPath:
        """Return the path integrated on, arc by arc, until it :meth:`covers` the question."""
        if self.covers(until, bounces):
            return self
        arcs, front = list(self.arcs), self.front
        for _ in range(1000):
            arc, front = _next_arc(front, self.ball, self.max_step, self.min_steps, self._xp)
            arcs.append(arc)
            if _covers(arcs, front, until, bounces):
                return replace(self, arcs=tuple(arcs), front=front, _longer=[])
        raise RuntimeError('the ball never came to rest')

    def _reach(self, until=-np.inf, bounces: int = 0) -> AirPath:
        """Return the longest path known from here if it covers the question, else extend it."""
        longest = self._longer[0] if self._longer else self
        if longest.covers(until, bounces):
            return longest
        longer = longest.extended(until, bounces)
        self._longer[:] = [longer]
        return longer

    @cached_property
    def _landings(self):
        """Each row's landing: index K of the bounce (-1 if not yet), its time, the state after."""
        index, time = np.full(self._n, -1), np.full(self._n, np.inf)
        state = np.full((self._n, SIZE), np.nan)
        for k, arc in enumerate(self.arcs, 1):
            index[arc.lands], time[arc.lands] = k, arc.time[arc.lands]
            state[arc.lands] = arc.after[arc.lands]
        return read_only(index), read_only(time), read_only(state)

    @property
    def landing_time(self) -> np.ndarray:
        """
        Return each row's landing time (N,) as far as integrated: inf where not landed yet.

        As far as the questions asked so far integrated it (this path's :attr:`arcs` or the
        longer path they were answered on); :attr:`landing` integrates every row to its landing.
        """
        return self._reach()._landings[1]

    @cached_property
    def _all_nodes(self):
        return [read_only(np.concatenate(parts, axis=1))
                for parts in zip(*(arc.block for arc in self.arcs))]

    @cached_property
    def _refined_nodes(self):
        """Return the nodes with their steps' midpoints (:attr:`_Arc.refined`), arc by arc."""
        parts = []
        for k, arc in enumerate(self.arcs):
            if k:
                parts.append([whole[:, -1:] for whole in self.arcs[k - 1].block])
            parts.append(arc.refined)
        return [read_only(np.concatenate(part, axis=1)) for part in zip(*parts)]

    # -- questions -------------------------------------------------------------------------

    def _flat_times(self, t):
        """Return the times as (N, Q), each row's own, and the shape to give the answer."""
        t = np.asarray(t, dtype=float)
        if np.any(t < 0):
            raise ValueError('times must be >= 0 (measured from the kick)')
        shape = np.broadcast_shapes(self.batch_shape, t.shape)
        lead, batch = len(shape) - len(self.batch_shape), len(self.batch_shape)
        rows_first = np.moveaxis(np.broadcast_to(t, shape), list(range(lead, lead + batch)),
                                 list(range(batch)))
        return rows_first.reshape(self._n, -1), shape

    def _unflatten(self, values, shape):
        """Return answers (N, Q, ...) per row in the broadcast ``shape`` (batch axes last)."""
        lead, batch = len(shape) - len(self.batch_shape), len(self.batch_shape)
        values = values.reshape(self.batch_shape + tuple(shape[:lead]) + values.shape[2:])
        return np.moveaxis(values, list(range(batch)), list(range(lead, lead + batch)))

    def _states(self, t) -> np.ndarray:
        """States (N, Q, 9) at times t (N, Q)."""
        path = self._reach(np.max(t, axis=1))
        nt, npos, nvel, nacc, nspin = path._all_nodes
        rows, i = _node_before(nt, t)
        t0 = nt[rows, i]
        rolling = t >= path.landing_time[:, None]
        spin = nspin[rows, i]
        axis, rate = spin_axis_and_rate(spin[..., 0], spin[..., 1], spin[..., 2])
        # The scheme's own step from the node before t (full order, unlike an interpolant).
        p, v = _step(t0, np.moveaxis(npos[rows, i], -1, 0), np.moveaxis(nvel[rows, i], -1, 0),
                     np.moveaxis(nacc[rows, i], -1, 0), np.where(rolling, 0.0, t - t0), t0,
                     np.array(axis), rate, self.ball, _Arrays)
        out = np.empty(t.shape + (SIZE,))
        out[..., POSITION], out[..., VELOCITY] = np.moveaxis(p, 0, -1), np.moveaxis(v, 0, -1)
        out[..., SPIN] = spin * spin_decay(t - t0, self.ball)[..., None]
        if rolling.any():
            out = np.where(rolling[..., None], path._rolling(t), out)
        return out

    def _rolling(self, t) -> np.ndarray:
        """States (N, Q, 9) of the rolling ball (z = R, slowing to rest) at times t (N, Q)."""
        _, landing_time, landing_state = self._landings
        start = landing_state[:, None, :]
        tau = np.maximum(t - landing_time[:, None], 0.0)
        speed = np.hypot(start[..., VX], start[..., VY])
        effective, factor = rolled(speed, self.ball.rolling_deceleration, tau)
        out = np.repeat(start, t.shape[1], axis=1)
        out[..., HORIZONTAL] += start[..., HORIZONTAL_VELOCITY] * effective[..., None]
        out[..., HORIZONTAL_VELOCITY] *= factor[..., None]
        out[..., Z], out[..., VZ] = self.ball.radius, 0.0
        radius = self.ball.radius
        out[..., WX], out[..., WY] = -out[..., VY] / radius, out[..., VX] / radius
        return out

    def state_at(self, t) -> np.ndarray:
        """State at time t >= 0 after the kick; t broadcasts against the batch shape. (..., 9)."""
        flat, shape = self._flat_times(t)
        return self._unflatten(self._states(flat), shape)

    def states_at(self, times, interpolate: bool = False) -> np.ndarray:
        """
        Return the states at each of the times (M,) for every state of the batch: (..., M, 9).

        Each by a step of the scheme from the node before it (full order), or with
        ``interpolate`` from the quintic Hermite interpolant between the nodes and the
        midpoints of their steps (:attr:`_Arc.refined`): within ~4e-7 m of those steps,
        for a batch of paths sampled densely (one step per node instead of one per state).
        """
        times = np.asarray(times, dtype=float).reshape(-1)
        if np.any(times < 0):
            raise ValueError('times must be >= 0 (measured from the kick)')
        flat = np.broadcast_to(times, (self._n, times.size))
        states = self._interpolated(flat) if interpolate else self._states(flat)
        return states.reshape(self.batch_shape + (times.size, SIZE))

    def _interpolated(self, t) -> np.ndarray:
        """States (N, Q, 9) at times t (N, Q) from the refined nodes' quintic interpolant."""
        path = self._reach(np.max(t, axis=1))
        return path._hermite(path._refined_nodes, t)

    def _hermite(self, nodes, t) -> np.ndarray:
        """States (N, Q, 9) at times t (N, Q) from the quintic Hermite interpolant on nodes."""
        nt, npos, nvel, nacc, nspin = nodes
        rows, i = _node_before(nt, t)
        t0 = nt[rows, i]
        h = nt[rows, i + 1] - t0
        step = np.where(h > 0, h, 1.0)
        theta = np.where(h > 0, (t - t0) / step, 0.0)
        out = np.empty(t.shape + (SIZE,))
        p0, v0, a0 = npos[rows, i], nvel[rows, i], nacc[rows, i]
        p1, v1, a1 = npos[rows, i + 1], nvel[rows, i + 1], nacc[rows, i + 1]
        for c in range(3):
            value, slope = polyval(quintic(p0[..., c], v0[..., c], a0[..., c], p1[..., c],
                                           v1[..., c], a1[..., c], h), theta)
            out[..., X + c] = value
            out[..., VX + c] = np.where(h > 0, slope / step, v0[..., c])
        out[..., SPIN] = nspin[rows, i] * spin_decay(t - t0, self.ball)[..., None]
        rolling = t >= self.landing_time[:, None]
        if rolling.any():
            out = np.where(rolling[..., None], self._rolling(t), out)
        return out

    def bounce_time(self, k) -> np.ndarray:
        """Time t_k of bounce k >= 1 (inf past the landing); 0 for k = 0."""
        k = np.asarray(k)
        path = self._reach(bounces=int(np.max(k, initial=0)))
        table = np.column_stack([np.zeros(self._n)] + [arc.time for arc in path.arcs]
                                + [np.full(self._n, np.inf)])
        shape = np.broadcast_shapes(self.batch_shape, k.shape)
        rows = np.broadcast_to(np.arange(self._n).reshape(self.batch_shape), shape)
        return table[rows, np.minimum(np.broadcast_to(k, shape), table.shape[1] - 1)]

    @property
    def first_impact_time(self) -> np.ndarray:
        return self.bounce_time(np.ones(self.batch_shape, dtype=int))

    @property
    def landing(self) -> np.ndarray:
        """Index K of the landing bounce (integrates until every row has landed)."""
        return self._reach(np.inf)._landings[0].reshape(self.batch_shape)

    def arc_index(self, t) -> np.ndarray:
        """Count the bounces at or before time t (the arc the ball is on), up to the landing."""
        flat, shape = self._flat_times(t)
        path = self._reach(np.max(flat, axis=1))
        table = (np.column_stack([arc.time for arc in path.arcs]) if path.arcs
                 else np.zeros((self._n, 0)))
        return self._unflatten(np.sum(table[:, None, :] <= flat[..., None], -1), shape)

    def apex(self, k) -> tuple[np.ndarray, np.ndarray]:
        """Time and centre height of the highest point of arc k (its start if it only falls)."""
        k = np.broadcast_to(np.asarray(k), self.batch_shape).reshape(self._n)
        start, end = self.bounce_time(k), self.bounce_time(k + 1)
        start = np.where(np.isfinite(start), start, self.landing_time)
        end = np.where(np.isfinite(end), end, start)
        t = self.first_time(lambda q: -q[..., VZ], lambda q: -self._vertical_acceleration(q),
                            start, end)
        t = np.where(np.isfinite(t), t, start)
        height = self._states(t[:, None])[:, 0, Z]
        return t.reshape(self.batch_shape), height.reshape(self.batch_shape)

    def _vertical_acceleration(self, q):
        axis, rate = spin_axis_and_rate(q[..., WX], q[..., WY], q[..., WZ])
        return acceleration(q[..., VX], q[..., VY], q[..., VZ], axis, rate, self.ball)[Z]

    def _dense(self, t) -> np.ndarray:
        """States (N, 9) at times t (N,) from the quintic Hermite interpolant (cheap, ~1e-6 m)."""
        return self._hermite(self._all_nodes, t[:, None])[:, 0]

    def first_time(self, function, rate, start, end, iterations: int = 4) -> np.ndarray:
        """
        Find the first time in [start, end] (N,) at which ``function`` rises through 0.

        ``function`` takes states (N, 9), or (M, N, 9) for M states of each row; ``rate`` is its
        time derivative; inf where it does not rise through 0. The nodes bracket the time,
        Newton's method on the dense output finds it, a final Newton step on the exact state
        polishes it.
        """
        start = np.broadcast_to(np.asarray(start, dtype=float), (self._n,))
        end = np.broadcast_to(np.asarray(end, dtype=float), (self._n,))
        path = self._reach(np.where(np.isfinite(end), end, start))
        nt, npos, nvel, _, nspin = path._all_nodes
        inside = (nt > start[:, None]) & (nt < end[:, None])
        nodes = np.concatenate([npos, nvel, nspin], axis=-1)
        grid = np.concatenate([start[:, None], np.where(inside, nt, start[:, None]),
                               end[:, None]], axis=1)
        rows = np.arange(self._n)
        values = np.concatenate([function(path._dense(start))[:, None],
                                 np.where(inside, function(nodes.transpose(1, 0, 2)).T,
                                          -np.inf),
                                 function(path._dense(end))[:, None]], axis=1)
        # Nodes outside [start, end] sit at start with value -inf: never a crossing's end.
        order = np.argsort(grid, axis=1, kind='stable')
        grid, values = np.take_along_axis(grid, order, 1), np.take_along_axis(values, order, 1)
        crossed = (values[:, 1:] >= 0) & (values[:, :-1] < 0)
        first = np.argmax(crossed, axis=1)
        lo, hi = grid[rows, first], grid[rows, first + 1]
        # From the secant, inside the bracket: at its ends a bounce may change the rate.
        below, above = values[rows, first], values[rows, first + 1]
        with np.errstate(divide='ignore', invalid='ignore'):
            t = np.where(above > below, lo + (hi - lo) * -below / (above - below), hi)
        t = np.where(np.isfinite(t), np.clip(t, lo, hi), hi)
        for exact in [False] * iterations + [True]:
            q = path._states(t[:, None])[:, 0] if exact else path._dense(t)
            slope = rate(q)
            t = np.clip(t - function(q) / np.where(slope != 0, slope, 1.0), lo, hi)
        already = values[:, 0] >= 0
        return np.where(already, start, np.where(crossed.any(axis=1), t, np.inf))

    def plane_crossing(self, point, normal) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the first time the ball centre reaches a vertical plane, and the state then.

        The plane goes through ``point`` (..., 3) with the horizontal ``normal`` (..., 3), both
        broadcasting against the batch (one plane, or one per path); the crossing is where
        n . (p - point) rises through 0 (the ball already beyond it crosses at t = 0).
        ((...), (..., 9)); inf and NaN where never.
        """
        offset, normal = _plane(point, normal, self.batch_shape)
        _, landed, rolling = self._reach(np.inf)._landings
        t = self.first_time(
            lambda q: np.sum(q[..., HORIZONTAL] * normal, -1) - offset,
            lambda q: np.sum(q[..., HORIZONTAL_VELOCITY] * normal, -1), 0.0, landed)
        # On the roll the motion is known in closed form (:func:`roll_time` inverts it).
        velocity = rolling[:, HORIZONTAL_VELOCITY]
        with np.errstate(divide='ignore', invalid='ignore'):
            rate = np.sum(velocity * normal, -1)
            gap = offset - np.sum(rolling[:, HORIZONTAL] * normal, -1)
            roll = roll_time(np.hypot(*velocity.T), self.ball.rolling_deceleration, gap / rate)
        t = np.where(np.isfinite(t) | ~(rate > 0), t, landed + roll)
        state = self._states(np.where(np.isfinite(t), t, 0.0)[:, None])[:, 0]
        t = t.reshape(self.batch_shape)
        return t, np.where(np.isfinite(t)[..., None],
                           state.reshape(self.batch_shape + (SIZE,)), np.nan)

    def bounce_events(self, until: float = np.inf):
        """Return the bounces up to ``until`` and the landing, as the automaton's BounceEvents."""
        from turtle_kick.model.ball.automaton import BounceEvents
        path = self._reach(np.full(self._n, until))
        arcs = path.arcs
        times = np.column_stack([a.time for a in arcs]) if arcs else np.zeros((self._n, 0))
        keep = np.isfinite(times) & (times <= until)     # inf: the row had landed before
        count = keep.sum(1)
        before = np.where(keep[..., None], np.stack([a.before for a in arcs], 1), np.nan)
        after = np.where(keep[..., None], np.stack([a.after for a in arcs], 1), np.nan)
        index = path._landings[0]
        landed = (index >= 1) & (index <= count)
        return BounceEvents(np.where(keep, times, np.nan), before, after, count, landed)


def _plane(point, normal, batch_shape):
    """Return a vertical plane's offset n . point (N,) and unit horizontal normal (N, 2)."""
    normal = np.asarray(normal, dtype=float)[..., HORIZONTAL]
    normal = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
    offset = np.sum(np.asarray(point, dtype=float)[..., HORIZONTAL] * normal, -1)
    n = int(np.prod(batch_shape))
    return (np.broadcast_to(offset, batch_shape).reshape(n),
            np.broadcast_to(normal, batch_shape + (2,)).reshape(n, 2))


def integrate_air_path(q0, ball: Ball, until=-np.inf, bounces: int = 0, max_step: float = 0.3,
                       min_steps: int = 2) -> AirPath:
    """
    Integrate the paths of balls kicked into states q0 (..., 9) in air; return the AirPath.

    Every row is integrated arc by arc past time ``until`` (broadcasting against the batch) and
    its bounce ``bounces``, or to its landing; the default, none. Later questions extend the
    path as far as they need (:meth:`AirPath.extended`).
    """
    return AirPath(q0, ball, max_step, min_steps).extended(until, bounces)


#: The name callers know: ``AirTrajectory(q0, ball)`` is the path with no arc yet integrated.
AirTrajectory = AirPath
