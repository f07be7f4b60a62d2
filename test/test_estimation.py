"""
Flight estimation (doc/estimation.md): the state at the first observation of synthetic tracks.

World: the tracks are flown by the hybrid automaton stepped event by event
(:mod:`turtle_kick.model.ball.automaton`), not by the closed form the estimator fits, plus
seeded Gaussian noise, dropouts and misdetections. Goals: velocity within 1 % and
position within 1 cm from 0.3 s of track at 1.5 cm noise, launch spin where a bounce is seen.
"""
import numpy as np
import pytest
from turtle_kick.files.config import load_section
from turtle_kick.model.ball import automaton, Ball
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation import estimate_flight, EstimationError
from turtle_kick.model.estimation.flight import MIN_POINTS

BALL = Ball()
NOISE = 0.015
RATE = 50.0
#: 8 m/s at 35 degrees, a little to the left, with backspin and sidespin.
LOB = np.array([0.3, 0.0, BALL.radius, 6.4, 0.6, 4.6, 4.0, -25.0, 6.0])


def true_states(q0, times):
    """States at ``times`` by the event-stepping automaton. (M, 9)."""
    return np.array([automaton.state_at(q0, BALL, t)[0] for t in times])


def track(q0, start=0.0, span=1.0, seed=0, noise=NOISE, dropout=0.0, outliers=()):
    """Noisy 50 Hz track of q0 from ``start`` for ``span`` s; rows in ``outliers`` moved ~3 m."""
    rng = np.random.default_rng(seed)
    times = np.arange(start + 0.004, start + span, 1 / RATE)
    times = times[rng.uniform(size=times.size) >= dropout]
    positions = true_states(q0, times)[:, 0:3] + rng.normal(0.0, noise, (times.size, 3))
    for i in outliers:
        positions[i] += (2.0, -2.0, 0.5)
    return times, positions


def random_shot(rng):
    speed, elevation, yaw = rng.uniform(6, 12), rng.uniform(0.25, 0.8), rng.uniform(-0.3, 0.3)
    v = speed * np.array([np.cos(elevation) * np.cos(yaw), np.cos(elevation) * np.sin(yaw),
                          np.sin(elevation)])
    return np.concatenate([[0.3, 0.0, BALL.radius], v, rng.uniform(-20, 20, 3)])


def errors(estimate, q0):
    truth = true_states(q0, [estimate.time])[0]
    return estimate.state - truth, truth


def test_a_noiseless_track_across_two_bounces_gives_back_the_state_and_the_seen_spin():
    times, positions = track(LOB, span=2.0, noise=0.0)
    estimate = estimate_flight(times, positions, BALL)
    error, truth = errors(estimate, LOB)
    assert np.abs(error[0:6]).max() < 1e-6
    assert np.abs(error[6:8]).max() < 1e-4          # w_x, w_y show through the first bounce
    assert estimate.state[8] == 0 and estimate.standard_deviation[8] == np.inf   # w_z never
    assert estimate.time == times[0] and estimate.used == times.size
    events = automaton.simulate(LOB, BALL, until=times[-1])
    assert len(estimate.bounces) == events.count[0] >= 2
    assert estimate.bounces[0]['time'] == pytest.approx(events.time[0, 0], abs=1e-6)
    assert estimate.bounces[0]['position'][2] == pytest.approx(BALL.radius)


def test_forty_noisy_shots_meet_the_goals_from_0_3_s_and_the_covariance_is_honest():
    rng = np.random.default_rng(12)
    velocity, position, mahalanobis = [], [], []
    for seed in range(40):
        q0 = random_shot(rng)
        estimate = estimate_flight(*track(q0, span=0.3, seed=seed), BALL)
        error, truth = errors(estimate, q0)
        velocity.append(np.linalg.norm(error[3:6]) / np.linalg.norm(truth[3:6]))
        position.append(np.abs(error[0:3]))
        mahalanobis.append(error[0:6] @ np.linalg.solve(estimate.covariance[:6, :6], error[0:6]))
    assert np.median(velocity) < 0.01
    assert np.median(position) < 0.01               # per coordinate
    # With s^2 estimated from 39 degrees of freedom the squared Mahalanobis error is 6 F(6, 39):
    # mean 6.3, standard deviation 4.1, so the mean of 40 lies within 4.0 .. 8.6 (3.5 sigma).
    assert 4.0 < np.mean(mahalanobis) < 8.6


