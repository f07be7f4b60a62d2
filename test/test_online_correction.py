"""Online correction of the map: the Kalman filter against a batch posterior, guards, files."""
import json
import math

import numpy as np
import pytest
from turtle_kick.model.map.online_correction import (
    CorrectionError,
    CorrectionSettings,
    ESTABLISHED,
    OnlineCorrection,
)
from turtle_kick.model.map.static_map import OUTPUTS

LOWER, UPPER = np.array([0.15, -0.4]), np.array([1.0, 0.5])
VX = OUTPUTS.index('vx')
#: No outlier gate and no change test: the plain filter.
PLAIN = {'gate': math.inf, 'change_alpha': 0.0}


def random_inputs(rng, n):
    return LOWER + (UPPER - LOWER) * rng.random((n, 2))


def truth_residual(theta_vx, phi):
    """Return the residual of a world whose q0 differs from the map by theta . phi in vx."""
    out = np.zeros(phi.shape[:-1] + (9,))
    out[..., VX] = phi @ theta_vx
    return out


def grid():
    return np.stack(np.meshgrid(np.linspace(LOWER[0], UPPER[0], 9),
                                np.linspace(LOWER[1], UPPER[1], 9)), -1).reshape(-1, 2)


def test_the_filter_equals_the_batch_posterior_of_a_random_walk_with_a_prior():
    """Condition the joint Gaussian of (theta_1..theta_n, y_1..y_n) directly, per component."""
    rng = np.random.default_rng(1)
    settings = CorrectionSettings(drift=0.02, prior=(0.01, 0.004, 0.006), **PLAIN)
    kalman = OnlineCorrection(LOWER, UPPER, settings)
    n = 40
    u = random_inputs(rng, n)
    predicted = rng.normal(size=(n, 9))
    residual = rng.normal(scale=0.03, size=(n, 9))
    variance = rng.uniform(1e-5, 4e-4, size=(n, 9))
    for i in range(n):
        assert kalman.update(u[i], predicted[i] + residual[i], predicted[i], variance[i]).applied
    phi = kalman.features(u)
    for c, name in enumerate(settings.components):
        k = OUTPUTS.index(name)
        p0, q = kalman._prior[c] * np.eye(3), kalman._drift[c] * np.eye(3)
        noise = variance[:, k] + kalman._noise[c]
        steps = np.arange(1, n + 1)
        # Cov(theta_i, theta_j) = P0 + min(i, j) Q: the drift enters before every shot
        s = np.array([[phi[i] @ (p0 + min(steps[i], steps[j]) * q) @ phi[j] for j in range(n)]
                      for i in range(n)]) + np.diag(noise)
        cross = np.array([(p0 + steps[i] * q) @ phi[i] for i in range(n)]).T      # (3, n)
        mean = cross @ np.linalg.solve(s, residual[:, k])
        covariance = p0 + n * q - cross @ np.linalg.solve(s, cross.T)
        np.testing.assert_allclose(kalman._state.theta[c], mean, rtol=0, atol=1e-9)
        np.testing.assert_allclose(kalman._state.covariance[c], covariance, rtol=0, atol=1e-12)
    assert kalman.shots == n


def test_a_shot_whose_estimate_is_hopelessly_uncertain_moves_nothing():
    rng = np.random.default_rng(2)
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(**PLAIN))
    for u in random_inputs(rng, 10):
        kalman.update(u, truth_residual(np.array([0.2, 0.0, 0.0]), kalman.features(u)),
                      np.zeros(9), np.full(9, 1e-4))
    theta = kalman._state.theta.copy()
    measured = np.zeros(9)
    measured[3:6] = 5.0
    result = kalman.update(np.array([0.5, 0.1]), measured, np.zeros(9), np.full(9, 1e16))
    assert result.applied
    np.testing.assert_allclose(kalman._state.theta, theta, rtol=0, atol=1e-9)


