"""
The ball in real air and on a real field (doc/air.md).

Limits, invariants and signs of the air model, the grip-slip bounce, the roll, and the
integrated path against scipy's solve_ivp.
"""
import dataclasses

from hypothesis import example, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from turtle_kick.files.config import load_section
from turtle_kick.model.air.forces import acceleration, mechanical_energy, spin_axis_and_rate
from turtle_kick.model.air.trajectory import AirTrajectory
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.aim import aim, APEX
from turtle_kick.model.ball.bounce import (
    contact_angular_momentum,
    friction_bounce,
    friction_bounce_components,
    grip_bounce,
)
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.ball.trajectory import Trajectory

PAPER = Ball()
AIR = load_section(Ball, 'ball', 'ball.yaml')                 # real air on FIFA turf
R = PAPER.radius


def kick(speed, elevation, heading=0.0, spin=(0.0, 0.0, 0.0)):
    v = speed * np.array([np.cos(elevation) * np.cos(heading),
                          np.cos(elevation) * np.sin(heading), np.sin(elevation)])
    return np.array([0.25, 0.0, R, *v, *spin])


STATES = np.array([kick(6, 0.6, 0.1, (0, -20, 3)), kick(11, 0.3, -0.2, (5, 30, -10)),
                   kick(3, 1.1, 0.0, (0, 0, 0)), [1.0, 0.5, 0.8, 2.0, -1.0, -3.0, 4.0, 2.0, 1.0]])
TIMES = np.linspace(0.0, 4.0, 41)


def test_no_air_and_grip_is_the_closed_form_exactly():
    paper_file = load_section(Ball, 'ball', 'ball_paper.yaml')
    path = ball_path(STATES, paper_file)
    assert isinstance(path, Trajectory)
    np.testing.assert_allclose(path.states_at(TIMES), Trajectory(STATES, PAPER).states_at(TIMES),
                               rtol=0, atol=1e-12)


def test_integrated_path_without_air_matches_the_closed_form():
    integrated = AirTrajectory(STATES, PAPER).states_at(TIMES)
    np.testing.assert_allclose(integrated, Trajectory(STATES, PAPER).states_at(TIMES),
                               rtol=0, atol=1e-9)
    single = AirTrajectory(STATES[0], PAPER)
    np.testing.assert_allclose(single.bounce_time(np.arange(1, 4)),
                               Trajectory(STATES[0], PAPER).bounce_time(np.arange(1, 4)),
                               rtol=0, atol=1e-12)


def test_the_air_path_is_the_entry_point_with_air():
    assert isinstance(ball_path(STATES, AIR), AirTrajectory)


def test_times_broadcast_against_the_batch_answer_each_row_for_its_own_times():
    # t (Q, N) against a batch (N,): column r holds the times of row r (numpy broadcasting).
    times = np.array([[0.1, 0.5, 1.3, 2.2], [0.7, 1.9, 0.2, 3.5], [2.6, 0.05, 3.1, 0.9]])
    path = AirTrajectory(STATES, AIR)
    states, arcs = path.state_at(times), path.arc_index(times)
    assert states.shape == (3, 4, 9) and arcs.shape == (3, 4)
    for r, q in enumerate(STATES):
        alone = AirTrajectory(q, AIR)
        np.testing.assert_allclose(states[:, r], alone.states_at(times[:, r]), atol=1e-9)
        assert list(arcs[:, r]) == [int(alone.arc_index(t)) for t in times[:, r]]


def test_energy_falls_monotonically_in_flight_with_drag():
    ball = dataclasses.replace(AIR, lift_coefficient_max=0.0)
    for q in STATES[:3]:
        path = AirTrajectory(q, ball)
        t = np.linspace(0.0, float(path.first_impact_time) * 0.999, 60)
        energy = mechanical_energy(path.states_at(t), ball)
        assert np.all(np.diff(energy) < 0)


