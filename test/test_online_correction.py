"""Online correction of the map: RLS against batch least squares, forgetting, guards, files."""
import math

import numpy as np
import pytest
from turtle_kick.model.map.online_correction import (
    CorrectionError,
    CorrectionSettings,
    ESTABLISHED,
    OnlineCorrection,
    shots_to_follow,
)
from turtle_kick.model.map.static_map import OUTPUTS

LOWER, UPPER = np.array([0.15, -0.4]), np.array([1.0, 0.5])
VX = OUTPUTS.index('vx')


def random_inputs(rng, n):
    return LOWER + (UPPER - LOWER) * rng.random((n, 2))


def truth_residual(theta_vx, phi):
    """Return the residual of a world whose q0 differs from the map by theta . phi in vx."""
    out = np.zeros(phi.shape[:-1] + (9,))
    out[..., VX] = phi @ theta_vx
    return out


def test_rls_equals_batch_weighted_least_squares_with_forgetting_and_prior():
    rng = np.random.default_rng(1)
    settings = CorrectionSettings(forgetting=0.93, gate=math.inf)
    rls = OnlineCorrection(LOWER, UPPER, settings)
    u = random_inputs(rng, 40)
    predicted = rng.normal(size=(40, 9))
    residual = rng.normal(scale=0.003, size=(40, 9))
    residual[:, 3:6] = rng.normal(scale=0.03, size=(40, 3))
    variance = rng.uniform(1e-5, 4e-4, size=(40, 9))
    for i in range(40):
        assert rls.update(u[i], predicted[i] + residual[i], predicted[i], variance[i]).applied
    phi = rls.features(u)
    lam, n = settings.forgetting, 40
    for c, name in enumerate(settings.components):
        k = OUTPUTS.index(name)
        floor = rls._floor[c]
        weights = lam ** (n - 1 - np.arange(n)) / (variance[:, k] + floor)
        prior_information = lam ** n * np.eye(3) / rls._prior[c]
        information = phi.T @ (weights[:, None] * phi) + prior_information
        theta = np.linalg.solve(information, phi.T @ (weights * residual[:, k]))
        np.testing.assert_allclose(rls._state.theta[c], theta, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rls._state.covariance[c], np.linalg.inv(information),
                                   rtol=1e-9, atol=1e-12)
    assert rls.shots == 40


