"""Learning from observed shots without ROS: truth robot, tracks, estimator, correction."""
from collections import Counter
from dataclasses import replace
import time

import numpy as np
import pytest
from turtle_kick.app.learning import FiredShot, LearnSettings, ShotLearner, start_state
from turtle_kick.app.planner import OK, Planner
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.map.inversion import path_at_range, rotate
from turtle_kick.model.map.online_correction import CorrectionSettings, OnlineCorrection, Update
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.robot.kicker import kick

TARGETS = [(x, 0.0, z) for x in (3.5, 4.5, 5.5, 6.5) for z in (0.551, 1.008, 1.510)]
#: The truth (accuracy, not consistency): the coil 4 % weaker and weakening 0.04 % per shot, the
#: lever 1.5 degrees above what its sensor says (a calibration offset the planner cannot see).
COIL, COIL_DRIFT, LEVER_OFFSET = -0.04, -0.0004, np.radians(1.5)


@pytest.fixture(scope='module', params=['ball_paper.yaml', 'ball.yaml'])
def shipped(request):
    """Return the map with the paper's airless ball, and with the shipped one (air on turf)."""
    return load_checked_map(ball_file=request.param)


def observe(q0, ball, rng, noise=0.015, start=0.02, duration=1.2, rate=50.0):
    """Return a camera's track of the true flight q0: times from the kick, noisy positions."""
    times = start + np.arange(0.0, duration, 1.0 / rate)
    positions = ball_path(q0, ball).states_at(times)[:, :3]
    return times, positions + rng.normal(0.0, noise, positions.shape)


def play(shipped, shots, learn, seed=0, correction=None, first=0):
    """
    Return the misses [m] of shots at the 12 targets in turn and the correction used.

    ``first``: the number of the first shot (the coil has drifted over those before it).
    """
    static_map, robot = shipped
    rng = np.random.default_rng(seed)
    planner = Planner(static_map, robot)
    correction = correction or OnlineCorrection.for_map(static_map)
    planner.set_correction(correction.coefficients())
    learner = ShotLearner(static_map, robot.ball, correction)
    volts = [float(v) for v in potentiometers_from_offset(robot.handler, robot.ball.radius,
                                                          (0.0, 0.0))]
    voltage = robot.solenoid.nominal_voltage
    misses = []
    for i in range(first, first + shots):
        now = 10.0 * (i + 1)
        target = TARGETS[i % len(TARGETS)]
        planner.set_potentiometers(*volts, now)
        first = planner.plan(target, 0, now)
        assert first.status == OK, first.reason
        for stamp in np.linspace(now - 0.1, now, 11):
            planner.set_lever_angle(first.lever_angle, stamp)
        plan = planner.refine(first, now)
        assert plan.status == OK, plan.reason
        u = (plan.duty_cycle, first.lever_angle)
        world = kick(robot, u[0], u[1] + LEVER_OFFSET, 0.0, 0.0,
                     voltage * (1 + COIL + COIL_DRIFT * i))
        q0 = rotate(world.ball_state, plan.aim_yaw)
        error, yaw, _, valid = path_at_range(q0, np.array(target), 0, robot.ball)
        assert valid
        misses.append(float(np.hypot(error, yaw * np.hypot(*target[:2]))))
        if learn:
            times, positions = observe(q0, robot.ball, rng)
            learner.learn(FiredShot((*u, 0.0, 0.0, voltage), 0.0, plan.aim_yaw), times,
                          positions)
            planner.set_correction(correction.coefficients())
    return np.array(misses), correction


@pytest.mark.slow
def test_learning_from_observed_shots_beats_the_uncorrected_map_against_a_drifting_truth(
        shipped):
    learned, correction = play(shipped, 40, learn=True)
    plain, _ = play(shipped, 40, learn=False)
    assert np.mean(learned[-10:]) < 0.03
    assert np.mean(learned[-10:]) * 3 <= np.mean(plain[-10:])
    assert correction.shots >= 35 and correction.active


@pytest.mark.slow
def test_the_saved_correction_makes_the_first_shot_after_a_restart_as_good(shipped, tmp_path):
    before, correction = play(shipped, 24, learn=True)
    path = tmp_path / 'static_map.correction.json'
    correction.save(path)
    loaded = OnlineCorrection.load(path, fingerprint=shipped[0].fingerprint)
    after, _ = play(shipped, 1, learn=False, correction=loaded, first=24)
    fresh, _ = play(shipped, 1, learn=False, first=24)
    assert after[0] <= max(2 * np.mean(before[-12:]), 0.02)
    assert after[0] < fresh[0]


@pytest.mark.parametrize('air', [False, True])
def test_start_state_flies_back_to_the_maps_start_along_the_flight(air):
    ball = load_checked_map()[1].ball
    ball = ball if air else replace(ball, air_density=0.0)
    assert ball.in_air == air
    q0 = np.array([0.3, 0.01, 0.12, 8.0, 0.2, 4.0, 0.0, -20.0, 0.0])
    later = ball_path(q0, ball).state_at(0.04)
    back = start_state(later, q0, ball)
    np.testing.assert_allclose(back[:6], q0[:6], atol=1e-4 if air else 1e-9)
    if air:                                   # and the air matters: flying back without it
        airless = start_state(later, q0, replace(ball, air_density=0.0))
        assert np.max(np.abs(airless[3:6] - q0[3:6])) > 0.05


@pytest.fixture()
def learner(shipped):
    static_map, robot = shipped
    correction = OnlineCorrection.for_map(static_map, CorrectionSettings())
    return ShotLearner(static_map, robot.ball, correction, LearnSettings())


