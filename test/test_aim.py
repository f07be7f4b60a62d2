"""The inverse: targets -> initial ball states, round-tripped through the forward model."""
from hypothesis import example, given, settings, strategies as st
import numpy as np
import pytest
from turtle_kick.model.ball import aim as aim_module, Ball
from turtle_kick.model.ball.aim import (
    aim,
    aim_one,
    AimLimits,
    APEX,
    FALLBACK_DESCENDING,
    LOWEST_SPEED,
)
from turtle_kick.model.ball.trajectory import Trajectory

BALL = Ball()
START = (0.25, 0.0)
GRID = np.array([[x, y, z] for x in np.linspace(3, 8, 6) for y in (-1.0, 0.0, 1.5)
                 for z in np.linspace(0.2, 2.0, 5)])


@pytest.mark.parametrize('bounces', [0, 1, 2, 3])
@pytest.mark.parametrize('spin', [(0.0, 0.0, 0.0), (3.0, -25.0, 5.0)])
def test_round_trip_passes_within_a_millimetre_after_exactly_k_bounces(bounces, spin):
    result = aim(GRID, BALL, bounces=bounces, ball_position=START, spin=spin)
    assert result.reachable.mean() > 0.8, set(result.reason)
    ok = result.reachable
    trajectory = Trajectory(result.ball_state[ok], BALL)
    arrival = result.time_of_arrival[ok]
    miss = np.linalg.norm(trajectory.state_at(arrival)[:, :3] - GRID[ok], axis=1)
    assert miss.max() < 1e-3
    np.testing.assert_array_equal(trajectory.arc_index(arrival), bounces)
    speed = np.linalg.norm(result.ball_state[ok, 3:6], axis=1)
    assert speed.max() <= AimLimits().max_speed + 1e-9
    np.testing.assert_array_equal(result.ball_state[ok, 6:9], np.broadcast_to(spin, (ok.sum(), 3)))


def test_direct_shot_reaches_the_apex_when_slow_enough():
    result = aim([4.5, 0.0, 1.510], BALL, ball_position=START)
    assert result.strategy == APEX
    assert (Trajectory(result.ball_state, BALL).state_at(result.time_of_arrival)[5]
            == pytest.approx(0, abs=1e-12))


def test_direct_shot_too_fast_for_the_apex_falls_back_to_the_lower_angle_on_the_way_down():
    target = np.array([6.5, 0.0, 0.551])
    result = aim(target, BALL, ball_position=START)
    assert result.strategy == FALLBACK_DESCENDING
    q0 = result.ball_state
    assert np.linalg.norm(q0[3:6]) == pytest.approx(10.0)
    arrival = Trajectory(q0, BALL).state_at(result.time_of_arrival)
    assert arrival[5] < 0                                   # on the way down
    # The other angle through the target at 10 m/s is steeper and arrives later.
    d, h, v, g = 6.25, 0.551 - BALL.radius, 10.0, BALL.gravity
    high = np.arctan((v * v + np.sqrt(v ** 4 - g * (g * d * d + 2 * h * v * v))) / (g * d))
    assert np.arctan2(q0[5], np.hypot(q0[3], q0[4])) < high
    assert result.time_of_arrival < d / (v * np.cos(high))


@pytest.mark.parametrize('target, bounces, reason', [
    ([-3.0, 0.0, 1.0], 0, 'behind the robot'),
    ([5.0, 0.0, 0.05], 0, 'below the floor'),
    ([5.0, 0.0, 8.0], 0, 'needs more than 10 m/s'),
    ([40.0, 0.0, 1.0], 1, 'needs more than 12 m/s'),
    ([0.25, 0.0, 1.0], 0, 'directly above the ball'),
])
def test_unreachable_targets_say_why(target, bounces, reason):
    result = aim(target, BALL, bounces=bounces, ball_position=START)
    assert not result.reachable
    assert reason in result.reason
    assert np.all(np.isnan(result.ball_state))