def test_lift_does_no_work_so_spin_only_loses_energy():
    path = AirTrajectory(kick(9, 0.5, 0.0, (0, -40, 20)), AIR)
    t = np.linspace(0.0, float(path.first_impact_time) * 0.999, 60)
    assert np.all(np.diff(mechanical_energy(path.states_at(t), AIR)) < 0)


def test_drag_alone_never_curves_the_path_sideways():
    ball = dataclasses.replace(AIR, lift_coefficient_max=0.0)
    q = kick(10, 0.4, 0.3, (0, 0, 0))
    path = AirTrajectory(q, ball)
    p = path.states_at(np.linspace(0, float(path.first_impact_time), 30))[:, 0:2] - q[0:2]
    sideways = p[:, 0] * q[4] - p[:, 1] * q[3]
    np.testing.assert_allclose(sideways, 0.0, atol=1e-12)


def _apex_height(spin):
    return float(AirTrajectory(kick(8, 0.6, 0.0, spin), AIR).apex(0)[1])


def test_backspin_lifts_and_topspin_dips():
    # Flying along +x, backspin is w_y < 0 (w x v points up), topspin w_y > 0.
    none = _apex_height((0, 0, 0))
    assert _apex_height((0, -30, 0)) > none + 0.01
    assert _apex_height((0, 30, 0)) < none - 0.01


def test_spin_about_z_curves_a_ball_flying_along_x_to_the_left():
    # w x v = (0, 0, w) x (v, 0, 0) = (0, w v, 0): towards +y (right-hand rule).
    axis, rate = spin_axis_and_rate(0.0, 0.0, 30.0)
    ax, ay, az = acceleration(10.0, 0.0, 0.0, axis, rate, AIR)
    assert ay > 0 and ax < 0 and az == pytest.approx(-AIR.gravity)
    path = AirTrajectory(kick(10, 0.3, 0.0, (0, 0, 30)), AIR)
    y = path.states_at(np.linspace(0.1, float(path.first_impact_time), 10))[:, 1]
    assert np.all(y > 0) and np.all(np.diff(y) > 0)


def _slip(q):
    return np.array([q[3] - R * q[7], q[4] + R * q[6]])


def _impact(vx, wy, vz=-4.0):
    return np.array([0.0, 0.0, R, vx, 0.5, vz, 1.0, wy, 3.0])


def test_large_friction_is_the_grip_bounce_exactly():
    q = _impact(6.0, 40.0)
    gripping = dataclasses.replace(PAPER, bounce_friction=1e6)
    np.testing.assert_array_equal(friction_bounce(q, gripping), grip_bounce(q, PAPER))
    np.testing.assert_array_equal(friction_bounce(q, PAPER), grip_bounce(q, PAPER))


def test_low_friction_slides_and_the_contact_point_still_slips():
    ball = dataclasses.replace(AIR, bounce_friction=0.1)
    q = _impact(6.0, -40.0)
    after = friction_bounce(q, ball)
    assert friction_bounce_components(*q[[3, 4, 5, 6, 7]], ball)[-1]
    before_slip, after_slip = _slip(q), _slip(after)
    assert np.linalg.norm(after_slip) > 0.1
    # Friction opposes the slip and only reduces it: same direction, smaller.
    assert np.dot(after_slip, before_slip) > 0
    assert np.linalg.norm(after_slip) < np.linalg.norm(before_slip)
    # The impulse is exactly mu (1 + eps) m |v_z|.
    dv = np.linalg.norm(after[3:5] - q[3:5])
    assert dv == pytest.approx(0.1 * (1 + ball.restitution) * 4.0, rel=1e-12)
    # Both regimes conserve the angular momentum about the contact point (tangential part).
    for b in (ball, AIR, PAPER):
        np.testing.assert_allclose(contact_angular_momentum(friction_bounce(q, b), b)[0:2],
                                   contact_angular_momentum(q, b)[0:2], rtol=1e-12, atol=1e-12)


def test_high_friction_grips_and_the_contact_point_rolls():
    q = _impact(3.0, 10.0)
    after = friction_bounce(q, AIR)
    assert not friction_bounce_components(*q[[3, 4, 5, 6, 7]], AIR)[-1]
    np.testing.assert_allclose(_slip(after), 0.0, atol=1e-12)
    np.testing.assert_array_equal(after, grip_bounce(q, AIR))


