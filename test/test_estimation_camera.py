"""
Flight estimation weighted by the camera's noise covariance, and the Cramer-Rao bound.

World: the paper's airless ball flown by the event-stepping hybrid automaton
(:mod:`turtle_kick.model.ball.automaton`, not the closed form the estimator fits), seen by the
camera model of kicker_sim (:func:`~turtle_kick.model.estimation.observations.observe`: 50 Hz,
1.5 cm RMS, twice as much noise along the viewing ray as across it), 0.3 s of track.
"""
import numpy as np
import pytest
from turtle_kick.model.ball import automaton, Ball
from turtle_kick.model.estimation import estimate_flight
from turtle_kick.model.estimation.flight import cramer_rao
from turtle_kick.model.estimation.observations import ObservationModel, observe

BALL = Ball()
CAMERA = ObservationModel()
SHOTS = 40


class _Automaton:
    """A true flight with ``states_at``, stepped event by event."""

    def __init__(self, q0):
        self.q0 = q0

    def states_at(self, times):
        return np.array([automaton.state_at(self.q0, BALL, t)[0] for t in np.ravel(times)])


def random_shot(rng):
    speed, elevation, yaw = rng.uniform(6, 12), rng.uniform(0.25, 0.8), rng.uniform(-0.5, 0.5)
    v = speed * np.array([np.cos(elevation) * np.cos(yaw), np.cos(elevation) * np.sin(yaw),
                          np.sin(elevation)])
    return np.concatenate([[0.3, 0.0, BALL.radius], v, rng.uniform(-20, 20, 3)])


def short_track(flight, rng, camera=CAMERA, span=0.3):
    track = observe(flight, camera, rng)
    keep = track.times <= track.times[0] + span
    return track.times[keep], track.positions[keep]


@pytest.fixture(scope='module')
def shots():
    """Per shot: the truth at the first point, the track, both estimates and the bound."""
    rng = np.random.default_rng(1215)
    out = []
    for _ in range(SHOTS):
        flight = _Automaton(random_shot(rng))
        times, positions = short_track(flight, rng)
        weighted = estimate_flight(times, positions, BALL, camera=CAMERA)
        isotropic = estimate_flight(times, positions, BALL, noise=CAMERA.noise)
        truth = flight.states_at([times[0]])[0]
        out.append((truth, weighted, isotropic, cramer_rao(times, truth, BALL, camera=CAMERA)))
    return out


def test_weighting_by_the_ray_covariance_lowers_the_velocity_error():
    # A range four times worse than the bearing (a stereo pair far from its baseline): the
    # same tracks, fitted weighted and isotropic; the isotropic fit wastes the bearing's
    # precision (measured: mean squared error ratio 0.47-0.59 over five seeds).
    camera = ObservationModel(ray_ratio=4.0)
    rng = np.random.default_rng(1215)
    weighted, isotropic, bound = [], [], []
    for _ in range(SHOTS):
        flight = _Automaton(random_shot(rng))
        times, positions = short_track(flight, rng, camera)
        truth = flight.states_at([times[0]])[0]
        for errors, kind in ((weighted, {'camera': camera}), (isotropic, {'noise': 0.015})):
            estimate = estimate_flight(times, positions, BALL, **kind)
            errors.append(np.sum((estimate.state[3:6] - truth[3:6]) ** 2))
        bound.append(np.trace(cramer_rao(times, truth, BALL, camera=camera)[3:6, 3:6]))
    assert np.sum(weighted) < 0.75 * np.sum(isotropic)
    assert np.mean(isotropic) > 1.3 * np.mean(bound)


def test_the_weighted_covariance_matches_the_spread_of_the_errors(shots):
    mahalanobis = []
    for truth, weighted, _, _ in shots:
        error = weighted.state[0:6] - truth[0:6]
        mahalanobis.append(error @ np.linalg.solve(weighted.covariance[:6, :6], error))
    # s^2 estimated from ~39 degrees of freedom: 6 F(6, 39), mean 6.3, sd 4.1; the mean of 40
    # lies within 4.0 .. 8.6 (3.5 sigma).
    assert 4.0 < np.mean(mahalanobis) < 8.6


def test_the_weighted_estimate_reaches_the_cramer_rao_bound(shots):
    chi2 = []
    for truth, weighted, _, bound in shots:
        error = weighted.state[0:6] - truth[0:6]
        chi2.append(error @ np.linalg.solve(bound[:6, :6], error))
        # The estimator's own covariance is the bound up to its estimated s^2.
        ratio = np.diag(weighted.covariance)[:6] / np.diag(bound)[:6]
        assert np.all((ratio > 0.4) & (ratio < 2.0))
    # Efficient: chi-square with 6 degrees of freedom, the mean of 40 within 6 +- 3.5 sd.
    assert 6 - 3.5 * np.sqrt(12 / SHOTS) < np.mean(chi2) < 6 + 3.5 * np.sqrt(12 / SHOTS)


def test_a_ray_ratio_of_one_is_the_isotropic_estimate():
    rng = np.random.default_rng(3)
    flight = _Automaton(random_shot(rng))
    times, positions = short_track(flight, rng, span=0.6)
    round_camera = ObservationModel(ray_ratio=1.0)
    weighted = estimate_flight(times, positions, BALL, camera=round_camera)
    isotropic = estimate_flight(times, positions, BALL, noise=round_camera.noise)
    assert np.allclose(weighted.state, isotropic.state, atol=1e-7)
    assert np.allclose(weighted.covariance[:6, :6], isotropic.covariance[:6, :6], rtol=1e-5)


def test_the_outlier_gate_is_a_mahalanobis_distance():
    # 8 cm off along the viewing ray is 3.8 sigma (2.12 cm), across it 7.5 sigma (1.06 cm):
    # the first is a plausible observation, the second a misdetection; isotropic noise of
    # 1.5 cm sees both as 5.3 sigma, beyond the gate of 5.
    q0 = np.array([0.3, 0.0, BALL.radius, 6.4, 0.6, 4.6, 4.0, -25.0, 6.0])
    flight = _Automaton(q0)
    times = np.arange(0.004, 0.6, 0.02)
    positions = flight.states_at(times)[:, 0:3]
    ray = (positions - CAMERA.camera) / np.linalg.norm(positions - CAMERA.camera, axis=1,
                                                       keepdims=True)
    across = np.cross(ray, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    positions[10] += 0.08 * ray[10]
    positions[20] += 0.08 * across[20]
    assert estimate_flight(times, positions, BALL, camera=CAMERA).outliers == (20,)
    assert estimate_flight(times, positions, BALL, noise=CAMERA.noise).outliers == (10, 20)


def test_a_camera_and_a_noise_are_not_given_together():
    rng = np.random.default_rng(4)
    times, positions = short_track(_Automaton(random_shot(rng)), rng)
    with pytest.raises(ValueError, match='not both'):
        estimate_flight(times, positions, BALL, noise=0.015, camera=CAMERA)
    with pytest.raises(ValueError, match='noise must be > 0'):
        estimate_flight(times, positions, BALL, camera=ObservationModel(noise=0.0))
