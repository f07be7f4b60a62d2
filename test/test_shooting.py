"""
The shot chooser (app/shooting.py): the chance of a goal and the choice of the shot.

World = model here (the chooser's own ball model and map judge its shots): these are
consistency tests of the search and of its approximations; the accuracy goals need the
simulated opponents of kicker_sim.
"""
import dataclasses
import math

import numpy as np
import pytest
from turtle_kick.app.planner import Planner
from turtle_kick.app.shooting import (
    FLAT,
    INVALID_INPUT,
    KickSpread,
    LOB,
    Opponents,
    REJECTED,
    SHOOT,
    ShootSettings,
    ShotChooser,
    STALE_OPPONENTS,
)
from turtle_kick.files.field_config import load_goal, load_opponents, load_spread, SpreadDefaults
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.shooting.goal import GoalPose

VOLTAGE, OFFSET = 400.0, (0.0, 0.0)


@pytest.fixture(scope='module')
def setup():
    static_map, robot = load_checked_map()
    keeper, player = load_opponents()
    return static_map, robot, load_goal(), keeper, player, KickSpread.configured(load_spread())


#: A calibrated robot's spread (the lever's settle tolerance, 0.5 % of the voltage, 5 cm/s per
#: component of the launch velocity): the branch tests do not depend on config/shooting.yaml.
NARROW = KickSpread.configured(SpreadDefaults(0.005, 2.0, 0.05, 10))


def chooser(setup, spread=None, keeper=None, **settings):
    static_map, robot, goal, default_keeper, player, default_spread = setup
    return ShotChooser(static_map, robot, goal, keeper or default_keeper, player,
                       spread or default_spread, ShootSettings(**settings))


def ranked(decision):
    return ([decision.chosen] if decision.chosen else []) + list(decision.alternatives)


@pytest.mark.parametrize('lateral_targets, flat_at_most', [(5, 0.05), (9, 0.5)])
def test_over_an_advanced_keeper_only_a_lob_scores(setup, lateral_targets, flat_at_most):
    """
    The keeper 2 m out of a goal 6 m away: flat shots are saved, a lob drops in behind it.

    Aimed within 0.6 m of the centre (5 targets across) every flat shot is saved; with the
    corners too (9, the default) the best flat one slips past the keeper's reach a quarter of
    the time, still far below the lob.
    """
    decision = chooser(setup, NARROW, lateral_targets=lateral_targets).choose(
        GoalPose(6.0, 0.0, math.pi), OFFSET, VOLTAGE, Opponents(keeper=(4.0, 0.0)))
    assert decision.status == SHOOT and decision.chosen.branch == LOB
    assert decision.chosen.chance > 0.9
    flat = [c for c in decision.alternatives if c.branch == FLAT]
    assert flat and max(c.chance for c in flat) < flat_at_most


@pytest.mark.parametrize('lateral_targets, lob_at_most', [(5, 0.05), (9, 0.6)])
def test_below_the_bar_with_the_keeper_on_its_line_only_a_flat_shot_scores(
        setup, lateral_targets, lob_at_most):
    """
    A lob cannot pass over a keeper on its line and under the bar; it is too slow beside it.

    Into a corner (9 targets across) a slow lob beats the keeper's reach about half the time,
    far less often than the flat shot.
    """
    decision = chooser(setup, NARROW, lateral_targets=lateral_targets).choose(
        GoalPose(4.5, 0.0, math.pi), OFFSET, VOLTAGE, Opponents(keeper=(4.4, 0.0)))
    assert decision.status == SHOOT and decision.chosen.branch == FLAT
    assert decision.chosen.chance > 0.9 and decision.chosen.target[2] < 1.0 - 0.1155
    lobs = [c for c in decision.alternatives if c.branch == LOB]
    assert lobs and max(c.chance for c in lobs) < lob_at_most


