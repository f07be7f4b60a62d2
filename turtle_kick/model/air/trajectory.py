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
in one (stages, 3, N) array and the nodes preallocated. A single state runs on floats
(``math``), where numpy's per-call cost would dominate. The run is extended lazily, arc by arc,
as far as the questions asked need it. A state at a time is one step of the scheme from the
node before it (full order); a batch of whole paths can instead be interpolated with the same
quintic Hermite polynomial between the nodes and their steps' midpoints (``states_at(times,
interpolate=True)``: within ~4e-7 m of those steps, one step per node instead of one per
state). The spin keeps its axis and decays exponentially on an arc.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import DOP853
from turtle_kick.model.air.forces import acceleration, spin_axis_and_rate, spin_decay
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.bounce import friction_bounce_velocity_and_spin
from turtle_kick.model.ball.flight import fall_time, time_to_floor
from turtle_kick.model.ball.hermite import polyval, quintic
from turtle_kick.model.ball.rolling import rolled

#: The tableau (DOP853's): the nodes c_i, the stage weights a_ij, the weights b_i and b A.
_TABLEAU_C = [float(c) for c in DOP853.C]
_BATCH_A, _BATCH_B = np.array(DOP853.A, dtype=float), np.array(DOP853.B, dtype=float)
_BATCH_BA = _BATCH_B @ _BATCH_A
#: Safety bound on the steps of one arc (a backspin lob flies longer than in vacuum).
_MAX_STEPS_FACTOR = 6
_NEWTON_ITERATIONS = 8
#: Longest step in units of |v_h| / g, the distance of |v|'s branch points from the real axis:
#: 2.5 left 1.3e-6 m against solve_ivp on a 2 m/s lob from 1 m (|v_h| 1.5 m/s); 1.5 keeps
#: 2.4e-7 m on 120 random slow kicks (1-3.5 m/s, up to 1 m high, any friction).
_BRANCH_POINT_STEP = 1.5
#: Shortest step [s]: where the horizontal speed vanishes (a vertical lob) |v| has a kink.
_SHORTEST_STEP = 0.05