@pytest.mark.parametrize('seed', [0, 1, 2])
@pytest.mark.parametrize('forgetting', [0.8, 0.9, 0.95])
def test_forgetting_follows_a_step_in_the_bias_within_the_documented_shots(forgetting, seed):
    rng = np.random.default_rng(seed)
    rls = OnlineCorrection(LOWER, UPPER, CorrectionSettings(forgetting=forgetting,
                                                            gate=math.inf))
    old, new = np.array([0.3, -0.1, 0.05]), np.array([-0.1, -0.1, 0.05])
    for u in random_inputs(rng, 150):
        assert rls.update(u, truth_residual(old, rls.features(u)), np.zeros(9)).applied
    grid = np.stack(np.meshgrid(np.linspace(LOWER[0], UPPER[0], 9),
                                np.linspace(LOWER[1], UPPER[1], 9)), -1).reshape(-1, 2)
    n = round(1.5 * shots_to_follow(forgetting))
    missing = []                             # share of the step still missing, RMS over the box
    for u in random_inputs(rng, n):
        assert rls.update(u, truth_residual(new, rls.features(u)), np.zeros(9)).applied
        error = rls.raw_correction(grid)[:, VX] - rls.features(grid) @ new
        missing.append(np.sqrt(np.mean(error ** 2)) / abs(old[0] - new[0]))
    assert missing[-1] <= 0.1
    assert missing[n // 4] > 0.1             # and not much earlier: the number is tight


def test_documented_shots_to_follow():
    assert shots_to_follow(0.9) == 22
    assert 0.9 ** shots_to_follow(0.9) <= 0.1 < 0.9 ** (shots_to_follow(0.9) - 1)


def test_with_the_gate_a_step_is_an_outlier_until_repeated_then_a_reset_learns_it():
    rng = np.random.default_rng(3)
    rls = OnlineCorrection(LOWER, UPPER, CorrectionSettings(max_rejections=3))
    for u in random_inputs(rng, 30):
        rls.update(u, truth_residual(np.array([0.2, 0.0, 0.0]), rls.features(u)), np.zeros(9))
    changed = random_inputs(rng, 3)
    results = [rls.update(u, truth_residual(np.array([-0.4, 0.0, 0.0]), rls.features(u)),
                          np.zeros(9)) for u in changed]
    assert [r.applied for r in results] == [False, False, True]
    assert 'outlier' in results[0].reason and results[2].reset
    assert 'reset' in rls.reason and rls.shots == 1
    assert rls.raw_correction(changed[-1])[VX] == pytest.approx(-0.4, abs=0.02)


def test_non_finite_shots_are_not_used_and_change_nothing():
    rls = OnlineCorrection(LOWER, UPPER)
    u = np.array([0.5, 0.1])
    rls.update(u, np.full(9, 0.1), np.zeros(9))
    before = rls.to_dict()
    for measured, variance in ((np.full(9, np.nan), None), (np.full(9, 0.1), np.full(9, np.inf))):
        result = rls.update(u, measured, np.zeros(9), variance)
        assert not result.applied and 'non-finite' in result.reason
    result = rls.update(np.array([np.nan, 0.1]), np.full(9, 0.1), np.zeros(9))
    assert not result.applied
    after = rls.to_dict()
    assert after['theta'] == before['theta'] and after['covariance'] == before['covariance']
    assert after['rejected'] == 3 and after['in_a_row'] == 0    # bad data is no disagreement


def test_a_single_outlier_track_is_not_used():
    rng = np.random.default_rng(4)
    rls = OnlineCorrection(LOWER, UPPER)
    for u in random_inputs(rng, 20):
        rls.update(u, truth_residual(np.array([0.1, 0.0, 0.0]), rls.features(u)), np.zeros(9))
    theta = rls._state.theta.copy()
    measured = np.zeros(9)
    measured[VX] = 2.0                       # a track that fitted a misdetection
    result = rls.update(np.array([0.6, 0.0]), measured, np.zeros(9))
    assert not result.applied and 'outlier: vx' in result.reason
    np.testing.assert_array_equal(rls._state.theta, theta)


def test_a_correction_beyond_its_bound_is_not_applied():
    rls = OnlineCorrection(LOWER, UPPER)
    measured = np.zeros(9)
    measured[VX] = 3.0
    result = rls.update(np.array([0.6, 0.0]), measured, np.zeros(9))
    assert not result.applied and 'bound' in result.reason
    assert np.all(rls.correction(np.array([0.6, 0.0])) == 0)


def test_an_established_correction_may_not_jump_but_a_fresh_one_may_move_far():
    rls = OnlineCorrection(LOWER, UPPER, CorrectionSettings(gate=math.inf))
    measured = np.zeros(9)
    measured[VX] = 1.0
    assert rls.update(np.array([0.6, 0.0]), measured, np.zeros(9)).applied
    for _ in range(ESTABLISHED):
        rls.update(np.array([0.6, 0.0]), measured, np.zeros(9))
    far = measured.copy()
    far[VX] = -1.0
    # noise-free shots at one point: the correction is certain there, a 2 m/s step is a jump
    result = rls.update(np.array([0.6, 0.0]), far, np.zeros(9), np.full(9, 0.0))
    assert not result.applied and 'jump' in result.reason


def test_covariance_wind_up_without_excitation_is_refused_and_then_resets():
    settings = CorrectionSettings(forgetting=0.5, max_covariance=50.0, max_rejections=2)
    rls = OnlineCorrection(LOWER, UPPER, settings)
    results = [rls.update(np.array([0.6, 0.0]), np.zeros(9), np.zeros(9)) for _ in range(20)]
    refused = [r for r in results if not r.applied]
    assert refused and 'covariance blow-up' in refused[0].reason
    assert any(r.reset for r in results)
    assert np.all(np.isfinite(rls._state.covariance))


def test_a_correction_that_predicts_worse_than_the_map_alone_is_not_applied():
    rng = np.random.default_rng(5)
    rls = OnlineCorrection(LOWER, UPPER, CorrectionSettings(gate=math.inf, window=5))
    for u in random_inputs(rng, 30):
        rls.update(u, truth_residual(np.array([0.3, 0.0, 0.0]), rls.features(u)), np.zeros(9))
    assert rls.active and rls.correction(np.array([0.5, 0.0]))[VX] == pytest.approx(0.3, abs=1e-3)
    for _ in range(5):                                   # the world is the map again
        rls.update(np.array([0.5, 0.0]), np.zeros(9), np.zeros(9))
    assert not rls.active and 'worse than the map alone' in rls.reason
    assert np.all(rls.correction(np.array([0.5, 0.0])) == 0)
    assert np.all(rls.coefficients() == 0)
    assert rls.raw_correction(np.array([0.5, 0.0]))[VX] > 0.1


def test_coefficients_are_the_correction_in_the_maps_monomials():
    rng = np.random.default_rng(6)
    rls = OnlineCorrection(LOWER, UPPER)
    for u in random_inputs(rng, 10):
        rls.update(u, rng.normal(scale=0.05, size=9), np.zeros(9))
    u = random_inputs(rng, 7)
    s = rls.features(u)
    np.testing.assert_allclose(s @ rls.coefficients(), rls.correction(u), atol=1e-15)
    assert np.all(rls.correction(u)[:, 6:] == 0)           # the spin is left alone


def test_save_and_load_round_trip(tmp_path):
    rng = np.random.default_rng(7)
    rls = OnlineCorrection(LOWER, UPPER, CorrectionSettings(forgetting=0.85), fingerprint='abc')
    for u in random_inputs(rng, 12):
        assert rls.update(u, rng.normal(scale=0.002, size=9), np.zeros(9)).applied
    path = tmp_path / 'static_map.correction.json'
    rls.save(path)
    loaded = OnlineCorrection.load(path, fingerprint='abc')
    u = random_inputs(rng, 5)
    np.testing.assert_array_equal(loaded.correction(u), rls.correction(u))
    assert loaded.shots == 12 and loaded.settings == rls.settings
    assert loaded.summary()['estimates'] == rls.summary()['estimates']
    with pytest.raises(CorrectionError, match='learned on map abc'):
        OnlineCorrection.load(path, fingerprint='other')
    path.write_text('{"format": "turtle_kick.online_correction", "version": 1}')
    with pytest.raises(CorrectionError, match='malformed'):
        OnlineCorrection.load(path)
    with pytest.raises(CorrectionError, match='cannot read'):
        OnlineCorrection.load(tmp_path / 'missing.json')
