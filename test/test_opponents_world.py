"""
The simulated opponents (truth, not the chooser's model): the keeper's run and shot outcomes.

Independent truths: the keeper's track against the hand-computed motion (a dead time, then
constant acceleration to the top speed), straight-line balls whose outcome is plain geometry,
and the keeper's start by behaviour.
"""
import math

import numpy as np
import pytest
from turtle_kick.app.opponents_world import (
    draw_keeper, keeper_start, keeper_track, KeeperSpread, shot_outcome)
from turtle_kick.files.field_config import load_goal, load_opponents
from turtle_kick.model.shooting.goal import GoalPose

GOAL = GoalPose(6.0, 0.0, math.pi)
R = 0.11


@pytest.fixture(scope='module')
def world():
    keeper, player = load_opponents()
    return load_goal(), keeper, player


def straight(end, height=0.3, speed=10.0):
    """Return a ball from (0.3, 0, height) straight through ``end`` (x, y) at ``speed``."""
    start = np.array([0.3, 0.0, height])
    way = np.array([end[0], end[1], height]) - start
    times = np.arange(0, 2.0, 0.005)
    return times, start + np.outer(times * speed / np.linalg.norm(way), way)


def test_the_keeper_track_is_the_hand_computed_motion(world):
    _, keeper, _ = world          # 0.22 s dead time, 3 m/s^2 to 1.5 m/s (after 0.5 s)
    times = np.array([0.0, 0.22, 0.42, 0.72, 1.22, 5.0])
    track = keeper_track(times, (6.0, 0.0), (6.0, 2.0), keeper)
    covered = [0.0, 0.0, 0.5 * 3 * 0.2 ** 2, 0.375, 0.375 + 1.5 * 0.5, 2.0]
    assert track[:, 1] == pytest.approx(covered)
    assert track[:, 0] == pytest.approx(6.0)


def test_a_ball_past_a_far_keeper_scores_and_one_at_it_is_saved(world):
    goal, keeper, player = world
    times, points = straight((6.7, 0.6))
    far = shot_outcome(times, points, GOAL, goal, R, keeper, (5.7, -0.8), player)
    assert far.outcome == 'goal'
    at = shot_outcome(times, points, GOAL, goal, R, keeper, (5.7, 0.55), player)
    assert at.outcome == 'saved' and at.time < 0.6


def test_a_keeper_that_runs_far_enough_saves_and_a_slow_one_does_not(world):
    goal, keeper, player = world
    times, points = straight((6.5, 0.8), speed=4.0)      # ~1.6 s to the line
    assert shot_outcome(times, points, GOAL, goal, R, keeper, (5.7, -0.5), player
                        ).outcome == 'saved'
    slow = keeper.__class__(**{**keeper.__dict__, 'top_speed': 0.3, 'acceleration': 0.5})
    assert shot_outcome(times, points, GOAL, goal, R, slow, (5.7, -0.5), player
                        ).outcome == 'goal'


@pytest.mark.parametrize('end, height, outcome', [
    ((6.0, 1.6), 0.3, 'wide'), ((6.0, 0.0), 1.5, 'over'), ((6.0, 0.95), 0.3, 'post')])
def test_the_goal_plane_decides_without_a_touch(world, end, height, outcome):
    goal, _, player = world
    times, points = straight(end, height)
    assert shot_outcome(times, points, GOAL, goal, R, player=player).outcome == outcome


def test_a_standing_defender_blocks_and_the_first_touch_decides(world):
    goal, keeper, player = world
    times, points = straight((6.5, 0.0))
    result = shot_outcome(times, points, GOAL, goal, R, keeper, (5.7, 0.0), player,
                          [(3.0, 0.1)])
    assert result.outcome == 'blocked'
    lob = points.copy()
    lob[:, 2] = 1.0 - (lob[:, 0] - 3.0) / 6.0     # 1.0 m over the defender, 0.5 m at the line
    assert shot_outcome(times, lob, GOAL, goal, R, player=player, defenders=[(3.0, 0.1)]
                        ).outcome == 'goal'


def test_the_keeper_starts_where_its_behaviour_puts_it_never_behind_its_line(world):
    spread = KeeperSpread(start_sd=0.0)
    rng = np.random.default_rng(0)
    assert keeper_start(GOAL, (0, 0), 'centred', 0.0, spread, rng) == pytest.approx((5.7, 0.0))
    side = GoalPose(6.0, 3.0, math.pi)
    out = np.array(keeper_start(side, (0, 0), 'advancing', 2.0, spread, rng))
    assert np.linalg.norm(out - (6.0, 3.0)) == pytest.approx(2.0)
    off = out - (6.0, 3.0)
    assert off[0] * -3.0 - off[1] * -6.0 == pytest.approx(0.0, abs=1e-9)   # towards the ball
    jittered = [keeper_start(GOAL, (0, 0), 'following', 0.0, KeeperSpread(start_sd=1.0), rng)
                for _ in range(200)]
    assert all(x <= 6.0 + 1e-12 for x, _ in jittered)
    with pytest.raises(ValueError):
        keeper_start(GOAL, (0, 0), 'dancing', 0.0, spread, rng)


def test_the_truth_keeper_draws_vary_about_the_configured_keeper(world):
    _, keeper, _ = world
    rng = np.random.default_rng(1)
    drawn = [draw_keeper(keeper, KeeperSpread(), rng) for _ in range(2000)]
    assert np.mean([k.reaction_time for k in drawn]) == pytest.approx(0.22, abs=0.005)
    assert np.std([k.top_speed for k in drawn]) == pytest.approx(0.2, rel=0.1)