class _Floats:
    """The arithmetic back end of a single state: Python floats, the stages a list."""

    exp, sqrt = staticmethod(math.exp), staticmethod(math.sqrt)
    #: The tableau as sparse rows [(stage, weight)] for the stage sums below.
    a = [[(j, float(w)) for j, w in enumerate(row) if w != 0] for row in DOP853.A]
    b = [(i, float(w)) for i, w in enumerate(DOP853.B) if w != 0]
    ba = [(i, float(w)) for i, w in enumerate(_BATCH_BA) if w != 0]

    @staticmethod
    def where(condition, a, b):
        return a if condition else b

    @staticmethod
    def first_stage(accel):
        return [tuple(accel)]

    @staticmethod
    def set_stage(stages, i, k):
        stages.append(k)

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
    """The arithmetic back end of a batch: (3, ...) arrays, the stages one (stages, 3, ...)."""

    exp, sqrt, where = staticmethod(np.exp), staticmethod(np.sqrt), staticmethod(np.where)
    a = [_BATCH_A[i, :i] for i in range(len(_TABLEAU_C))]
    b, ba = _BATCH_B, _BATCH_BA

    @staticmethod
    def first_stage(accel):
        stages = np.empty((len(_TABLEAU_C),) + np.shape(accel))
        stages[0] = accel
        return stages

    @staticmethod
    def set_stage(stages, i, k):
        stages[i, 0], stages[i, 1], stages[i, 2] = k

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
    arrays, t, h, ``arc_start`` and ``rate`` broadcasting against (...)). Since sum(b) = 1, the
    position's quadrature p + h sum_i b_i v_i is p + h v + h^2 (b A) k.
    """
    stages = xp.first_stage(accel)
    since = t - arc_start
    for i in range(1, len(_TABLEAU_C)):
        w = xp.axpy(v, h, xp.combine(xp.a[i], stages))
        decay = spin_decay(since + _TABLEAU_C[i] * h, ball, xp.exp)
        xp.set_stage(stages, i, acceleration(w[0], w[1], w[2], axis, rate * decay, ball,
                                             xp.exp, xp.sqrt))
    return (xp.axpy(xp.axpy(p, h, v), h * h, xp.combine(xp.ba, stages)),
            xp.axpy(v, h, xp.combine(xp.b, stages)))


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
    t, accel = t0, acceleration(*v, axis, rate, ball, xp.exp, xp.sqrt)
    nodes = ([t], [p], [v], [accel])
    down = done
    for _ in range(_MAX_STEPS_FACTOR * steps):
        if down:
            break
        p, v = _step(t, p, v, accel, h, t0, axis, rate, ball, xp)
        t = t + h
        accel = acceleration(*v, axis, rate * spin_decay(t - t0, ball, xp.exp), ball,
                             xp.exp, xp.sqrt)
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


class AirTrajectory:
    """
    Integrated run of the ball in air for a batch of initial states (..., 9), extended lazily.

    The same questions as :class:`~turtle_kick.model.ball.trajectory.Trajectory` answers in
    closed form: states at times, bounce times, apexes; times are measured from the kick.
    """

    def __init__(self, q0, ball: Ball, max_step: float = 0.3, min_steps: int = 2):
        self.q0 = np.asarray(q0, dtype=float)
        if self.q0.shape[-1:] != (9,):
            raise ValueError(f'a ball state has 9 components, got shape {self.q0.shape}')
        if not np.all(np.isfinite(self.q0)):
            raise ValueError('ball state is not finite')
        self.ball, self.max_step, self.min_steps = ball, float(max_step), int(min_steps)
        flat = self.q0.reshape(-1, 9)
        time_to_floor(flat[:, 2], flat[:, 5], ball.radius, ball.gravity)   # rejects z < R
        self._n = flat.shape[0]
        self._xp = _Floats if self._n == 1 else _Arrays
        pick = (lambda c: float(flat[0, c])) if self._n == 1 else (lambda c: flat[:, c].copy())
        self._t = pick(0) * 0.0
        self._p, self._v, self._w = (tuple(pick(c) for c in range(first, first + 3))
                                     for first in (0, 3, 6))
        self._landed = np.zeros(self._n, dtype=bool)
        self.landing_time = np.full(self._n, np.inf)
        self._landing_state = np.full((self._n, 9), np.nan)
        self._landing_index = np.full(self._n, -1)
        self._arcs, self._before, self._after, self._times = [], [], [], []
        self._nodes = self._refined = None
        self._blocks, self._refined_blocks = [], []

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.q0.shape[:-1]

    # -- integration ---------------------------------------------------------------------

    def _extend_arc(self) -> None:
        """Integrate every row's next arc and apply the bounce at its end."""
        xp, ball = self._xp, self.ball
        done = bool(self._landed[0]) if xp is _Floats else self._landed.copy()
        axis, rate = spin_axis_and_rate(*self._w, xp.sqrt)
        t_est, _ = fall_time(xp.where(self._p[2] > ball.radius, self._p[2] - ball.radius, 0.0),
                             self._v[2], ball.gravity, xp.sqrt)
        # |v| has branch points at the apex +- i |v_h| / g (complex time): steps of a few
        # |v_h| / g at most keep a slow lob as accurate as a fast kick.
        speed_h = xp.sqrt(self._v[0] ** 2 + self._v[1] ** 2)
        longest = np.minimum(self.max_step, np.maximum(_BRANCH_POINT_STEP * speed_h / ball.gravity,
                                                       _SHORTEST_STEP))
        steps = np.maximum(self.min_steps, np.ceil(t_est / longest))
        h = xp.where(done, 0.0, t_est / steps)
        nodes = _integrate_arc(self._t, self._p, self._v, (axis, rate), h, done, ball,
                               int(np.max(steps)), xp)
        j, t_hit, p_hit, v_hit = _impact(nodes, (axis, rate), ball, xp)
        keep = spin_decay(t_hit - self._t, ball, xp.exp)
        w_hit = tuple(w * keep for w in self._w)
        (vx, vy, vz), after_w = friction_bounce_velocity_and_spin(v_hit, w_hit, ball,
                                                                  xp.sqrt, xp.where)
        lands = (vz < ball.rolling_speed) & ~np.asarray(done)
        after_v = (vx, vy, xp.where(vz < ball.rolling_speed, 0.0, vz))
        self._arcs.append((nodes, j, (t_hit, p_hit, v_hit, w_hit), axis, rate, self._w))
        self._nodes = self._refined = None
        before = np.column_stack(np.broadcast_arrays(*p_hit, *v_hit, *w_hit))
        after = np.column_stack(np.broadcast_arrays(*p_hit, *after_v, *after_w))
        self._times.append(np.where(done, np.inf, np.reshape(t_hit, -1)))
        self._before.append(before), self._after.append(after)
        lands = np.reshape(lands, -1)
        self.landing_time[lands] = np.reshape(t_hit, -1)[lands] if self._n > 1 else t_hit
        self._landing_state[lands] = after[lands]
        self._landing_index[lands] = len(self._times)
        self._landed |= lands
        self._t = t_hit
        self._p, self._v, self._w = p_hit, after_v, after_w

    def _block(self, nodes, j, impact, axis, rate, spin):
        """One arc's nodes as (N, m) and (N, m, 3) arrays, the impact after step j."""
        times, positions, velocities, accelerations = nodes
        t_hit, p_hit, v_hit, w_hit = impact
        a_hit = acceleration(*v_hit, axis, rate * spin_decay(t_hit - times[0], self.ball),
                             self.ball)
        count = len(times)
        t = np.reshape(np.array(times, dtype=float).T, (self._n, count))
        spin_keep = spin_decay(t - t[:, :1], self.ball)
        block = [t]
        for values, value_hit in zip((positions, velocities, accelerations),
                                     (p_hit, v_hit, a_hit)):
            block.append(np.asarray(values, dtype=float).reshape(count, 3, self._n)
                         .transpose(2, 0, 1))
        w0 = np.column_stack(np.broadcast_arrays(*(np.reshape(w, -1) for w in spin)))
        block.append(w0[:, None, :] * spin_keep[..., None])
        after = np.arange(count)[None, :] > np.reshape(j, (-1, 1))
        hit = [np.reshape(t_hit, (-1, 1))] + [
            np.column_stack(np.broadcast_arrays(*(np.reshape(x, -1) for x in value)))[:, None]
            for value in (p_hit, v_hit, a_hit, w_hit)]
        return [np.where(after if b.ndim == 2 else after[..., None], hv, b)
                for b, hv in zip(block, hit)]

    def _extend_until(self, until) -> None:
        """Integrate arcs until each row is past time ``until`` (N,) or has landed."""
        until = np.broadcast_to(until, (self._n,))
        for _ in range(1000):
            end = self._times[-1] if self._times else np.zeros(self._n)
            if np.all(self._landed | (end > until)):
                return
            self._extend_arc()
        raise RuntimeError('the ball never came to rest')

    def _extend_bounces(self, k: int) -> None:
        while len(self._times) < k and not np.all(self._landed):
            self._extend_arc()

    def _all_nodes(self):
        if self._nodes is None:
            self._nodes = [np.concatenate(parts, axis=1) for parts in zip(*self._arc_blocks())]
        return self._nodes

    def _arc_blocks(self):
        """Return each arc's nodes (:meth:`_block`), each made once."""
        for arc in self._arcs[len(self._blocks):]:
            self._blocks.append(self._block(*arc))
        return self._blocks

    def _refined_nodes(self):
        """
        Return the nodes with the scheme's own midpoint of every step between them.

        One step of the tableau from each node over half its step (and the force there), made
        once per arc: the quintic Hermite interpolant on half steps is 2^6 = 64 times closer
        than on whole ones. Between two arcs the bounce is a step of length 0.
        """
        if self._refined is None:
            blocks = self._arc_blocks()
            for block in blocks[len(self._refined_blocks):]:
                self._refined_blocks.append(self._refine(block))
            parts = []
            for k, refined in enumerate(self._refined_blocks):
                if k:
                    parts.append([whole[:, -1:] for whole in blocks[k - 1]])
                parts.append(refined)
            self._refined = [np.concatenate(part, axis=1) for part in zip(*parts)]
        return self._refined

    def _refine(self, block):
        """Return one arc's nodes (N, m) with their steps' midpoints between them (N, 2m - 1)."""
        nt, npos, nvel, nacc, nspin = block
        t0 = nt[:, :-1]
        h = nt[:, 1:] - t0
        half = np.where(np.isfinite(h) & (h > 0), 0.5 * h, 0.0)
        spin = nspin[:, :-1]
        axis, rate = spin_axis_and_rate(spin[..., 0], spin[..., 1], spin[..., 2])
        axis = np.array(axis)
        p, v = _step(t0, np.moveaxis(npos[:, :-1], -1, 0), np.moveaxis(nvel[:, :-1], -1, 0),
                     np.moveaxis(nacc[:, :-1], -1, 0), half, t0, axis, rate, self.ball, _Arrays)
        keep = spin_decay(half, self.ball)
        a = np.stack(acceleration(*v, axis, rate * keep, self.ball))
        middle = (t0 + half, np.moveaxis(p, 0, -1), np.moveaxis(v, 0, -1), np.moveaxis(a, 0, -1),
                  spin * keep[..., None])
        refined = []
        for whole, mid in zip(block, middle):
            both = np.empty((whole.shape[0], 2 * whole.shape[1] - 1) + whole.shape[2:])
            both[:, 0::2], both[:, 1::2] = whole, mid
            refined.append(both)
        return refined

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
        self._extend_until(np.max(t, axis=1))
        nt, npos, nvel, nacc, nspin = self._all_nodes()
        rows, i = _node_before(nt, t)
        t0 = nt[rows, i]
        rolling = t >= self.landing_time[:, None]
        spin = nspin[rows, i]
        axis, rate = spin_axis_and_rate(spin[..., 0], spin[..., 1], spin[..., 2])
        # The scheme's own step from the node before t (full order, unlike an interpolant).
        p, v = _step(t0, np.moveaxis(npos[rows, i], -1, 0), np.moveaxis(nvel[rows, i], -1, 0),
                     np.moveaxis(nacc[rows, i], -1, 0), np.where(rolling, 0.0, t - t0), t0,
                     np.array(axis), rate, self.ball, _Arrays)
        out = np.empty(t.shape + (9,))
        out[..., 0:3], out[..., 3:6] = np.moveaxis(p, 0, -1), np.moveaxis(v, 0, -1)
        out[..., 6:9] = spin * spin_decay(t - t0, self.ball)[..., None]
        if rolling.any():
            out = np.where(rolling[..., None], self._rolling(t), out)
        return out

    def _rolling(self, t) -> np.ndarray:
        """States (N, Q, 9) of the rolling ball (z = R, slowing to rest) at times t (N, Q)."""
        start = self._landing_state[:, None, :]
        tau = np.maximum(t - self.landing_time[:, None], 0.0)
        speed = np.hypot(start[..., 3], start[..., 4])
        effective, factor = rolled(speed, self.ball.rolling_deceleration, tau)
        out = np.repeat(start, t.shape[1], axis=1)
        out[..., 0:2] += start[..., 3:5] * effective[..., None]
        out[..., 3:5] *= factor[..., None]
        out[..., 2], out[..., 5] = self.ball.radius, 0.0
        out[..., 6], out[..., 7] = -out[..., 4] / self.ball.radius, out[..., 3] / self.ball.radius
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
        midpoints of their steps (:meth:`_refined_nodes`): within ~4e-7 m of those steps,
        for a batch of paths sampled densely (one step per node instead of one per state).
        """
        times = np.asarray(times, dtype=float).reshape(-1)
        if np.any(times < 0):
            raise ValueError('times must be >= 0 (measured from the kick)')
        flat = np.broadcast_to(times, (self._n, times.size))
        states = self._interpolated(flat) if interpolate else self._states(flat)
        return states.reshape(self.batch_shape + (times.size, 9))

    def _interpolated(self, t) -> np.ndarray:
        """States (N, Q, 9) at times t (N, Q) from the refined nodes' quintic interpolant."""
        self._extend_until(np.max(t, axis=1))
        return self._hermite(self._refined_nodes(), t)

    def _hermite(self, nodes, t) -> np.ndarray:
        """States (N, Q, 9) at times t (N, Q) from the quintic Hermite interpolant on nodes."""
        nt, npos, nvel, nacc, nspin = nodes
        rows, i = _node_before(nt, t)
        t0 = nt[rows, i]
        h = nt[rows, i + 1] - t0
        step = np.where(h > 0, h, 1.0)
        theta = np.where(h > 0, (t - t0) / step, 0.0)
        out = np.empty(t.shape + (9,))
        p0, v0, a0 = npos[rows, i], nvel[rows, i], nacc[rows, i]
        p1, v1, a1 = npos[rows, i + 1], nvel[rows, i + 1], nacc[rows, i + 1]
        for c in range(3):
            value, slope = polyval(quintic(p0[..., c], v0[..., c], a0[..., c], p1[..., c],
                                           v1[..., c], a1[..., c], h), theta)
            out[..., c] = value
            out[..., 3 + c] = np.where(h > 0, slope / step, v0[..., c])
        out[..., 6:9] = nspin[rows, i] * spin_decay(t - t0, self.ball)[..., None]
        rolling = t >= self.landing_time[:, None]
        if rolling.any():
            out = np.where(rolling[..., None], self._rolling(t), out)
        return out

    def bounce_time(self, k) -> np.ndarray:
        """Time t_k of bounce k >= 1 (inf past the landing); 0 for k = 0."""
        k = np.asarray(k)
        self._extend_bounces(int(np.max(k, initial=0)))
        table = np.column_stack([np.zeros(self._n)] + self._times + [np.full(self._n, np.inf)])
        shape = np.broadcast_shapes(self.batch_shape, k.shape)
        rows = np.broadcast_to(np.arange(self._n).reshape(self.batch_shape), shape)
        return table[rows, np.minimum(np.broadcast_to(k, shape), table.shape[1] - 1)]

    @property
    def first_impact_time(self) -> np.ndarray:
        return self.bounce_time(np.ones(self.batch_shape, dtype=int))

    @property
    def landing(self) -> np.ndarray:
        """Index K of the landing bounce (integrates until every row has landed)."""
        self._extend_until(np.inf)
        return self._landing_index.reshape(self.batch_shape)

    def arc_index(self, t) -> np.ndarray:
        """Count the bounces at or before time t (the arc the ball is on), up to the landing."""
        flat, shape = self._flat_times(t)
        self._extend_until(np.max(flat, axis=1))
        table = np.column_stack(self._times) if self._times else np.zeros((self._n, 0))
        return self._unflatten(np.sum(table[:, None, :] <= flat[..., None], -1), shape)

    def apex(self, k) -> tuple[np.ndarray, np.ndarray]:
        """Time and centre height of the highest point of arc k (its start if it only falls)."""
        k = np.broadcast_to(np.asarray(k), self.batch_shape).reshape(self._n)
        start, end = self.bounce_time(k), self.bounce_time(k + 1)
        start = np.where(np.isfinite(start), start, self.landing_time)
        end = np.where(np.isfinite(end), end, start)
        t = self.first_time(lambda q: -q[..., 5], lambda q: -self._vertical_acceleration(q),
                            start, end)
        t = np.where(np.isfinite(t), t, start)
        height = self._states(t[:, None])[:, 0, 2]
        return t.reshape(self.batch_shape), height.reshape(self.batch_shape)

    def _vertical_acceleration(self, q):
        axis, rate = spin_axis_and_rate(q[..., 6], q[..., 7], q[..., 8])
        return acceleration(q[..., 3], q[..., 4], q[..., 5], axis, rate, self.ball)[2]

    def _dense(self, t) -> np.ndarray:
        """States (N, 9) at times t (N,) from the quintic Hermite interpolant (cheap, ~1e-6 m)."""
        return self._hermite(self._all_nodes(), t[:, None])[:, 0]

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
        self._extend_until(np.where(np.isfinite(end), end, start))
        nt, npos, nvel, _, nspin = self._all_nodes()
        inside = (nt > start[:, None]) & (nt < end[:, None])
        nodes = np.concatenate([npos, nvel, nspin], axis=-1)
        grid = np.concatenate([start[:, None], np.where(inside, nt, start[:, None]),
                               end[:, None]], axis=1)
        rows = np.arange(self._n)
        values = np.concatenate([function(self._dense(start))[:, None],
                                 np.where(inside, function(nodes.transpose(1, 0, 2)).T,
                                          -np.inf),
                                 function(self._dense(end))[:, None]], axis=1)
        # Nodes outside [start, end] sit at start with value -inf: never a crossing's end.
        order = np.argsort(grid, axis=1, kind='stable')
        grid, values = np.take_along_axis(grid, order, 1), np.take_along_axis(values, order, 1)
        crossed = (values[:, 1:] >= 0) & (values[:, :-1] < 0)
        first = np.argmax(crossed, axis=1)
        lo, hi = grid[rows, first], grid[rows, first + 1]
        t = hi.copy()
        for exact in [False] * iterations + [True]:
            q = self._states(t[:, None])[:, 0] if exact else self._dense(t)
            slope = rate(q)
            t = np.clip(t - function(q) / np.where(slope != 0, slope, 1.0), lo, hi)
        already = values[:, 0] >= 0
        return np.where(already, start, np.where(crossed.any(axis=1), t, np.inf))

    def plane_crossing(self, point, normal) -> tuple[np.ndarray, np.ndarray]:
        """First time the ball centre reaches a vertical plane, and the state then (geometry)."""
        point = np.asarray(point, dtype=float)
        normal = np.asarray(normal, dtype=float)[0:2]
        normal = normal / np.linalg.norm(normal)
        horizon = self._horizon()
        t = self.first_time(lambda q: q[..., 0:2] @ normal - point[0:2] @ normal,
                            lambda q: q[..., 3:5] @ normal, 0.0, horizon)
        state = self._states(np.where(np.isfinite(t), t, 0.0)[:, None])[:, 0]
        t = t.reshape(self.batch_shape)
        return t, np.where(np.isfinite(t)[..., None], state.reshape(self.batch_shape + (9,)),
                           np.nan)

    def _horizon(self):
        """Return a time by which every row has stopped rolling (has landed, if it rolls on)."""
        self._extend_until(np.inf)
        a = self.ball.rolling_deceleration
        speed = np.hypot(self._landing_state[:, 3], self._landing_state[:, 4])
        roll = speed / a if a > 0 else 60.0
        return self.landing_time + roll

    def bounce_events(self, until: float = np.inf):
        """Return the bounces up to ``until`` and the landing, as the automaton's BounceEvents."""
        from turtle_kick.model.ball.automaton import BounceEvents
        self._extend_until(np.full(self._n, until))
        times = np.column_stack(self._times) if self._times else np.zeros((self._n, 0))
        keep = times <= until
        count = keep.sum(1)
        before = np.where(keep[..., None], np.stack(self._before, 1), np.nan)
        after = np.where(keep[..., None], np.stack(self._after, 1), np.nan)
        landed = (self._landing_index >= 1) & (self._landing_index <= count)
        return BounceEvents(np.where(keep, times, np.nan), before, after, count, landed)