def test_misdetections_metres_away_are_flagged_and_do_not_move_the_estimate():
    bad = (3, 17, 30)
    times, positions = track(LOB, span=1.2, seed=3, outliers=bad)
    estimate = estimate_flight(times, positions, BALL)
    kept = np.setdiff1d(np.arange(times.size), bad)
    without = estimate_flight(times[kept], positions[kept], BALL)
    assert estimate.outliers == bad
    assert estimate.used == times.size - len(bad)
    assert np.allclose(estimate.state, without.state, atol=1e-6)
    assert np.allclose(estimate.covariance[:8, :8], without.covariance[:8, :8], rtol=1e-4)


def test_an_outlier_first_point_moves_the_reference_time_to_the_first_inlier():
    times, positions = track(LOB, span=0.6, seed=4, outliers=(0,))
    estimate = estimate_flight(times, positions, BALL)
    assert estimate.outliers == (0,) and estimate.time == times[1]
    error, truth = errors(estimate, LOB)
    assert np.linalg.norm(error[3:6]) < 0.01 * np.linalg.norm(truth[3:6])


@pytest.mark.parametrize('start, dropout', [(0.0, 0.3), (0.25, 0.0), (0.25, 0.2)])
def test_dropouts_and_a_late_start_give_the_state_at_the_first_time(start, dropout):
    times, positions = track(LOB, start=start, span=0.8, seed=5, dropout=dropout)
    estimate = estimate_flight(times, positions, BALL)
    assert estimate.time == times[0]
    error, truth = errors(estimate, LOB)
    sd = estimate.standard_deviation
    assert np.all(np.abs(error[0:6]) < 4 * sd[0:6])
    assert np.linalg.norm(error[3:6]) < 0.02 * np.linalg.norm(truth[3:6])


def test_a_bounce_inside_the_track_shows_the_launch_spin():
    times, positions = track(LOB, span=1.5, seed=6)
    estimate = estimate_flight(times, positions, BALL)
    error, _ = errors(estimate, LOB)
    sd = estimate.standard_deviation
    assert np.all(np.isfinite(sd[6:8])) and np.all(sd[6:8] < 1.0)
    assert np.all(np.abs(error[6:8]) < 4 * sd[6:8])
    assert np.all(np.abs(error[6:8]) < 2.0)          # rad/s, of 4 and -25
    assert len(estimate.bounces) >= 1


def test_one_arc_only_determines_position_and_velocity_and_leaves_the_spin_unseen():
    times, positions = track(LOB, span=0.6, seed=7)
    assert times[-1] < automaton.simulate(LOB, BALL).time[0, 0]
    estimate = estimate_flight(times, positions, BALL)
    assert estimate.bounces == ()
    assert np.all(estimate.standard_deviation[6:9] == np.inf)
    assert np.all(estimate.state[6:9] == 0)
    error, truth = errors(estimate, LOB)
    assert np.linalg.norm(error[3:6]) < 0.01 * np.linalg.norm(truth[3:6])
    assert np.all(np.abs(error[0:3]) < 0.01)
    held = estimate_flight(times, positions, BALL, spin=LOB[6:9])
    assert np.all(held.state[6:9] == LOB[6:9])