def test_the_maps_own_fit_error_is_the_prior_so_one_noisy_shot_barely_moves_it():
    """A map fitted to 5 mm/s and a shot measured to 0.1 m/s: the shot moves it by ~0.3 %."""
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(prior=(0.005,) * 3, drift=0.0))
    measured = np.zeros(9)
    measured[VX] = 0.1
    kalman.update(np.array([0.5, 0.1]), measured, np.zeros(9), np.full(9, 0.01))
    moved = kalman.raw_correction(np.array([0.5, 0.1]))[VX]
    assert 0 < moved < 0.005 * 0.1
    assert not np.any(kalman.coefficients())                     # and it is not significant


def test_a_right_map_is_seldom_corrected_and_a_wrong_one_soon():
    rng = np.random.default_rng(3)
    right, wrong = (OnlineCorrection(LOWER, UPPER, CorrectionSettings(prior=(0.005,) * 3))
                    for _ in range(2))
    applied_right, first_applied = 0, None
    for shot, u in enumerate(random_inputs(rng, 60), 1):
        noise = np.zeros(9)
        noise[3:6] = rng.normal(scale=0.1, size=3)
        right.update(u, noise, np.zeros(9), np.full(9, 0.01))
        wrong.update(u, noise + truth_residual(np.array([0.3, 0.0, 0.0]), wrong.features(u)),
                     np.zeros(9), np.full(9, 0.01))
        applied_right += bool(np.any(right.coefficients()))
        if first_applied is None and np.any(wrong.coefficients()[:, VX]):
            first_applied = shot
    assert applied_right <= 3                                   # of 60 shots
    assert first_applied is not None and first_applied <= 6
    assert wrong.correction(np.array([0.5, 0.0]))[VX] == pytest.approx(0.3, abs=0.06)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_a_step_of_the_world_is_followed_within_a_few_shots(seed):
    """A coil losing 10 %: a 0.5 m/s step, seen with 0.1 m/s of estimate noise."""
    rng = np.random.default_rng(seed)
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(prior=(0.005,) * 3))
    old, new = np.array([0.0, 0.0, 0.0]), np.array([-0.5, -0.2, 0.05])

    def shoot(theta, u):
        measured = truth_residual(theta, kalman.features(u))
        measured[3:6] += rng.normal(scale=0.1, size=3)
        return kalman.update(u, measured, np.zeros(9), np.full(9, 0.01))

    for u in random_inputs(rng, 50):
        shoot(old, u)
    missing = []
    for u in random_inputs(rng, 10):
        shoot(new, u)
        error = kalman.correction(grid())[:, VX] - kalman.features(grid()) @ new
        missing.append(np.sqrt(np.mean(error ** 2)) / np.sqrt(np.mean(
            (kalman.features(grid()) @ new) ** 2)))
    assert kalman.summary()['changes'] >= 1
    assert missing[4] <= 0.25 and missing[-1] <= 0.2, missing


def test_one_outlier_is_not_used_but_two_in_a_row_are_a_step_of_the_world():
    rng = np.random.default_rng(3)
    kalman = OnlineCorrection(LOWER, UPPER)
    for u in random_inputs(rng, 30):
        kalman.update(u, truth_residual(np.array([0.2, 0.0, 0.0]), kalman.features(u)),
                      np.zeros(9))
    changes = kalman.summary()['changes']
    changed = random_inputs(rng, 2)
    results = [kalman.update(u, truth_residual(np.array([-1.2, 0.0, 0.0]), kalman.features(u)),
                             np.zeros(9)) for u in changed]
    assert [r.applied for r in results] == [False, True]
    assert 'outlier' in results[0].reason and 'a step of the world' in results[1].reason
    assert kalman.summary()['changes'] == changes + 1
    assert kalman.raw_correction(changed[-1])[VX] == pytest.approx(-1.2, abs=0.05)


