"""
The ``match`` demo (ROS-free): its scenarios, the baselines' targets, the paired test.

A world that differs from the model (the truth robot, air on turf, the capacitor's spread:
doc/shooting.md); here only the demo's own arithmetic and that a seed repeats a run.
"""
import math

import pytest
from turtle_kick.demo import match


def test_mcnemar_is_the_exact_binomial_test_of_the_discordant_pairs():
    result = match.mcnemar([1, 1, 1, 0, 1], [0, 0, 0, 0, 1])
    assert (result['only_first'], result['only_second']) == (3, 0)
    assert result['p_value'] == pytest.approx(0.25)      # 2 x 0.5^3
    assert match.mcnemar([1, 0], [1, 0])['p_value'] == 1.0


def test_the_scenarios_follow_the_stated_distribution():
    spread = match.KeeperSpread()
    drawn = [match.draw_scenario(0, i, spread)[0] for i in range(300)]
    assert all(3.0 <= s.distance <= 9.0 and abs(s.bearing) <= 45.0 for s in drawn)
    assert {s.behaviour for s in drawn} == set(match.BEHAVIOURS)
    assert {len(s.defenders) for s in drawn} == {0, 1, 2}
    for s in drawn:     # the goal is at its distance, facing the shooter (base_link origin)
        assert math.hypot(s.pose.x, s.pose.y) == pytest.approx(s.distance)
        assert s.pose.to_goal([0.0, 0.0])[0] > 0
        assert s.pose.to_goal(s.keeper_at)[0] >= -1e-12          # never behind its line
    assert match.draw_scenario(0, 7, spread) == match.draw_scenario(0, 7, spread)


def test_the_free_interval_target_avoids_the_keeper():
    m = match.Match()
    scenario = match.Scenario(match.GoalPose(6.0, 0.0, math.pi), 'centred', (5.7, 0.3), (),
                              6.0, 0.0)
    target = match.free_interval_target(scenario, m.goal, m.keeper, m.player, 0.11)
    assert target[1] < 0.3 - 0.36 - 0.11 and target[2] == match.BASELINE_HEIGHT
    assert abs(target[1]) <= 1.0 - 0.11


def test_a_seed_repeats_a_run_and_the_summary_counts_every_play():
    first, second = match.run(3, 5), match.run(3, 5)
    assert first['results'] == second['results']
    table = first['summary']['table']
    assert all(sum(row.values()) == 3 for row in table.values())
    assert 'mean_predicted' in first['summary'] and 'brier' in first['summary']