def test_a_spin_prior_gives_the_unseen_spin_its_prior_and_the_seen_spin_the_track():
    # One arc: the track sees no spin, so the posterior is the prior (centre and spread).
    times, positions = track(LOB, span=0.6, seed=7)
    prior = estimate_flight(times, positions, BALL, spin=(1.0, 2.0, 3.0), spin_sd=10.0)
    assert np.allclose(prior.state[6:9], (1.0, 2.0, 3.0), atol=1e-6)
    # The covariance scales the prior by the residuals' spread too: s / noise.
    scale = prior.residual_rms / NOISE
    assert prior.standard_deviation[6:9] == pytest.approx(np.full(3, 10.0 * scale), rel=0.1)
    free = estimate_flight(times, positions, BALL)
    assert np.allclose(prior.state[0:6], free.state[0:6], atol=1e-6)
    # Across a bounce the track dominates a weak prior.
    times, positions = track(LOB, span=1.5, seed=6)
    seen = estimate_flight(times, positions, BALL, spin_sd=50.0)
    error, _ = errors(seen, LOB)
    assert np.all(np.abs(error[6:8]) < 2.0) and seen.standard_deviation[8] == pytest.approx(
        50.0, rel=0.5)


def test_partial_tracks_of_0_2_s_give_the_velocity_within_their_standard_deviation():
    velocity = []
    for seed in range(10):
        estimate = estimate_flight(*track(LOB, span=0.2, seed=seed), BALL)
        error, truth = errors(estimate, LOB)
        assert estimate.used == 10
        assert np.all(np.abs(error[0:6]) < 4 * estimate.standard_deviation[0:6])
        velocity.append(np.linalg.norm(error[3:6]) / np.linalg.norm(truth[3:6]))
    # 10 points over 0.18 s at 1.5 cm: 0.08 m/s per coordinate, ~2 % of 7.9 m/s (Cramer-Rao).
    assert np.median(velocity) < 0.025


def test_the_restitution_is_fitted_across_bounces_within_its_standard_deviation():
    softer = Ball(restitution=0.78)
    times = np.arange(0.004, 2.0, 1 / RATE)
    rng = np.random.default_rng(9)
    positions = np.array([automaton.state_at(LOB, softer, t)[0, 0:3] for t in times])
    positions += rng.normal(0.0, NOISE, positions.shape)
    estimate = estimate_flight(times, positions, BALL, fit_ball=('restitution',))
    value, sd = estimate.parameters['restitution']
    assert estimate.ball.restitution == value
    assert 0 < sd < 0.01 and abs(value - 0.78) < 4 * sd


def test_alpha_needs_a_known_spin_and_is_then_fitted():
    grippier = Ball(alpha=0.7)
    times = np.arange(0.004, 1.8, 1 / RATE)
    positions = np.array([automaton.state_at(LOB, grippier, t)[0, 0:3] for t in times])
    with pytest.raises(EstimationError, match='apart'):
        estimate_flight(times, positions, BALL, fit_ball=('alpha',))
    estimate = estimate_flight(times, positions, BALL, fit_ball=('alpha',), spin=LOB[6:9])
    assert estimate.parameters['alpha'][0] == pytest.approx(0.7, abs=1e-4)


def test_a_ball_field_the_track_cannot_see_is_an_error():
    with pytest.raises(EstimationError, match='cannot determine restitution'):
        estimate_flight(*track(LOB, span=0.5), BALL, fit_ball=('restitution',))
    with pytest.raises(ValueError, match='unknown ball field'):
        estimate_flight(*track(LOB, span=0.5), BALL, fit_ball=('colour',))


def test_a_ball_on_the_floor_is_estimated_with_a_held_spin():
    times, positions = rolling()
    positions = positions + np.random.default_rng(12).normal(0.0, NOISE, positions.shape)
    rolling_spin = (0.0, 3.0 / BALL.radius, 0.0)
    estimate = estimate_flight(times, positions, BALL, spin=rolling_spin)
    assert np.allclose(estimate.state[3:5], (3.0, 0.0), atol=0.05)
    assert abs(estimate.state[5]) < 0.3          # a skim of a few mm: v_z hardly shows