def test_bad_input_raises():
    for kwargs in ({'target': [1, 2]}, {'target': [1, np.nan, 1]}, {'bounces': -1},
                   {'bounces': 1.5}):
        with pytest.raises(ValueError):
            aim(**{'target': [5, 0, 1], 'ball': BALL, **kwargs})
    with pytest.raises(ValueError):
        AimLimits(max_speed=8.0, fallback_speed=10.0)


def test_backspin_assumption_changes_the_kick_after_a_bounce():
    target = [6.0, 0.0, 0.6]
    plain = aim(target, BALL, bounces=1, ball_position=START)
    back = aim(target, BALL, bounces=1, ball_position=START, spin=(0.0, -30.0, 0.0))
    # Backspin brakes the ball at the bounce, so the kick must be faster forward.
    assert back.ball_state[3] > plain.ball_state[3]


@settings(max_examples=300, deadline=None)
@example(target=(1.0, 0.0, BALL.radius), start=(0.0, 0.0), spin=(0.0, 0.0, 0.0), bounces=1)
@given(target=st.tuples(st.floats(-2.0, 20.0), st.floats(-3.0, 3.0), st.floats(-0.1, 4.0)),
       start=st.tuples(st.floats(0.0, 0.4), st.floats(-0.1, 0.1)),
       spin=st.tuples(*[st.floats(-40.0, 40.0)] * 3), bounces=st.integers(0, 3))
def test_one_target_in_floats_is_the_batch_code(target, start, spin, bounces):
    """The planner's single-target aim (plain floats) answers as the batch code to 1e-12."""
    one = aim(np.array(target), BALL, bounces=bounces, ball_position=start, spin=spin)
    batch = aim(np.array([target]), BALL, bounces=bounces, ball_position=start, spin=spin)
    assert bool(one.reachable) == bool(batch.reachable[0])
    assert one.reason == batch.reason[0] and one.strategy == batch.strategy[0]
    np.testing.assert_allclose(one.ball_state, batch.ball_state[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(one.time_of_arrival, batch.time_of_arrival[0], rtol=1e-12)
    floats = aim_one(target, BALL, bounces=bounces, ball_position=start, spin=spin)
    assert (floats.reachable, floats.reason, floats.strategy) == (one.reachable, one.reason,
                                                                  one.strategy)
    np.testing.assert_array_equal(floats.ball_state, one.ball_state)
    np.testing.assert_array_equal(floats.time_of_arrival, one.time_of_arrival)


@pytest.mark.parametrize('target, bounces', [((15.0, 0.0, 0.5), 1), ((6.0, 0.0, BALL.radius), 1),
                                             ((12.0, 0.4, 0.3), 2)])
def test_the_lowest_speed_search_runs_in_floats(monkeypatch, target, bounces):
    """Past the apex shot's speed (and for an apex on the floor) aim_one needs no batch code."""
    batch = aim(np.array([target]), BALL, bounces=bounces)
    monkeypatch.setattr(aim_module, '_aim_batch', None)          # a call would raise
    floats = aim_one(target, BALL, bounces=bounces)
    assert floats.strategy == batch.strategy[0] == LOWEST_SPEED
    np.testing.assert_array_equal(floats.ball_state, batch.ball_state[0])
    assert floats.time_of_arrival == batch.time_of_arrival[0]


@pytest.mark.parametrize('target', [(1e200, 0.0, 1.0), (3.0, 1e200, 1.0), (3.0, 0.0, 1e200),
                                    (1e300, -1e300, 1.0), (1e308, 1e308, 1e308)])
@pytest.mark.parametrize('bounces', [0, 1])
def test_one_huge_target_is_unreachable_as_in_the_batch_code(target, bounces):
    """Plain floats overflow where numpy gives inf: the single-target code must not raise."""
    with np.errstate(all='ignore'):
        batch = aim(np.array([target]), BALL, bounces=bounces, ball_position=START)
    one = aim(np.array(target), BALL, bounces=bounces, ball_position=START)
    floats = aim_one(target, BALL, bounces=bounces, ball_position=START)
    assert not one.reachable and not batch.reachable[0] and not floats.reachable
    assert one.reason == batch.reason[0] == floats.reason
