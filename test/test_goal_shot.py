"""
kick_planner's shots at a goal without ROS: the request, the shot sequence, the guards.

Consistency: the chooser, the planner and the shipped map of the paper's ball (no air) are one
model. The opponents' readings' age and finiteness refuse a request; a chosen shot is the
planner's own plan at the chosen lever angle and goes through the shot sequence to one fire.
"""
import math
from types import SimpleNamespace

import numpy as np
import pytest
from turtle_kick.app.goal_shot import GoalShots
from turtle_kick.app.planner import Planner, PlannerSettings
from turtle_kick.app.shooting import KickSpread, ShootSettings, ShotChooser
from turtle_kick.app.shot_sequence import Command, Fire, Rejected, SequenceSettings, ShotSequence
from turtle_kick.files.field_config import load_goal, load_opponents, load_spread
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.map.online_correction import CorrectionSettings, OnlineCorrection
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.shooting.goal import GoalPose
from turtle_kick.nodes.goal_requests import GoalRequests

NOW = 50.0
GOAL = GoalPose(5.3, 0.0, math.pi)


@pytest.fixture(scope='module')
def shipped():
    return load_checked_map(ball_file='ball_paper.yaml')


@pytest.fixture
def shots(shipped):
    static_map, robot = shipped
    planner = Planner(static_map, robot, settings=PlannerSettings(settle_time=0.05))
    keeper, player = load_opponents()
    chooser = ShotChooser(static_map, robot, load_goal(), keeper, player,
                          KickSpread.configured(load_spread()), ShootSettings(samples=64))
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, (0.0, 0.0))
    planner.set_potentiometers(*map(float, volts), NOW)
    planner.set_capacitor_voltage(400.0, NOW)
    planner.set_lever_angle(0.0, NOW)
    return GoalShots(planner, chooser)


def test_a_request_with_a_keeper_plans_the_chosen_shot_away_from_it(shots):
    shots.set_keeper((5.0, 0.4), NOW)
    plan = shots.request(GOAL, NOW)
    assert plan.reachable, plan.reason
    chosen = shots.decision.chosen
    assert plan.target == pytest.approx(chosen.target) and plan.bounces == chosen.bounces
    assert plan.lever_angle == pytest.approx(chosen.lever_angle)    # the branch stays
    assert plan.target[1] < 0.4 - 0.36
    values = shots.values(plan.target)
    assert values['request'] == 'goal' and values['chance'] == chosen.chance
    assert values['alternative']['chance'] <= chosen.chance
    assert shots.values((1.0, 2.0, 3.0)) == {}     # another target's status: none of it


@pytest.mark.parametrize('keeper, stamp, obstacles, pose, code, words', [
    ((5.0, 0.4), NOW - 0.5, (), GOAL, 'stale_opponents', 'keeper reading 0.50 s old'),
    ((math.nan, 0.4), NOW, (), GOAL, 'invalid_input', 'finite'),
    (None, NOW, ((3.0, math.nan),), GOAL, 'invalid_input', 'finite'),
    ((5.0, 0.4), NOW, (), GoalPose(-5.3, 0.0, 0.0), 'invalid_input', 'behind'),
    ((5.0, 0.4), NOW, (), GoalPose(math.nan, 0.0, math.pi), 'invalid_input', 'finite'),
])
def test_stale_or_nan_opponents_and_goals_behind_are_refused(shots, keeper, stamp, obstacles,
                                                             pose, code, words):
    if keeper is not None:
        shots.set_keeper(keeper, stamp)
    shots.set_obstacles(obstacles, stamp)
    plan = shots.request(pose, NOW)
    assert plan.status == code and words in plan.reason and not plan.reachable


def test_a_keeper_someone_publishes_but_not_yet_seen_refuses_the_request(shots):
    plan = shots.request(GOAL, NOW, expected=('keeper',))
    assert plan.status == 'stale_opponents' and 'no keeper reading received yet' in plan.reason
    assert shots.request(GOAL, NOW).reachable          # nobody publishes one: no keeper
    shots.set_keeper((5.0, 0.4), NOW)
    assert shots.request(GOAL, NOW, expected=('keeper',)).reachable


def test_the_opponents_going_silent_while_aiming_blocks_the_fire(shots):
    shots.set_keeper((5.0, 0.4), NOW)
    assert shots.stale(NOW + 0.1) is None
    code, reason = shots.stale(NOW + 0.5)
    assert code == 'stale_opponents' and 'keeper' in reason