def test_in_air_on_turf_the_estimator_flies_the_ball_it_is_given():
    # Consistency (the estimator's own model world): the shipped ball.yaml, real air and turf,
    # flown by the integrated path; the lift shows the spin in flight, the slipping bounce too.
    turf = load_section(Ball, 'ball', 'ball.yaml')
    assert turf.in_air
    rng = np.random.default_rng(13)
    times = np.arange(0.004, 1.5, 1 / RATE)
    positions = ball_path(LOB, turf).states_at(times)[:, 0:3]
    positions += rng.normal(0.0, NOISE, positions.shape)
    estimate = estimate_flight(times, positions, turf)
    truth = ball_path(LOB, turf).states_at([estimate.time])[0]
    error, sd = estimate.state - truth, estimate.standard_deviation
    assert len(estimate.bounces) >= 1
    assert np.linalg.norm(error[3:6]) < 0.01 * np.linalg.norm(truth[3:6])
    assert np.all(np.abs(error[0:8]) < 4 * sd[0:8])
    with pytest.raises(EstimationError, match='does not follow a free ball flight'):
        estimate_flight(times, positions, turf.airless())        # air matters: 10 cm rms


def rolling():
    times = np.arange(0.0, 0.6, 1 / RATE)
    return times, np.stack([1 + 3 * times, 0 * times, BALL.radius + 0 * times], axis=1)


def straight_line():
    times = np.arange(0.0, 0.6, 1 / RATE)
    return times, np.stack([1 + 3 * times, 0 * times, 1 + 2 * times], axis=1)


def short_span():
    times = np.linspace(0.0, 0.004, 6)
    return times, np.stack([1 + 3 * times, 0 * times, 1 + 2 * times], axis=1)


def scattered():
    rng = np.random.default_rng(10)
    return np.arange(0.0, 0.6, 1 / RATE), rng.uniform(0.2, 5.0, (30, 3))


@pytest.mark.parametrize('make, reason', [
    (lambda: tuple(part[:MIN_POINTS - 1] for part in track(LOB)), 'too few points'),
    (lambda: (np.array([0.0, 0.02, 0.02, 0.04, 0.06, 0.08]), None), 'increase'),
    (lambda: (np.arange(6.0), np.full((6, 3), np.nan)), 'non-finite'),
    (rolling, 'no flight'),
    (straight_line, 'does not follow a free ball flight'),
    (short_span, 'too short'),
    (scattered, 'free ball flight'),
])
def test_a_track_that_cannot_determine_the_state_says_why(make, reason):
    times, positions = make()
    if positions is None:
        positions = np.ones((len(times), 3))
    rng = np.random.default_rng(11)
    positions = positions + rng.normal(0.0, NOISE, positions.shape)
    with pytest.raises(EstimationError, match=reason):
        estimate_flight(times, positions, BALL)


@pytest.mark.parametrize('ball_file', ['ball_paper.yaml', 'ball.yaml'])
def test_the_exact_jacobian_columns_of_x0_and_y0_are_the_flown_paths_differences(ball_file):
    # The fit's Jacobian takes the columns of the horizontal start position as unit vectors
    # (the path moves with it); the integrated or closed-form paths moved 1 um, across bounces.
    from turtle_kick.model.estimation.flight import _Model
    ball = load_section(Ball, 'ball', ball_file)
    model = _Model(np.arange(0.0, 1.5, 0.02), ball, LOB, np.arange(9), ())
    p = model.start()
    assert ball_path(LOB, ball).bounce_events(1.5).count[0] >= 1
    jacobian = model.jacobian(p)
    for column in (0, 1):
        moved = p.copy()
        moved[column] += 1e-6
        flown = (model.positions(moved) - model.positions(p)).ravel() / 1e-6
        np.testing.assert_allclose(jacobian[:, column], flown, rtol=0, atol=1e-6)
    assert jacobian.shape == (3 * 75, 9) and np.abs(jacobian[:, 2:]).max() > 0.1
