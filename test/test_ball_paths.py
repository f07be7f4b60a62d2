"""
The two ball paths behind one interface (BallPath): the closed form and the integrated air path.

Consistency tests: with the air off, the integrated path flies the closed form's own model (eq. 1
and the grip bounce, eq. 12), so both must give the same answers to every named question. The
plane crossing is checked against an independent truth, brute-force sampling of each path.
"""
import contextlib
import dataclasses
from unittest import mock

from hypothesis import example, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from turtle_kick.files.config import load_section
from turtle_kick.model.air import trajectory
from turtle_kick.model.air.trajectory import AirPath, integrate_air_path
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.path import ball_path, BallPath
from turtle_kick.model.ball.state import POSITION, SPIN, VZ, Z
from turtle_kick.model.ball.trajectory import Trajectory

PAPER = Ball()                                                  # no air, grip bounces
TURF = load_section(Ball, 'ball', 'ball.yaml')                  # real air on FIFA turf
R = PAPER.radius


@contextlib.contextmanager
def _on_arrays():
    """Integrate every batch on the arrays back end, however few its rows."""
    with mock.patch.object(trajectory, '_ROWS_ON_FLOATS', 0):
        yield


def kick(speed, elevation, heading=0.0, spin=(0.0, 0.0, 0.0), height=0.0):
    v = speed * np.array([np.cos(elevation) * np.cos(heading),
                          np.cos(elevation) * np.sin(heading), np.sin(elevation)])
    return np.array([0.25, 0.0, R + height, *v, *spin])


def test_both_paths_answer_the_interface_and_are_values():
    q0 = np.stack([kick(6.0, 0.6, 0.1, (0, -20, 3)), kick(3.0, 1.0)])
    closed, air = Trajectory(q0, PAPER), AirPath(q0, TURF)
    assert isinstance(closed, BallPath) and isinstance(air, BallPath)
    assert isinstance(ball_path(q0, PAPER), Trajectory)
    assert isinstance(ball_path(q0, TURF), AirPath)
    for path in (closed, air):
        with pytest.raises(ValueError):
            path.q0[0, 0] = 1.0                                 # read-only
        with pytest.raises(dataclasses.FrozenInstanceError):
            path.ball = TURF
    assert q0.flags.writeable                                   # the caller's array is untouched
    # Questions extend a new path, not this one: it keeps the arcs it was made with.
    two = integrate_air_path(q0, TURF, bounces=2)
    assert len(air.arcs) == 0 and len(two.arcs) == 2
    np.testing.assert_array_equal(air.bounce_time(np.array([3, 3])), two.bounce_time(3))
    assert len(air.arcs) == 0 and len(two.arcs) == 2
    # The landing time as far as integrated: known where the ball landed by bounce 3.
    assert np.all(np.isinf(AirPath(q0, TURF).landing_time))
    known = air.landing_time
    np.testing.assert_array_equal(known, np.where(np.isfinite(known),
                                                  air.bounce_time(air.landing), np.inf))
    longer = two.extended(bounces=4)
    assert len(longer.arcs) == 4 and len(two.arcs) == 2
    assert all(a is b for a, b in zip(longer.arcs, two.arcs))  # the arcs themselves shared
    for array in longer.arcs[0].block:
        assert not array.flags.writeable


@settings(max_examples=25, deadline=None)
@example(speed=6.75, elevation=1.25, heading=-0.4375, spin=(11.0, 0.0, 0.0), height=0.0,
         roll=0.0, batch=False)     # crosses a plane just before a bounce that turns it
@example(speed=1.0, elevation=1.0, heading=0.0, spin=(9.83491385555707e-135, 0.0, 0.0),
         height=0.0, roll=0.0, batch=False)         # crosses y = -3 m after 5.8e135 s of roll
@given(speed=st.floats(1.0, 12.0), elevation=st.floats(0.05, 1.3), heading=st.floats(-0.5, 0.5),
       spin=st.tuples(*[st.floats(-40.0, 40.0)] * 3), height=st.floats(0.0, 1.0),
       roll=st.sampled_from([0.0, 0.77]), batch=st.booleans())
