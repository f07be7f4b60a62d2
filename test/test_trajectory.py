"""The closed-form automaton against the event-stepping automaton and numerical integration."""
from hypothesis import assume, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from turtle_kick.model.ball import automaton, Ball, geometry, trajectory
from turtle_kick.model.ball.bounce import grip_bounce
from turtle_kick.model.ball.trajectory import position_after_bounces, Trajectory

BALL = Ball()


def kicked(height, vx, vy, vz, wx, wy, wz):
    return np.array([0.2, -0.1, BALL.radius + height, vx, vy, vz, wx, wy, wz])


states = st.builds(kicked, st.floats(0, 1.5), st.floats(-10, 10), st.floats(-10, 10),
                   st.floats(0.5, 8), st.floats(-40, 40), st.floats(-40, 40), st.floats(-40, 40))


def integrate(q0, ball, t_end):
    """
    Integrate the reference: solve_ivp of eq. (1) with the guard z = R_b as an event.

    Eq. (12) is applied at each event.
    """
    def flight(_, q):
        return np.concatenate([q[3:6], [0.0, 0.0, -ball.gravity], np.zeros(3)])

    def floor(_, q):
        return q[2] - ball.radius
    floor.terminal, floor.direction = True, -1

    t, q = 0.0, np.asarray(q0, float)
    while t_end - t > 1e-12:          # (solve_ivp is not made for spans of a few ulp)
        sol = solve_ivp(flight, (t, t_end), q, method='DOP853', events=floor,
                        rtol=1e-13, atol=1e-13)
        if sol.status == 0:
            return sol.y[:, -1]
        t, q = sol.t_events[0][0], sol.y_events[0][0].copy()
        q[2] = ball.radius
        q = grip_bounce(q, ball)
        assert q[5] >= ball.rolling_speed, 'reference only covers flight arcs'
    return q


@settings(max_examples=40, deadline=None)
@given(states, st.floats(0.0, 1.0))
def test_closed_form_matches_event_automaton_and_integration_over_five_bounces(q0, fraction):
    trajectory = Trajectory(q0, BALL)
    t = fraction * float(trajectory.bounce_time(min(5, int(trajectory.landing) - 1)))
    closed = trajectory.state_at(t)
    stepped = automaton.state_at(q0, BALL, t)[0]
    numeric = integrate(q0, BALL, t)
    np.testing.assert_allclose(closed[:3], stepped[:3], atol=1e-9, rtol=0)
    np.testing.assert_allclose(closed[:3], numeric[:3], atol=1e-9, rtol=0)
    at_a_bounce = np.min(np.abs(trajectory.bounce_time(np.arange(1, 7)) - t)) < 1e-9
    if not at_a_bounce:          # velocity jumps at a bounce: either side is right there
        np.testing.assert_allclose(closed[3:], stepped[3:], atol=1e-9, rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(states)
def test_bounce_times_and_states_match_the_event_automaton(q0):
    trajectory = Trajectory(q0, BALL)
    events = automaton.simulate(q0, BALL)
    count = int(events.count[0])
    assert events.landed[0] and count == trajectory.landing
    k = np.arange(1, count + 1)
    np.testing.assert_allclose(trajectory.bounce_time(k), events.time[0, :count], rtol=1e-12)
    np.testing.assert_allclose(trajectory.arc_state(k, 0.0), events.after[0, :count], atol=1e-9)


def test_bounces_stop_in_finite_time_at_the_zeno_limit():
    q0 = kicked(0.0, 3.0, 0.0, 5.0, 0, 0, 0)
    trajectory = Trajectory(q0, BALL)
    eps, g, vz = BALL.restitution, BALL.gravity, 5.0
    zeno = 2 * vz / (g * (1 - eps))                   # total bounce time, doc/design.md
    landing = int(trajectory.landing)
    assert float(trajectory.bounce_time(landing)) < zeno
    assert BALL.restitution ** landing * vz < BALL.rolling_speed <= eps ** (landing - 1) * vz
    late = trajectory.state_at(zeno + 5.0)
    assert late[2] == BALL.radius and late[5] == 0.0
    assert np.isinf(trajectory.bounce_time(landing + 1))


def test_rolling_ball_keeps_its_velocity_and_rolls_without_slipping():
    trajectory = Trajectory(kicked(0.3, 4.0, 1.0, 3.0, 5, -20, 2), BALL)
    a, b = trajectory.state_at(30.0), trajectory.state_at(40.0)
    np.testing.assert_allclose(b[:2] - a[:2], 10.0 * a[3:5])
    np.testing.assert_allclose(a[3:5] + np.cross(a[6:9], [0, 0, -BALL.radius])[:2], 0, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.5, 8), st.floats(-5, 5), st.floats(1, 8), st.floats(-40, 40),
       st.floats(-40, 40), st.integers(1, 5), st.floats(0, 1))
