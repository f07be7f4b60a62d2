"""
The ``match`` demo (ROS-free): its scenarios, the baselines' targets, the paired test.

A world that differs from the model (the truth robot, air on turf, the capacitor's spread:
doc/shooting.md); here only the demo's own arithmetic, that a seed repeats a run and what the
command writes.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest
from turtle_kick.analysis.plots import pixel_size
from turtle_kick.demo import match
from turtle_kick.model.robot.kicker import kick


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


@pytest.mark.slow
def test_the_robots_learn_from_their_shots_and_score_takes_the_residuals_spread():
    """
    Each strategy's robot learns its own correction; score's spread is the residuals' after 10.

    Against the world's truth robot (its coil 5 % weaker): the learned correction brings the
    map's launch velocity nearer the truth robot's kick than the uncorrected map, for a shot
    none of them fired. Without learning nothing is learned and the spread is the configured.
    """
    m = match.Match()
    learned, spreads = [], []
    for index in range(12):
        scenario, world_seed = match.draw_scenario(5, 10 + index, m.spread)
        for name in match.STRATEGIES:
            played = m.play(scenario, world_seed, name)
            learned.append(played['learned'])
            if name == 'score':
                spreads.append(played['spread'])
    assert sum(learned) >= 30                                    # of 36 shots
    assert spreads[0].startswith('configured')
    assert spreads[-1].startswith('the residuals of')
    corrections = {name: learner.correction.coefficients()
                   for name, learner in m.learners.items()}
    assert not np.array_equal(corrections['centre'], corrections['score'])  # its own shots
    u, offset, voltage = (0.6, 0.1), (0.0, 0.0), 400.0
    reduced = m.planner.static_map.reduce(*offset, voltage)
    truth = kick(m.world_robot, *u, *offset, voltage).ball_state[3:6]
    before = np.linalg.norm(reduced.predict(u)[3:6] - truth)
    after = np.linalg.norm(reduced.corrected(corrections['score']).predict(u)[3:6] - truth)
    assert after < 0.5 * before, (before, after)
    plain = match.Match(learn=False)
    played = plain.play(*match.draw_scenario(5, 10, plain.spread), 'score')
    assert 'learned' not in played and played['spread'].startswith('configured')


def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    return int.from_bytes(data[16:20], 'big'), int.from_bytes(data[20:24], 'big')


@pytest.mark.slow
def test_the_demo_command_prints_the_table_and_writes_the_plots(run_cli, tmp_path):
    out = run_cli('demo', '--settings', 'match', '--scenarios', 6, '--seed', 2,
                  '--output-dir', tmp_path, '--json', check=True)
    result = json.loads(out.stdout)
    assert (result['scenarios'], result['seed'], result['learn']) == (6, 2, True)
    assert all(n >= 4 for n in result['learned'].values())
    assert set(result['table']) == set(match.STRATEGIES)
    assert all(sum(row.values()) == 6 for row in result['table'].values())
    files = {key: Path(path) for key, path in result['files'].items()}
    assert _png_size(files['reliability']) == pixel_size('reliability')
    views = [key for key in files if key.startswith('view_')]
    assert views, 'at least one goal view'
    assert all(_png_size(files[key]) == pixel_size('shot') for key in views)
    saved = json.loads(files['summary'].read_text())
    assert saved['summary']['table'] == result['table']
    assert len(saved['results']['score']) == 6
    text = run_cli('demo', '--settings', 'match', '--scenarios', 1, '--no-learning',
                   '--output-dir', tmp_path / 'text', check=True).stdout
    assert 'free-interval' in text and 'McNemar' in text and 'match_reliability.png' in text
    assert 'no learning' in text and 'learned from' not in text


@pytest.mark.parametrize('args, words', [
    (['--settings', 'match', 'paper'], 'runs alone'),
    (['--settings', 'match', '--scenarios', '0'], '--scenarios'),
])
def test_bad_match_flags_exit_2_with_one_line(run_cli, tmp_path, args, words):
    out = run_cli('demo', *args, '--output-dir', tmp_path)
    assert out.returncode == 2, out.stdout
    assert len(out.stderr.strip().splitlines()) == 1 and words in out.stderr, out.stderr
    assert not list(tmp_path.iterdir())