def test_without_air_both_paths_give_the_same_answers(speed, elevation, heading, spin, height,
                                                      roll, batch):
    """Consistency: the integrated path with zero drag and lift is the closed form's model."""
    ball = dataclasses.replace(PAPER, rolling_deceleration=roll)
    q = kick(speed, elevation, heading, spin, height)
    q0 = np.stack([q, kick(4.0, 0.5)]) if batch else q     # the array and the float scheme
    closed, air = Trajectory(q0, ball), AirPath(q0, ball)
    landing = closed.landing
    np.testing.assert_array_equal(air.landing, landing)
    for k in range(1, 5):
        np.testing.assert_allclose(air.bounce_time(k), closed.bounce_time(k), rtol=0,
                                   atol=1e-10)
    horizon = float(np.max(closed.bounce_time(landing))) + 1.0
    times = np.linspace(0.0, horizon, 37)
    np.testing.assert_allclose(air.states_at(times), closed.states_at(times), rtol=0, atol=1e-9)
    ours, theirs = air.bounce_events(horizon), closed.bounce_events(horizon)
    np.testing.assert_array_equal(ours.count, theirs.count)
    np.testing.assert_array_equal(ours.landed, theirs.landed)
    events = ours.time.shape[1]
    np.testing.assert_allclose(ours.time, theirs.time[:, :events], rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.before, theirs.before[:, :events], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.after, theirs.after[:, :events], rtol=0, atol=1e-9)
    for k in range(3):
        if np.all(k < landing):
            for a, b in zip(air.apex(k), closed.apex(k)):
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    for point, normal in (([2.0, 0.0, 0.0], [1.0, 0.0, 0.0]), ([1.0, 0.5, 0.0], [1.0, 1.0, 0.0]),
                          ([0.0, -3.0, 0.0], [0.0, -1.0, 0.0])):
        (t_air, s_air), (t_closed, s_closed) = (air.plane_crossing(point, normal),
                                                closed.plane_crossing(point, normal))
        np.testing.assert_array_equal(np.isfinite(t_air), np.isfinite(t_closed))
        # Relative too: a ball rolling on forever with a tiny sideways speed crosses at 1e135 s.
        np.testing.assert_allclose(t_air, t_closed, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(s_air, s_closed, rtol=1e-12, atol=1e-9)


def _batch(rng, n, ball):
    speed, elevation = rng.uniform(1.0, 12.0, n), rng.uniform(0.05, 1.2, n)
    heading = rng.uniform(-0.6, 0.6, n)
    q = np.zeros((n, 9))
    q[:, 0], q[:, Z] = 0.25, ball.radius + rng.uniform(0.0, 0.5, n)
    q[:, 3] = speed * np.cos(elevation) * np.cos(heading)
    q[:, 4] = speed * np.cos(elevation) * np.sin(heading)
    q[:, VZ] = speed * np.sin(elevation)
    q[:, SPIN] = rng.uniform(-40.0, 40.0, (n, 3))
    return q


@pytest.mark.slow                                       # 5-8 s for an integrated path
@pytest.mark.parametrize('ball, closed', [(PAPER, True), (PAPER, False), (TURF, False),
                                          (TURF.airless(), True)],
                         ids=['closed form', 'integrated, no air', 'air', 'closed form, roll'])
def test_plane_crossing_is_the_first_sample_beyond_the_plane(ball, closed):
    """
    The crossing of a batch of paths with one vertical plane each against dense samples.

    Independent truth: the first of the path's own states, sampled every ~0.25 ms, that lies
    beyond the plane. Planes ahead, behind (crossed at once), sideways and out of reach.
    """
    rng = np.random.default_rng(7)
    n = 24
    q0 = _batch(rng, n, ball)
    path = Trajectory(q0, ball) if closed else AirPath(q0, ball)
    angle = rng.uniform(-1.2, 1.2, n) + np.where(np.arange(n) % 6 == 5, np.pi, 0.0)
    normal = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(n)])
    point = q0[:, POSITION] + normal * rng.uniform(-0.5, 12.0, n)[:, None]
    point[:, Z] = rng.uniform(0.0, 2.0, n)                     # the height does not matter
    t, state = path.plane_crossing(point, normal)              # (N,), (N, 9)
    assert t.shape == (n,) and state.shape == (n, 9)
    rest = float(np.max(path.bounce_time(path.landing)))
    speed = np.max(np.hypot(*path.state_at(np.full(n, rest))[:, 3:5].T))
    end = rest + (speed / ball.rolling_deceleration if ball.rolling_deceleration else 20.0)
    times = np.linspace(0.0, end, 120_001)
    gaps = np.einsum('nmc,nc->nm', path.states_at(times)[..., 0:2] - point[:, None, 0:2],
                     normal[:, 0:2])
    beyond = gaps >= 0
    crosses = beyond.any(1)
    np.testing.assert_array_equal(np.isfinite(t), crosses)
    first = np.argmax(beyond, 1)
    step = times[1]
    for i in np.flatnonzero(crosses):
        if first[i] == 0:
            assert t[i] == 0.0
            continue
        assert times[first[i] - 1] - 1e-9 <= t[i] <= times[first[i]] + 1e-9, i
        gap = np.dot(state[i, 0:2] - point[i, 0:2], normal[i, 0:2])
        assert abs(gap) < 1e-9 + 1e-6 * (not closed)
        np.testing.assert_allclose(state[i], path.state_at(np.full(n, t[i]))[i], atol=1e-9)
    assert np.all(np.isnan(state[~crosses]))
    assert step < 2e-3
    assert crosses.sum() >= n // 2 and (~crosses).sum() >= 1 and np.sum(first == 0) >= 1