def test_refused_shots_in_a_row_reset_the_correction():
    """Without the change test, outliers in a row are what tells that the world moved."""
    settings = CorrectionSettings(max_rejections=2, change_alpha=0.0)
    kalman = OnlineCorrection(LOWER, UPPER, settings)
    for _ in range(5):
        kalman.update(np.array([0.6, 0.0]), np.zeros(9), np.zeros(9))
    measured = np.zeros(9)
    measured[VX] = 1.0
    results = [kalman.update(np.array([0.6, 0.0]), measured, np.zeros(9)) for _ in range(2)]
    assert not results[0].applied and 'outlier' in results[0].reason
    assert results[1].applied and results[1].reset and 'reset' in kalman.reason
    assert kalman.raw_correction(np.array([0.6, 0.0]))[VX] == pytest.approx(1.0, abs=0.01)


def test_non_finite_shots_are_not_used_and_change_nothing():
    kalman = OnlineCorrection(LOWER, UPPER)
    u = np.array([0.5, 0.1])
    kalman.update(u, np.full(9, 0.01), np.zeros(9))
    before = kalman.to_dict()
    for measured, variance in ((np.full(9, np.nan), None), (np.full(9, 0.1), np.full(9, np.inf))):
        result = kalman.update(u, measured, np.zeros(9), variance)
        assert not result.applied and 'non-finite' in result.reason
    result = kalman.update(np.array([np.nan, 0.1]), np.full(9, 0.1), np.zeros(9))
    assert not result.applied
    after = kalman.to_dict()
    assert after['theta'] == before['theta'] and after['covariance'] == before['covariance']
    assert after['rejected'] == 3 and after['in_a_row'] == 0    # bad data is no disagreement


def test_a_single_outlier_track_is_not_used():
    rng = np.random.default_rng(4)
    kalman = OnlineCorrection(LOWER, UPPER)
    for u in random_inputs(rng, 20):
        kalman.update(u, truth_residual(np.array([0.1, 0.0, 0.0]), kalman.features(u)),
                      np.zeros(9), np.full(9, 1e-4))
    theta = kalman._state.theta.copy()
    measured = np.zeros(9)
    measured[VX] = 2.0                       # a track that fitted a misdetection
    result = kalman.update(np.array([0.6, 0.0]), measured, np.zeros(9))
    assert not result.applied and 'outlier: vx' in result.reason
    np.testing.assert_array_equal(kalman._state.theta, theta)


def test_a_correction_beyond_its_bound_is_not_applied():
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(gate=math.inf))
    kalman.reset('a wide prior')
    measured = np.zeros(9)
    measured[VX] = 3.0
    result = kalman.update(np.array([0.6, 0.0]), measured, np.zeros(9))
    assert not result.applied and 'bound' in result.reason
    assert np.all(kalman.correction(np.array([0.6, 0.0])) == 0)


def test_an_established_correction_may_not_jump_but_a_fresh_one_may_move_far():
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(**PLAIN))
    kalman.reset('a wide prior')
    measured = np.zeros(9)
    measured[VX] = 1.0
    assert kalman.update(np.array([0.6, 0.0]), measured, np.zeros(9)).applied
    for _ in range(ESTABLISHED):
        kalman.update(np.array([0.6, 0.0]), measured, np.zeros(9))
    far = measured.copy()
    far[VX] = -1.0
    # noise-free shots at one point: the correction is certain there, a 2 m/s step is a jump
    kalman._state.covariance += 1.0 * np.eye(3)
    result = kalman.update(np.array([0.6, 0.0]), far, np.zeros(9), np.full(9, 0.0))
    assert not result.applied and 'jump' in result.reason


def test_covariance_growth_without_excitation_is_refused_and_then_resets():
    settings = CorrectionSettings(drift=1.0, max_covariance=2.0, max_rejections=2)
    kalman = OnlineCorrection(LOWER, UPPER, settings)
    results = [kalman.update(np.array([0.6, 0.0]), np.zeros(9), np.zeros(9)) for _ in range(20)]
    refused = [r for r in results if not r.applied]
    assert refused and 'covariance blow-up' in refused[0].reason
    assert any(r.reset for r in results)
    assert np.all(np.isfinite(kalman._state.covariance))


