"""The camera model of kick/ball_observations: rate, ray-shaped noise, dropouts, outliers, seed."""
import numpy as np
import pytest
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.trajectory import Trajectory
from turtle_kick.model.estimation.observations import ObservationModel, observe

BALL = Ball()
FLIGHT = Trajectory(np.array([0.3, 0.0, BALL.radius, 7.0, 1.0, 4.0, 0.0, 0.0, 0.0]), BALL)


def test_frames_come_at_the_rate_from_a_random_phase_after_the_blind_time():
    model = ObservationModel(rate=60.0, blind_time=0.1, duration=1.0)
    firsts = []
    for seed in range(50):
        track = observe(FLIGHT, model, np.random.default_rng(seed))
        assert np.allclose(np.diff(track.times), 1 / 60.0)
        assert track.times[-1] < 1.0
        firsts.append(track.times[0])
    assert 0.1 <= min(firsts) and max(firsts) < 0.1 + 1 / 60.0
    assert np.ptp(firsts) > 0.5 / 60.0                     # not synchronised with the kick


def test_noise_is_the_stated_rms_per_coordinate_and_ray_ratio_times_larger_along_the_ray():
    model = ObservationModel(rate=1000.0, duration=3.0, ray_ratio=3.0)
    track = observe(FLIGHT, model, np.random.default_rng(1))
    truth = FLIGHT.state_at(track.times)[:, 0:3]
    error = track.positions - truth
    ray = truth - model.camera
    u = ray / np.linalg.norm(ray, axis=1, keepdims=True)
    along = np.sum(error * u, axis=1)
    across = np.linalg.norm(error - along[:, None] * u, axis=1) / np.sqrt(2)
    assert np.sqrt(np.mean(error ** 2)) == pytest.approx(0.015, rel=0.05)
    assert np.sqrt(np.mean(along ** 2)) / np.sqrt(np.mean(across ** 2)) == pytest.approx(
        3.0, rel=0.08)
    assert np.sqrt(np.mean(across ** 2)) == pytest.approx(model.across_ray_noise, rel=0.05)
    # The covariance the model states is the one it draws from (whitened errors ~ identity).
    whitened = np.linalg.solve(np.linalg.cholesky(model.covariance(truth)), error[..., None])
    assert np.allclose(np.cov(whitened[..., 0].T), np.eye(3), atol=0.08)


def test_dropouts_and_outliers_happen_at_their_rates_and_outliers_are_metres_away():
    model = ObservationModel(rate=1000.0, duration=3.0, dropout=0.2, outlier_fraction=0.05)
    track = observe(FLIGHT, model, np.random.default_rng(2))
    assert track.times.size / 3000 == pytest.approx(0.8, abs=0.03)
    assert track.outlier.mean() == pytest.approx(0.05, abs=0.015)
    truth = FLIGHT.state_at(track.times)[:, 0:3]
    offset = np.linalg.norm((track.positions - truth)[:, 0:2], axis=1)
    assert np.all(offset[track.outlier] >= 1.0) and np.all(offset[track.outlier] <= 4.0 + 1e-9)
    assert np.all(offset[~track.outlier] < 0.2)


def test_a_seed_repeats_a_track_and_another_seed_does_not():
    model = ObservationModel(dropout=0.1, outlier_fraction=0.02)
    a, b = (observe(FLIGHT, model, np.random.default_rng(5)) for _ in range(2))
    c = observe(FLIGHT, model, np.random.default_rng(6))
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.times, b.times)
    assert a.times.size != c.times.size or not np.allclose(a.positions, c.positions)


@pytest.mark.parametrize('field, value', [('rate', 0.0), ('noise', -0.01), ('dropout', 1.0),
                                          ('outlier_fraction', -0.1), ('duration', 0.0)])
def test_an_impossible_camera_is_refused(field, value):
    with pytest.raises(ValueError, match=field):
        ObservationModel(**{field: value})