@settings(max_examples=25, deadline=None)
@given(speed=st.floats(1.0, 12.0), elevation=st.floats(0.05, 1.3), heading=st.floats(-0.5, 0.5),
       spin=st.tuples(*[st.floats(-40.0, 40.0)] * 3), height=st.floats(0.0, 1.0),
       friction=st.sampled_from([0.05, 0.6, np.inf]))
def test_the_float_and_the_batch_arithmetic_of_the_one_scheme_agree(speed, elevation, heading,
                                                                    spin, height, friction):
    """
    One state runs the scheme on floats, a batch on arrays (two equal forms of its quadrature).

    The same kick alone and in a batch: the same bounces to rounding, over 3 bounces in air.
    """
    ball = dataclasses.replace(TURF, bounce_friction=friction)
    q = kick(speed, elevation, heading, spin, height)
    alone, batch = AirPath(q, ball), AirPath(np.stack([q, kick(5.0, 0.4)]), ball)
    ours = alone.bounce_events()
    with _on_arrays():
        theirs = batch.bounce_events()
    count = int(ours.count[0])
    assert count == theirs.count[0] and ours.landed[0] == theirs.landed[0]
    scale = 1.0 + np.abs(theirs.before[0, :count])
    np.testing.assert_allclose(ours.time[0, :count], theirs.time[0, :count], rtol=0, atol=1e-12)
    assert np.all(np.abs(ours.before[0, :count] - theirs.before[0, :count]) < 1e-11 * scale)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), rows=st.integers(2, 16),
       friction=st.sampled_from([0.05, 0.6, np.inf]))
def test_a_small_batch_row_by_row_is_the_batch_on_arrays(seed, rows, friction):
    """
    A few rows integrate their arcs one at a time on floats: the arrays back end's answers.

    Kicks from rolling to 12 m/s and up to 1 m high, so that the rows land at different arcs
    (a row down repeats its last node while the others fly on).
    """
    ball = dataclasses.replace(TURF, bounce_friction=friction)
    rng = np.random.default_rng(seed)
    q = np.stack([kick(rng.uniform(0.5, 12.0), rng.uniform(0.0, 1.3), rng.uniform(-0.5, 0.5),
                       rng.uniform(-40.0, 40.0, 3), rng.uniform(0.0, 1.0)) for _ in range(rows)])
    times = np.linspace(0.0, 4.0, 41)
    ours = AirPath(q, ball)
    ours_events, ours_states = ours.bounce_events(), ours.states_at(times)
    with _on_arrays():
        theirs = AirPath(q, ball)
        theirs_events, theirs_states = theirs.bounce_events(), theirs.states_at(times)
    np.testing.assert_array_equal(ours_events.count, theirs_events.count)
    np.testing.assert_array_equal(ours_events.landed, theirs_events.landed)
    np.testing.assert_array_equal(np.isfinite(ours_events.time), np.isfinite(theirs_events.time))
    known = np.isfinite(theirs_events.time)
    np.testing.assert_allclose(ours_events.time[known], theirs_events.time[known], rtol=0,
                               atol=1e-11)
    np.testing.assert_allclose(ours_events.before[known], theirs_events.before[known], rtol=0,
                               atol=1e-9)
    np.testing.assert_allclose(ours_states, theirs_states, rtol=0, atol=1e-9)