def test_a_correction_that_predicts_worse_than_the_map_alone_is_not_applied():
    rng = np.random.default_rng(5)
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(window=5, **PLAIN))
    kalman.reset('a wide prior')
    for u in random_inputs(rng, 30):
        kalman.update(u, truth_residual(np.array([0.3, 0.0, 0.0]), kalman.features(u)),
                      np.zeros(9))
    assert kalman.active
    assert kalman.correction(np.array([0.5, 0.0]))[VX] == pytest.approx(0.3, abs=1e-3)
    for _ in range(5):                                   # the world is the map again
        kalman.update(np.array([0.5, 0.0]), np.zeros(9), np.zeros(9))
    assert not kalman.active and 'worse than the map alone' in kalman.reason
    assert np.all(kalman.correction(np.array([0.5, 0.0])) == 0)
    assert np.all(kalman.coefficients() == 0)
    assert kalman.raw_correction(np.array([0.5, 0.0]))[VX] > 0.02   # learned, not applied


def test_coefficients_are_the_applied_correction_in_the_maps_monomials():
    rng = np.random.default_rng(6)
    kalman = OnlineCorrection(LOWER, UPPER)
    kalman.reset('a wide prior')
    for u in random_inputs(rng, 10):
        kalman.update(u, rng.normal(scale=0.05, size=9) + 0.3, np.zeros(9))
    assert kalman.significant.all()
    u = random_inputs(rng, 7)
    s = kalman.features(u)
    np.testing.assert_allclose(s @ kalman.coefficients(), kalman.correction(u), atol=1e-15)
    assert np.all(kalman.correction(u)[:, 6:] == 0)           # the spin is left alone


def test_the_expected_miss_with_and_without_the_correction():
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(**PLAIN))
    kalman.reset('a wide prior')
    u = np.array([0.5, 0.0])
    with_it, alone = kalman.expected_miss(u, 0.5)
    assert with_it == alone                                # nothing applied yet
    rng = np.random.default_rng(8)
    for v in random_inputs(rng, 20):
        kalman.update(v, truth_residual(np.array([0.4, 0.0, 0.0]), kalman.features(v)),
                      np.zeros(9), np.full(9, 1e-4))
    with_it, alone = kalman.expected_miss(u, 0.5)
    assert with_it < 0.01 and alone == pytest.approx(0.5 * 0.4, rel=0.05)


def learned(rng, fingerprint='abc'):
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(drift=0.01, prior=(0.01,) * 3),
                              fingerprint=fingerprint)
    for u in random_inputs(rng, 12):
        assert kalman.update(u, rng.normal(scale=0.002, size=9), np.zeros(9)).applied
    return kalman


def test_save_and_load_round_trip(tmp_path):
    rng = np.random.default_rng(7)
    kalman = learned(rng)
    path = tmp_path / 'static_map.correction.json'
    kalman.save(path)
    loaded = OnlineCorrection.load(path, fingerprint='abc', lower=LOWER, upper=UPPER)
    u = random_inputs(rng, 5)
    np.testing.assert_array_equal(loaded.correction(u), kalman.correction(u))
    assert loaded.shots == 12 and loaded.settings == kalman.settings
    assert loaded.summary()['estimates'] == kalman.summary()['estimates']
    with pytest.raises(CorrectionError, match='learned on map abc'):
        OnlineCorrection.load(path, fingerprint='other')
    path.write_text('{"format": "turtle_kick.online_correction", "version": 2}')
    with pytest.raises(CorrectionError, match='checksum'):
        OnlineCorrection.load(path)
    with pytest.raises(CorrectionError, match='cannot read'):
        OnlineCorrection.load(tmp_path / 'missing.json')
    path.write_bytes(b'\xff\xfe\x00binary')
    with pytest.raises(CorrectionError, match='cannot read'):
        OnlineCorrection.load(path)


def _edited(data, change):
    """Apply ``change`` to a saved correction and sign it again, as a careful forger would."""
    from turtle_kick.model.map import online_correction
    data = json.loads(json.dumps(data))
    change(data)
    data.pop('checksum')
    return data | {'checksum': online_correction._checksum(data)}


