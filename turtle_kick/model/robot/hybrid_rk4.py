"""
Fixed-step RK4 for a batch of hybrid automata, with located mode switches.

Every row of the batch is one system with its own time, continuous state ``y`` (n_state,),
discrete modes (n_modes,) and constant parameters (n_params,), all stored column-wise as
(n, k) arrays for the k rows still running. Within a step the modes are constant, so each RK4
step integrates a smooth vector field. A mode switch happens where a guard g crosses from
g > 0 to g <= 0: the crossing is located on the step's cubic Hermite interpolant (from the
states and rates at both ends) by a few Illinois (modified regula falsi) iterations, the row is
re-stepped by RK4 up to that instant, the switch is applied, and the row continues from there
with its full step. This keeps RK4's accuracy across the jumps of the vector field (e.g. the
damper force at first contact) that would otherwise cost one order of the step size. The
interpolant is only as good as the step's end state: a system must choose its steps so that
none jumps across a change of its vector field that no guard marks (e.g. a friction force that
reverses where a slip passes zero).

A system supplies:

``step(modes, aux) -> dt (k,)``
    the RK4 step each row takes from a state with these modes and aux values.
``rates(y, modes, params) -> (dydt, aux)``
    dydt (n_state, k) and the auxiliary values (n_aux, k) its guards, steps and end test need.
``derivatives(y, modes, params) -> dydt``
    dydt alone (the inner RK4 stages need no aux values).
``guards(aux0, aux1, modes) -> (g0, g1)``
    guard values (n_guards, k) at the start and end of a step, from the aux values there.
``switch(guard, y, modes, aux, t, ids)``
    apply the mode switch of guard number ``guard`` in place to the rows given, at their
    crossing (``aux`` there, on the interpolant; ``ids`` their rows in the whole batch).
``advance(dt, modes, ids)``
    bookkeeping after a step of length dt (k,) taken in ``modes``.
``finished(aux) -> bool (k,)``
    rows that have nothing left to do.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

#: Illinois iterations that locate a guard crossing on a step's interpolant.
LOCATE_ITERATIONS = 2


class HybridSystem(Protocol):
    def step(self, modes, aux): ...
    def rates(self, y, modes, params): ...
    def derivatives(self, y, modes, params): ...
    def guards(self, aux0, aux1, modes): ...
    def switch(self, guard, y, modes, aux, t, ids): ...
    def advance(self, dt, modes, ids): ...
    def finished(self, aux): ...


def integrate(system: HybridSystem, y, modes, params, horizon: float):
    """
    Integrate every row from t = 0 until it is finished or reaches ``horizon`` [s].

    Returns the final states, modes and times of all rows (copies of the inputs' shapes).
    """
    y, modes, params = (np.array(a, dtype=float) for a in (y, modes, params))
    out_y, out_modes, out_t = y.copy(), modes.copy(), np.zeros(y.shape[1])
    ids = np.arange(y.shape[1])
    t = np.zeros(ids.size)
    rates, aux = system.rates(y, modes, params)
    running = ~system.finished(aux)
    while True:
        if not running.all():
            done = ~running
            out_y[:, ids[done]], out_modes[:, ids[done]], out_t[ids[done]] = (
                y[:, done], modes[:, done], t[done])
            ids, t, y, modes, params, rates, aux = (
                a[..., running] for a in (ids, t, y, modes, params, rates, aux))
        if ids.size == 0:
            return out_y, out_modes, out_t
        dt = np.minimum(system.step(modes, aux), horizon - t)
        y_end = _rk4(system, y, rates, modes, params, dt)
        rates_end, aux_end = system.rates(y_end, modes, params)
        g0, g1 = system.guards(aux, aux_end, modes)
        crossed = (g0 > 0) & (g1 <= 0)
        hit = crossed.any(axis=0)
        switched = None
        if hit.any():
            dt = dt.copy()
            dt[hit], y_end[:, hit], rates_end[:, hit], aux_end[:, hit], switched = (
                _switch_at_crossing(system, y[:, hit], rates[:, hit], aux[:, hit],
                                    y_end[:, hit], rates_end[:, hit], g0[:, hit], g1[:, hit],
                                    crossed[:, hit], modes[:, hit], params[:, hit], dt[hit],
                                    t[hit], ids[hit]))
        system.advance(dt, modes, ids)
        if switched is not None:
            modes[:, hit] = switched
        t = t + dt
        y, rates, aux = y_end, rates_end, aux_end
        running = ~system.finished(aux) & (t < horizon * (1 - 1e-12))


def _rk4(system, y, rates, modes, params, dt):
    """One classical RK4 step of length dt (k,) from y with rates(y) = ``rates``."""
    half = 0.5 * dt
    k2 = system.derivatives(y + half * rates, modes, params)
    k3 = system.derivatives(y + half * k2, modes, params)
    k4 = system.derivatives(y + dt * k3, modes, params)
    return y + dt / 6 * (rates + 2 * (k2 + k3) + k4)


def _hermite(y0, f0, y1, f1, theta, dt):
    """Evaluate the step's cubic Hermite interpolant at the fractions theta (k,)."""
    t2, t3 = theta * theta, theta * theta * theta
    return ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + theta) * dt * f0
            + (3 * t2 - 2 * t3) * y1 + (t3 - t2) * dt * f1)


def _switch_at_crossing(system, y0, f0, aux0, y1, f1, g0, g1, crossed, modes, params, dt, t,
                        ids):
    """
    Locate the earliest guard crossing of each row, step there and switch its mode.

    The crossing is found on the step's Hermite interpolant; the row is then re-stepped there
    by RK4. Returns the shortened steps, the states, rates and aux values after the switch, and
    the new modes.
    """
    estimate = np.where(crossed, g0 / np.where(crossed, g0 - g1, 1.0), np.inf)
    guard = np.argmin(estimate, axis=0)
    cols = np.arange(guard.size)
    lo, hi = np.zeros(guard.size), np.ones(guard.size)
    g_lo, g_hi = g0[guard, cols], g1[guard, cols]
    last_before = np.zeros(guard.size, dtype=bool)
    for iteration in range(LOCATE_ITERATIONS):
        theta = lo + (hi - lo) * g_lo / (g_lo - g_hi)
        aux = system.rates(_hermite(y0, f0, y1, f1, theta, dt), modes, params)[1]
        g = system.guards(aux0, aux, modes)[1][guard, cols]
        before = g > 0
        # Illinois: when the same end is replaced twice running, halve the other end's value.
        again = (before == last_before) & (iteration > 0)
        g_hi = np.where(before, np.where(again, 0.5 * g_hi, g_hi), g)
        g_lo = np.where(before, g, np.where(again, 0.5 * g_lo, g_lo))
        lo, hi = np.where(before, theta, lo), np.where(before, hi, theta)
        last_before = before
    dt = dt * (lo + (hi - lo) * g_lo / (g_lo - g_hi))
    y = _rk4(system, y0, f0, modes, params, dt)
    modes = modes.copy()
    for number in np.unique(guard):
        rows = guard == number
        sub_y, sub_modes = y[:, rows], modes[:, rows]
        system.switch(int(number), sub_y, sub_modes, aux[:, rows], t[rows] + dt[rows], ids[rows])
        y[:, rows], modes[:, rows] = sub_y, sub_modes
    rates, aux = system.rates(y, modes, params)
    return dt, y, rates, aux, modes