def test_the_linearised_chance_against_brute_force_sampling(setup):
    """The same candidates, each draw flown (brute force) vs the first-order paths."""
    spread = KickSpread(0.01, 5.0, np.eye(3) * 0.15 ** 2, 'test')
    pose, opponents = GoalPose(5.0, 0.0, math.pi), Opponents(keeper=(4.9, 0.0))
    # 5 targets across (the 9 of the default add corner lobs, whose first-order crossing height
    # spreads 30 % wider than the flown draws': 0.13 against 0.10 m at this spread)
    linear = chooser(setup, spread, samples=300, lateral_targets=5)
    found = linear.candidates(pose, OFFSET, VOLTAGE, opponents)
    candidates = found[:3] + [c for c in found if c.bounces >= 1][:1]      # and a bounce shot
    assert candidates[-1].bounces >= 1
    first = linear.evaluate(candidates, pose, OFFSET, VOLTAGE, opponents, spread)
    brute = chooser(setup, spread, samples=300, method='sampled', lateral_targets=5).evaluate(
        candidates, pose, OFFSET, VOLTAGE, opponents, spread)
    chances = [(a.chance, b.chance) for a, b in zip(first, brute)]
    assert any(0.1 < p < 0.9 for p, _ in chances), chances
    for (p, q), a, b in zip(chances, first, brute):
        # independent draws of 300: 3 standard deviations of the difference, at most 0.12
        assert abs(p - q) <= 3 * math.sqrt(max(p * (1 - p) + q * (1 - q), 0.01) / 300), chances
        sa, sb = a.crossings[np.isfinite(a.crossings[:, 0])], b.crossings[
            np.isfinite(b.crossings[:, 0])]
        assert np.allclose(sa.mean(0), sb.mean(0), atol=0.02)
        assert np.allclose(sa.std(0), sb.std(0), rtol=0.25, atol=0.005)


@pytest.mark.parametrize('pose, opponents, tripled', [
    (GoalPose(5.0, 0.0, math.pi), Opponents(keeper=(4.9, 0.0)), False),
    (GoalPose(5.5, 0.0, math.pi), Opponents(keeper=(5.4, 0.0)), True),
    (GoalPose(6.0, 1.0, math.pi), Opponents(keeper=(5.5, 0.8), obstacles=((3.0, 0.5),)), True),
])
def test_the_grid_s_first_order_chance_equals_the_flown_one(setup, pose, opponents, tripled):
    """
    The grid's 'linear' vs 'flown' (the method before it), with the same draws.

    'linear' takes the derivatives from the grid's paths (none flown); 'flown' flies the
    candidate's path and two finite-difference paths per decision.

    With common draws the difference is the methods' alone: within 0.03 for each candidate
    (one Monte-Carlo standard error of 256 draws at p = 0.5; measured at most 0.012 here and
    0.027 over 264 candidates of the benchmark's scenarios) and 0.01 on average.
    """
    spread = KickSpread(0.015, 6.0, np.eye(3) * 0.15 ** 2, 'test') if tripled else setup[-1]
    fast = chooser(setup, spread)
    found = fast.candidates(pose, OFFSET, VOLTAGE, opponents)
    first = fast.evaluate(found, pose, OFFSET, VOLTAGE, opponents, spread)
    flown = chooser(setup, spread, method='flown').evaluate(
        found, pose, OFFSET, VOLTAGE, opponents, spread)
    chances = np.array([(a.chance, b.chance) for a, b in zip(first, flown)])
    assert np.any((chances > 0.1) & (chances < 0.9)), chances
    difference = np.abs(chances[:, 0] - chances[:, 1])
    assert difference.max() <= 0.03 and difference.mean() <= 0.01, chances


def test_below_the_minimum_chance_it_does_not_shoot_and_says_the_best(setup):
    decision = chooser(setup, min_chance=0.999).choose(
        GoalPose(5.5, 0.0, math.pi), OFFSET, VOLTAGE, Opponents(keeper=(5.4, 0.0)))
    assert decision.status == REJECTED and decision.chosen is None
    assert 0.0 < decision.best_chance < 0.999 and f'{decision.best_chance:.2f}' in decision.reason
    assert decision.alternatives[0].chance == decision.best_chance


def test_ties_go_to_the_earlier_arrival(setup):
    decision = chooser(setup).choose(GoalPose(5.0, 0.0, math.pi), OFFSET, VOLTAGE)
    assert decision.status == SHOOT and decision.chosen.chance == 1.0
    ties = [c for c in decision.alternatives if c.chance == decision.chosen.chance]
    assert ties and all(decision.chosen.time_of_arrival <= c.time_of_arrival for c in ties)