def test_the_grip_slip_boundary_is_continuous():
    q = _impact(6.0, -40.0)
    a = AIR.alpha
    need = a / (1 + a) * np.linalg.norm(_slip(q)) / ((1 + AIR.restitution) * 4.0)
    below = friction_bounce(q, dataclasses.replace(AIR, bounce_friction=need * (1 - 1e-9)))
    above = friction_bounce(q, dataclasses.replace(AIR, bounce_friction=need * (1 + 1e-9)))
    np.testing.assert_allclose(below, above, atol=1e-7)


@pytest.mark.parametrize('ball', [dataclasses.replace(PAPER, rolling_deceleration=0.77), AIR])
def test_a_rolling_ball_stops_after_v2_over_2a_at_v_over_a(ball):
    v, a = 3.0, ball.rolling_deceleration
    q = np.array([0.0, 0.0, R, v * 0.8, v * 0.6, 0.0, -v * 0.6 / R, v * 0.8 / R, 0.0])
    path = ball_path(q, ball)
    stop = v / a
    rolled = path.state_at(np.array([stop, stop + 5.0]))
    np.testing.assert_allclose(np.linalg.norm(rolled[:, 0:2], axis=1), v * v / (2 * a), rtol=1e-12)
    np.testing.assert_allclose(rolled[:, 3:6], 0.0, atol=1e-12)
    moving = path.state_at(0.99 * stop)
    assert np.linalg.norm(moving[3:5]) == pytest.approx(0.01 * v, rel=1e-9)


def _reference_events(q, ball, bounces):
    """Bounce times and states before each bounce, by solve_ivp (DOP853, tight, events)."""
    t, q, out = 0.0, np.array(q, float), []

    def rhs(time, y, start, spin0):
        axis, rate = spin_axis_and_rate(*spin0)
        decay = np.exp(-(time - start) / ball.spin_decay_time)
        return np.concatenate([y[3:6], acceleration(*y[3:6], axis, rate * decay, ball)])

    def floor(time, y, start, spin0):
        # Not at the arc's start, where z = R: the root finder would return the start itself
        # when a small hop's arc fits into solve_ivp's first step.
        return y[2] - ball.radius if time > start else 1.0
    floor.terminal, floor.direction = True, -1
    for _ in range(bounces):
        run = solve_ivp(rhs, (t, t + 30.0), q[0:6], method='DOP853', rtol=1e-13, atol=1e-13,
                        events=floor, args=(t, q[6:9].copy()), dense_output=True)
        t_hit = run.t_events[0][0]
        kept = np.exp(-(t_hit - t) / ball.spin_decay_time)
        before = np.concatenate([run.y_events[0][0], q[6:9] * kept])
        before[2] = ball.radius
        out.append((t, t_hit, before, run.sol))
        q, t = friction_bounce(before, ball), t_hit
        if q[5] < ball.rolling_speed:
            break
    return out


@settings(max_examples=12, deadline=None)
@example(speed=12.0, elevation=1.2, heading=0.0, spin=(0.0, 40.0, 0.0), height=1.0,
         friction=0.05)             # the worst corner found: 1.3e-6 m at a bounce, 1.2e-6 between
@given(speed=st.floats(1.0, 12.0), elevation=st.floats(0.1, 1.2), heading=st.floats(-0.5, 0.5),
       spin=st.tuples(*[st.floats(-40.0, 40.0)] * 3), height=st.floats(0.0, 1.0),
       friction=st.sampled_from([0.05, 0.6, 1e6]))