def test_position_after_k_bounces_is_the_corrected_eq_17(vx, vy, vz, wx, wy, k, frac):
    """
    Check eq. (17) with the y-row sign fixed (doc/design.md).

    The ball is kicked from the floor at the origin.
    """
    q0 = np.array([0, 0, BALL.radius, vx, vy, vz, wx, wy, 0])
    eps, a, r, g = BALL.restitution, BALL.alpha, BALL.radius, BALL.gravity
    if eps ** k * vz < BALL.rolling_speed:
        return
    tau = frac * 2 * eps ** k * vz / g
    series = sum(eps ** (k - i) for i in range(1, k))
    x = ((vx + a * r * wy) / (1 + a) * tau + 2 * vz * vx / g
         + 2 * vz * (vx + a * r * wy) / (g * (1 + a)) * series)
    y = ((vy - a * r * wx) / (1 + a) * tau + 2 * vz * vy / g
         + 2 * vz * (vy - a * r * wx) / (g * (1 + a)) * series)
    z = vz * eps ** k * tau - 0.5 * g * tau ** 2
    np.testing.assert_allclose(position_after_bounces(q0, k, tau, BALL), [x, y, z + r], atol=1e-12)


def test_batch_shapes():
    q0 = np.stack([kicked(0.1 * i, 3, 0.5, 4, 0, -10, 0) for i in range(6)]).reshape(2, 3, 9)
    trajectory = Trajectory(q0, BALL)
    assert trajectory.state_at(0.4).shape == (2, 3, 9)
    assert trajectory.states_at([0.1, 0.2, 0.3, 0.4]).shape == (2, 3, 4, 9)
    with pytest.raises(ValueError):
        Trajectory(np.zeros(8), BALL)
    with pytest.raises(ValueError):
        Trajectory(kicked(0, 1, 1, np.nan, 0, 0, 0), BALL)


def dense_path(trajectory, t_end, n=400_001):
    times = np.linspace(0, t_end, n)
    return times, trajectory.states_at(times)


@settings(max_examples=15, deadline=None)
@given(states, st.floats(1, 8), st.floats(-2, 2), st.floats(0.12, 1.5))
def test_closest_approach_matches_a_dense_search(q0, px, py, pz):
    trajectory = Trajectory(q0, BALL)
    landing = float(trajectory.bounce_time(trajectory.landing))
    roll_speed = np.linalg.norm(trajectory.rolling_velocity)
    # A roll at 1e-26 m/s meets the point after 1e26 s: right, but past any dense search.
    assume(roll_speed == 0 or roll_speed >= 1e-3)
    rest = np.hypot(*(trajectory.state_at(landing)[:2] - [px, py]))
    roll_time = 2 * (rest + 1.0) / max(roll_speed, 1e-3)     # rolled past the point
    times = np.concatenate([np.linspace(0, landing, 300_001),
                            np.linspace(landing, landing + roll_time, 300_001)])
    path = trajectory.states_at(times)
    distances = np.linalg.norm(path[:, :3] - [px, py, pz], axis=1)
    t, d = geometry.closest_approach(trajectory, np.array([px, py, pz]), max_arcs=40)
    assert d <= distances.min() + 1e-12
    assert d == pytest.approx(distances.min(), abs=2e-4)
    assert np.linalg.norm(trajectory.state_at(t)[:3] - [px, py, pz]) == pytest.approx(d, abs=1e-9)


def test_plane_crossing_and_horizontal_distance():
    trajectory = Trajectory(kicked(0.0, 6.0, 0.8, 4.0, 0, -25, 0), BALL)
    t, state = trajectory.plane_crossing([5.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    assert state[0] == pytest.approx(5.0, abs=1e-12)
    times, path = dense_path(trajectory, 5.0)
    assert t == pytest.approx(times[np.argmax(path[:, 0] >= 5.0)], abs=2e-5)
    start = trajectory.q0[:2]
    t_d = geometry.time_at_horizontal_distance(trajectory, 4.0)
    assert np.linalg.norm(trajectory.state_at(t_d)[:2] - start) == pytest.approx(4.0, abs=1e-12)
    assert np.all(np.linalg.norm(path[times < t_d][:, :2] - start, axis=1) < 4.0)


def test_apex_of_each_arc_is_the_highest_point():
    trajectory = Trajectory(kicked(0.2, 5.0, 0, 4.0, 0, 0, 0), BALL)
    for k in range(4):
        t_apex, height = trajectory.apex(k)
        start, end = trajectory.bounce_time(k), trajectory.bounce_time(k + 1)
        times = np.linspace(start, end, 10001)
        heights = trajectory.states_at(times)[:, 2]
        assert height == pytest.approx(heights.max(), abs=1e-7)
        assert trajectory.state_at(t_apex)[5] == pytest.approx(0.0, abs=1e-12)


def test_a_long_batch_in_chunks_gives_the_same_states():
    """state_at on a batch longer than two chunks equals the one-pass evaluation exactly."""
    rng = np.random.default_rng(4)
    n = 2 * trajectory._CHUNK + 123
    q0 = np.zeros((n, 9))
    q0[:, 0], q0[:, 2] = 0.25, BALL.radius + rng.uniform(0.0, 0.5, n)
    q0[:, 3:6] = rng.uniform([1, -2, -1], [12, 2, 8], (n, 3))
    q0[:, 6:9] = rng.uniform(-40, 40, (n, 3))
    path = Trajectory(q0, BALL)
    t = rng.uniform(0.0, 3.0, n)
    k, power, t_k = path.locate(t)
    np.testing.assert_array_equal(path.state_at(t), path.state_on_arc(k, power, t_k, t - t_k))
    np.testing.assert_array_equal(path.state_at(1.5), path.state_at(np.full(n, 1.5)))