@pytest.mark.parametrize('pose, opponents, status, words', [
    (GoalPose(-5.0, 0.0, 0.0), Opponents(), INVALID_INPUT, 'behind the robot'),
    (GoalPose(5.0, 0.0, 0.0), Opponents(), INVALID_INPUT, 'faces away'),
    (GoalPose(math.nan, 0.0, math.pi), Opponents(), INVALID_INPUT, 'finite'),
    (GoalPose(5.0, 0.0, math.pi), Opponents(keeper=(math.nan, 0.0)), INVALID_INPUT, 'finite'),
    (GoalPose(5.0, 0.0, math.pi), Opponents(obstacles=((3.0, math.inf),)), INVALID_INPUT,
     'finite'),
    (GoalPose(5.0, 0.0, math.pi), Opponents(keeper=(4.9, 0.0), keeper_stamp=9.5),
     STALE_OPPONENTS, 'keeper reading 0.50 s old'),
    (GoalPose(5.0, 0.0, math.pi), Opponents(obstacles=((3.0, 0.0),), obstacles_stamp=math.nan),
     STALE_OPPONENTS, 'obstacles'),
])
def test_bad_or_stale_inputs_are_refused_and_change_nothing(setup, pose, opponents, status,
                                                            words):
    shooter = chooser(setup)
    decision = shooter.choose(pose, OFFSET, VOLTAGE, opponents, now=10.0)
    assert decision.status == status and words in decision.reason, decision.reason
    assert decision.chosen is None and not decision.shoot and not shooter._grids


def test_fresh_opponents_are_used(setup):
    decision = chooser(setup).choose(GoalPose(5.0, 0.0, math.pi), OFFSET, VOLTAGE,
                                     Opponents(keeper=(4.9, 0.0), keeper_stamp=9.9), now=10.0)
    assert decision.status == SHOOT and 'saved' in str(ranked(decision)[-1].outcomes)


def test_the_observed_shots_residuals_replace_the_configured_spread(setup):
    spread = setup[-1]
    rng = np.random.default_rng(0)
    few = rng.normal(0, 0.2, (spread.minimum_shots - 1, 3))
    assert spread.with_residuals(few) is spread
    many = rng.normal(0, [0.2, 0.1, 0.05], (400, 3))
    learned = spread.with_residuals(many)
    assert learned.lever_angle_sd == 0 and '400 observed shots' in learned.source
    assert np.sqrt(np.diag(learned.velocity_covariance)) == pytest.approx([0.2, 0.1, 0.05],
                                                                          rel=0.15)


def test_the_chosen_shot_goes_through_the_planner_s_second_step(setup):
    """Planner.refine keeps the shot's lever angle (so its branch) and re-solves the duty."""
    static_map, robot = setup[0], setup[1]
    decision = chooser(setup).choose(GoalPose(6.0, 0.0, math.pi), OFFSET, VOLTAGE,
                                     Opponents(keeper=(4.0, 0.0)))
    shot = decision.chosen
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, OFFSET)
    for stamp in (0.95, 1.0):
        planner.set_potentiometers(float(volts[0]), float(volts[1]), stamp)
        planner.set_capacitor_voltage(VOLTAGE, stamp)
        planner.set_lever_angle(shot.lever_angle, stamp)
    fired = planner.refine(shot.plan(OFFSET, VOLTAGE), 1.0)
    assert fired.reachable, fired.reason
    assert fired.lever_angle == pytest.approx(shot.lever_angle)
    assert fired.duty_cycle == pytest.approx(shot.duty_cycle, abs=0.01)
    assert fired.time_of_arrival == pytest.approx(shot.time_of_arrival, abs=0.02)


def test_settings_are_checked():
    with pytest.raises(ValueError):
        ShootSettings(method='guess')
    with pytest.raises(ValueError):
        ShootSettings(min_chance=1.5)
    assert dataclasses.replace(ShootSettings(), samples=64).samples == 64