def test_integrated_path_matches_solve_ivp_over_3_bounces(speed, elevation, heading, spin,
                                                          height, friction):
    """The fixed-step scheme within 2 um of solve_ivp (rtol 1e-13) over 3 bounces, any kick."""
    ball = dataclasses.replace(AIR, bounce_friction=friction)
    q = kick(speed, elevation, heading, spin)
    q[2] += height
    events = _reference_events(q, ball, 3)
    for batch in (q, np.stack([q, q])):                     # the float and the array path
        path = AirTrajectory(batch, ball)
        for k, (start, t_hit, before, solution) in enumerate(events):
            # The bounce within 2e-6 m: its time to 2e-6 m / impact speed.
            late = np.max(np.abs(path.bounce_time(k + 1) - t_hit))
            assert late * np.linalg.norm(before[3:6]) < 2e-6
            times = np.linspace(start, t_hit, 7)[1:-1]
            for interpolate in (False, True):
                states = path.states_at(times, interpolate).reshape(-1, times.size, 9)[0]
                assert np.max(np.abs(states[:, 0:3] - solution(times)[0:3].T)) < 2e-6


@pytest.mark.parametrize('bounces', [0, 1, 2, 3])
def test_aim_in_air_round_trip_within_1_mm(bounces):
    targets = np.array([[4.0, 0.2, 0.3], [6.0, -0.3, 0.25], [5.0, 0.0, 0.2], [3.0, 0.5, 1.5]])
    result = aim(targets, AIR, bounces=bounces, ball_position=(0.25, 0.0), spin=(0, -20, 0))
    assert result.reachable[:3].all(), result.reason
    for i in np.flatnonzero(result.reachable):
        path = ball_path(result.ball_state[i], AIR)
        state = path.state_at(result.time_of_arrival[i])
        assert np.max(np.abs(state[0:3] - targets[i])) < 1e-3
        assert int(path.arc_index(result.time_of_arrival[i])) == bounces
        assert np.linalg.norm(result.ball_state[i, 3:6]) <= 12.0 + 1e-9
        if result.strategy[i] == APEX:                      # the real apex: v_z = 0 there
            assert abs(state[5]) < 1e-6


@pytest.mark.parametrize('ball', [AIR, load_section(Ball, 'ball', 'ball_concrete.yaml')],
                         ids=['turf', 'concrete'])
def test_a_whole_path_from_the_interpolant_is_the_schemes_own_steps(ball):
    """The interpolated path (quintic Hermite on half steps) against the scheme's own steps."""
    rng = np.random.default_rng(2)
    q = np.zeros((300, 9))
    speed, elevation = rng.uniform(1.0, 12.0, 300), rng.uniform(0.05, 1.05, 300)
    q[:, 0], q[:, 2] = 0.25, ball.radius
    q[:, 3], q[:, 5] = speed * np.cos(elevation), speed * np.sin(elevation)
    q[:, 6:9] = rng.uniform(-40.0, 40.0, (300, 3))
    path = AirTrajectory(q, ball)
    times = np.linspace(0.0, float(np.nanmax(np.where(np.isfinite(path.bounce_time(3)),
                                                      path.bounce_time(3), np.nan))), 200)
    whole = path.states_at(times, interpolate=True)
    steps = path.states_at(times)
    # 4e-7 m and 1e-5 m/s since the drag crisis (11.7 m/s, 1.3 m/s wide) lies among these
    # speeds (1-12 m/s): C_d(|v|) changes fastest where the interpolant has to follow it.
    assert np.abs(whole[..., 0:3] - steps[..., 0:3]).max() < 5e-7
    assert np.abs(whole[..., 3:6] - steps[..., 3:6]).max() < 1.5e-5
    assert np.abs(whole[..., 6:9] - steps[..., 6:9]).max() < 1e-9


def test_the_written_dop853_tableau_is_scipys():
    """The tableau the air model carries (dop853_tableau.py) is scipy's DOP853, bit for bit."""
    from scipy.integrate import DOP853
    from turtle_kick.model.air import dop853_tableau
    assert dop853_tableau.C == tuple(float(c) for c in DOP853.C)
    assert dop853_tableau.B == tuple(float(b) for b in DOP853.B)
    full = np.array(DOP853.A, dtype=float)
    assert all(row == tuple(full[i, :i]) for i, row in enumerate(dop853_tableau.A))
    assert not np.triu(full).any()