def test_below_the_minimum_chance_the_request_is_rejected_with_the_best_chance(shots):
    shots.chooser.settings = ShootSettings(samples=64, min_chance=1.0)
    shots.set_obstacles(((5.0, 0.6), (5.0, -0.6)), NOW)
    shots.set_keeper((5.0, 0.0), NOW)
    plan = shots.request(GOAL, NOW)
    assert plan.status == 'rejected'
    values = shots.values(plan.target)
    assert values['best_chance'] < 1.0 and 'chance' not in values


def test_a_goal_shot_goes_through_the_shot_sequence_to_one_fire(shots):
    shots.set_keeper((5.0, 0.4), NOW)
    planner = shots.planner
    sequence = ShotSequence(planner, SequenceSettings(settle_time=0.05))

    def request(now):
        return shots.request(GOAL, now)
    command = sequence.accept((5.3, 0.0, 0.0), NOW, plan_with=request)
    assert isinstance(command, Command)
    fire = None
    now = NOW
    while fire is None and now < NOW + 1.0:
        now += 0.004
        planner.set_lever_angle(command.plan.lever_angle, now)
        planner.set_potentiometers(*planner._potentiometers.value, now)
        planner.set_capacitor_voltage(400.0, now)
        fire = sequence.tick(now, command.plan.lever_angle)
    assert isinstance(fire, Fire) and fire.plan.target == command.plan.target
    again = sequence.accept((5.3, 0.0, 0.0), now, plan_with=request)
    assert isinstance(again, Rejected) and again.code == 'cooldown'


def test_the_learned_shots_misses_become_the_spread_once_there_are_enough(shots, shipped):
    """kick_planner hands the chooser its online correction's misses (nodes/goal_requests)."""
    static_map, _ = shipped
    correction = OnlineCorrection.for_map(static_map)
    requests = SimpleNamespace(node=SimpleNamespace(learning=SimpleNamespace(
        correction=correction)))
    rng = np.random.default_rng(0)
    for i in range(12):
        residuals = GoalRequests._residuals(requests)
        shots.set_keeper((5.0, 0.4), NOW)
        assert shots.request(GOAL, NOW, residuals).reachable
        spread = shots.values(shots.decision.chosen.target)['spread']
        assert spread == ('configured (shooting.yaml)' if i < 10
                          else f'the residuals of {i} observed shots'), (i, spread)
        u = np.r_[np.array([0.6, 0.0]) + rng.uniform(-0.1, 0.1, 2), 0.0, 0.0, 400.0]
        predicted = static_map.predict(u)
        measured = predicted + np.r_[0, 0, 0, rng.normal(0, 0.03, 3), 0, 0, 0]
        assert correction.update(u, measured, predicted).applied
    other = OnlineCorrection.for_map(static_map, CorrectionSettings(components=('vx', 'wy')))
    requests.node.learning.correction = other
    assert GoalRequests._residuals(requests) is None      # not the launch velocity


def test_a_new_learned_correction_reaches_the_choosers_grid(shots, shipped):
    """
    The chooser flies its grid with the planner's correction, also after a grid was cached.

    A coil that kicks 0.3 m/s slower along the shot (the correction learned from its shots):
    the grid after it is that of a fresh chooser with the correction, not the cached one.
    """
    offset, voltage, _ = shots.planner.measured_state()
    before = shots.chooser.grid(offset, voltage).points
    assert shots.request(GOAL, NOW).reachable
    terms = np.zeros((3, 9))
    terms[0, 3] = -0.3                                   # vx: the constant monomial
    assert shots.planner.set_correction(terms) == ''
    plan = shots.request(GOAL, NOW)
    assert plan.reachable, plan.reason
    after = shots.chooser.grid(offset, voltage).points
    static_map, robot = shipped
    fresh = ShotChooser(static_map, robot, load_goal(), *load_opponents(),
                        KickSpread.configured(load_spread()), ShootSettings(samples=64))
    fresh.set_correction(terms)
    np.testing.assert_array_equal(after, fresh.grid(offset, voltage).points)
    assert np.nanmax(np.abs(after - before)) > 0.1        # 0.3 m/s over seconds of flight


def test_prepare_flies_the_grid_of_a_new_correction_before_the_next_request(shots):
    """After a request, prepare() readies the grid with the new correction; not before one."""
    terms = np.zeros((3, 9))
    terms[0, 3] = -0.3
    offset, voltage, _ = shots.planner.measured_state()
    assert not shots.prepare(offset, voltage)            # no goal shot asked for: nothing
    assert not shots.chooser._grids
    assert shots.request(GOAL, NOW).reachable
    shots.planner.set_correction(terms)
    assert shots.prepare(offset, voltage)
    ready = shots.chooser.grid(offset, voltage)
    np.testing.assert_array_equal(shots.chooser.correction_terms, terms)
    assert shots.request(GOAL, NOW).reachable
    assert shots.chooser.grid(offset, voltage) is ready  # the request flew nothing new