def set_bias(component, value):
    def change(data):
        data['theta'][data['settings']['components'].index(component)][0] = value
    return change


@pytest.mark.parametrize('change, match', [
    (set_bias('vz', 1.4), None),                                 # within the bound: edited
    (set_bias('vx', -3.0), 'beyond the bound'),
    (set_bias('vx', 1e6), 'beyond the bound'),
    (lambda d: d['covariance'][0][0].__setitem__(0, -1.0), 'positive definite'),
    (lambda d: d.__setitem__('shots', -5), 'non-negative integers'),
    (lambda d: d.__setitem__('lower', [0.15]), 'input box'),
    (lambda d: d.__setitem__('lower', [0.2, -0.4]), "not the map's"),
    (lambda d: d.__setitem__('errors', [[-1.0, 2.0]]), 'recent errors'),
])
def test_a_hand_edited_correction_is_refused(tmp_path, change, match):
    """Unsigned edits fail the checksum; re-signed ones fail the guards of learning."""
    rng = np.random.default_rng(9)
    data = learned(rng).to_dict()
    path = tmp_path / 'correction.json'
    unsigned = json.loads(json.dumps(data))
    change(unsigned)
    path.write_text(json.dumps(unsigned))
    with pytest.raises(CorrectionError, match='checksum'):
        OnlineCorrection.load(path, 'abc', LOWER, UPPER)
    if match is not None:
        path.write_text(json.dumps(_edited(data, change)))
        with pytest.raises(CorrectionError, match=match):
            OnlineCorrection.load(path, 'abc', LOWER, UPPER)


def test_a_disagreeing_shot_and_then_a_wild_one_are_no_step_of_the_world():
    """A shot 4 sigma off, then a track of another ball 3 m/s off: an outlier, not a change."""
    rng = np.random.default_rng(10)
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(prior=(0.005,) * 3))
    for u in random_inputs(rng, 20):
        kalman.update(u, np.zeros(9), np.zeros(9), np.full(9, 0.01))
    theta, changes = kalman._state.theta.copy(), kalman.summary()['changes']
    off, wild = np.zeros(9), np.zeros(9)
    off[VX], wild[VX] = 0.42, 3.0
    assert kalman.update(np.array([0.5, 0.0]), off, np.zeros(9), np.full(9, 0.01)).applied
    result = kalman.update(np.array([0.6, 0.1]), wild, np.zeros(9), np.full(9, 0.01))
    assert not result.applied and 'outlier' in result.reason
    assert kalman.summary()['changes'] == changes
    assert np.max(np.abs(kalman._state.theta - theta)) < 0.05


def test_misses_are_each_learned_shot_against_the_correction_before_it():
    """Each learned shot: measured - (map + correction before it); none of a refused one."""
    rng = np.random.default_rng(8)
    kalman = OnlineCorrection(LOWER, UPPER, CorrectionSettings(**PLAIN))
    expected = []
    for u in random_inputs(rng, 12):
        measured = truth_residual(np.array([0.3, 0.1, 0.0]), kalman.features(u))
        measured += rng.normal(scale=0.02, size=9)
        before = kalman.raw_correction(u)
        assert kalman.update(u, measured, np.zeros(9)).applied
        expected.append([measured[OUTPUTS.index(c)] - before[OUTPUTS.index(c)]
                         for c in kalman.settings.components])
    np.testing.assert_allclose(kalman.misses, expected, rtol=0, atol=1e-12)
    assert kalman.misses.shape == (12, 3)
    assert np.abs(kalman.misses[-4:, 0]).mean() < np.abs(kalman.misses[:4, 0]).mean()
    kalman.update(np.array([0.5, 0.0]), np.full(9, np.nan), np.zeros(9))   # refused
    assert kalman.misses.shape == (12, 3)
    kalman.reset('the world moved')
    assert kalman.misses.shape == (0, 3)