def a_shot(shipped, rng, **kwargs):
    static_map, robot = shipped
    u = (0.6, 0.1, 0.0, 0.0, robot.solenoid.nominal_voltage)
    q0 = kick(robot, *u).ball_state
    return FiredShot(u, 0.0), observe(q0, robot.ball, rng, **kwargs)


def test_short_noisy_and_non_finite_tracks_do_not_update_the_correction(shipped, learner):
    rng = np.random.default_rng(1)
    shot, (times, positions) = a_shot(shipped, rng, duration=0.1)
    result = learner.learn(shot, times, positions)
    assert not result.applied and 'track too short' in result.reason
    shot, (times, positions) = a_shot(shipped, rng, noise=0.3)
    result = learner.learn(shot, times, positions)
    assert not result.applied and ('too noisy' in result.reason or 'estimate' in result.reason)
    shot, (times, positions) = a_shot(shipped, rng)
    positions[::4] = np.nan                   # NaN observations are dropped, not learned from
    times[1::8] = np.inf                      # (enough stay for the short first arc on turf)
    result = learner.learn(shot, times, positions)
    assert result.applied, result.reason
    assert np.all(np.isfinite(learner.correction.coefficients()))
    assert learner.correction.shots == 1
    result = learner.learn(FiredShot((np.nan, 0.1, 0.0, 0.0, 380.0), 0.0), times, positions)
    assert not result.applied and 'finite' in result.reason


def test_an_outlier_track_is_not_learned_from(shipped, learner):
    rng = np.random.default_rng(2)
    for _ in range(5):
        shot, (times, positions) = a_shot(shipped, rng)
        assert learner.learn(shot, times, positions).applied
    shot, (times, positions) = a_shot(shipped, rng)
    positions[:, 0] *= 1.3                    # a track of another ball, 30 % faster
    result = learner.learn(shot, times, positions)
    assert not result.applied and 'outlier' in result.reason
    assert learner.correction.shots == 5


def test_an_estimator_that_overflows_does_not_update_the_correction(
        shipped, learner, monkeypatch):
    import turtle_kick.app.learning as learning

    def overflow(*args, **kwargs):
        raise OverflowError('math range error')
    monkeypatch.setattr(learning, 'estimate_flight', overflow)
    shot, (times, positions) = a_shot(shipped, np.random.default_rng(3))
    result = learner.learn(shot, times, positions)
    assert not result.applied and 'no flight estimate: math range error' in result.reason
    assert learner.correction.shots == 0 and learner.correction._state.resets == 0


def test_a_flood_of_observations_is_thinned_evenly_in_time_and_still_learned_from(
        shipped, learner):
    shot, (times, positions) = a_shot(shipped, np.random.default_rng(4), rate=20000.0)
    assert times.size == 24000
    dropped = Counter()
    kept, _ = learner.track(shot, times, positions, dropped)
    limit = learner.settings.max_points
    assert limit // 2 < kept.size <= limit
    assert np.max(np.diff(kept)) < 3 * (kept[-1] - kept[0]) / limit      # evenly in time
    assert dropped[f'over max_points {limit}'] > 10000
    started = time.perf_counter()
    result = learner.learn(shot, times, positions)
    print(f'flood of {times.size}: estimate and update in {time.perf_counter() - started:.2f} s')
    assert result.applied, result.reason


def test_a_refusal_counts_the_observations_left_out_by_reason(shipped, learner):
    rng = np.random.default_rng(5)
    shot, (times, positions) = a_shot(shipped, rng)
    result = learner.measure(shot, [], [], {"in frame 'map' (expected 'base_link')": 40})
    assert result.reason == ('track too short: 0 points over 0.00 s (need 15 over 0.25 s); '
                             "dropped 40 in frame 'map' (expected 'base_link'): shot not used")
    positions[::2] = np.nan
    result = learner.measure(replace(shot, time=0.5), times, positions)
    assert 'track too short' in result.reason
    assert f'dropped {times.size // 2} non-finite, ' in result.reason
    assert 'outside the window' in result.reason


def test_learning_through_the_bounce_lowers_the_velocity_error_of_the_first_arc(shipped):
    """
    The same tracks (1.4 s, through the first bounce), the first arc alone or all of it.

    In air the first arc alone pins the velocity poorly (drag and lift trade against it): the
    bounce cuts its error by a third or more; airless the closed form already fits it well.
    """
    static_map, robot = shipped
    errors = {True: [], False: []}
    rng = np.random.default_rng(6)
    for i in range(8):
        u = (0.55 + 0.05 * i, 0.1, 0.0, 0.0, robot.solenoid.nominal_voltage)
        q0 = kick(robot, *u).ball_state
        times, positions = observe(q0, robot.ball, rng, duration=1.4)
        for first_arc in (True, False):
            learner = ShotLearner(static_map, robot.ball, OnlineCorrection.for_map(static_map),
                                  LearnSettings(window=1.4, first_arc=first_arc))
            measured = learner.measure(FiredShot(u, 0.0), times, positions)
            assert not isinstance(measured, Update), measured.reason
            error = measured.measured[3:6] - start_state(q0, measured.predicted, robot.ball)[3:6]
            errors[first_arc].append(np.linalg.norm(error))
    first, through = (np.sqrt(np.mean(np.square(errors[k]))) for k in (True, False))
    print(f'RMS velocity error: first arc {100 * first:.1f} cm/s, through the bounce '
          f'{100 * through:.1f} cm/s')
    assert through < (0.7 if robot.ball.in_air else 1.0) * first
