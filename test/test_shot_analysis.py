"""turtle_kick.analysis.shot_analysis: plate coordinates, path operations, Table-I statistics."""
from dataclasses import replace

import numpy as np
import pytest
from turtle_kick.analysis.shot_analysis import (
    bounces_before,
    distance_to_path,
    plate_coordinates,
    sampled_bounces,
    table,
    target_stats,
)
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.trajectory import Trajectory


def test_plate_coordinates_are_the_papers_x_right_and_z_up():
    ahead = (5.0, 0.0, 1.0)
    np.testing.assert_allclose(plate_coordinates([[5.0, -0.2, 0.7], [5.0, 0.3, 1.2]], ahead),
                               [[0.2, 0.7], [-0.3, 1.2]], atol=1e-15)
    left = (0.0, 4.0, 1.0)           # a target to the left: right of it is +x
    np.testing.assert_allclose(plate_coordinates([0.5, 4.0, 1.0], left), [0.5, 1.0], atol=1e-15)


def test_distance_to_path():
    path = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 1.0]])
    points = np.array([[0.5, 0, 0.3], [1.0, 0.0, 0.0], [3.0, 0, 1.0]])
    np.testing.assert_allclose(distance_to_path(points, path), [0.3, 0.0, 1.0], atol=1e-12)


def test_sampled_bounces_are_near_the_true_bounces():
    ball = Ball()
    trajectory = Trajectory(np.array([0.3, 0, ball.radius, 6, 0, 4, 0, -20, 0]), ball)
    samples = trajectory.states_at(np.linspace(0, 2.0, 500))[:, :3]
    true = trajectory.states_at(trajectory.bounce_time(np.arange(1, 3)))[:, :3]
    found = sampled_bounces(samples, ball.radius + 0.05)
    assert found.shape == (2, 3)
    np.testing.assert_allclose(found[:, 0], true[:, 0], atol=0.03)


def test_the_arc_a_path_passes_a_point_on():
    """The bounces before a point of the path: 0 on the first arc, 1 after bounce 1, ..."""
    ball = Ball()
    trajectory = Trajectory(np.array([0.3, 0, ball.radius, 6, 0, 4, 0, -20, 0]), ball)
    samples = trajectory.states_at(np.linspace(0, 2.0, 500))[:, :3]
    first, second = trajectory.bounce_time(np.arange(1, 3))
    floor = ball.radius + 0.05
    for t, arc in ((0.5 * first, 0), (first + 0.05, 1), (0.5 * (first + second), 1),
                   (second + 0.05, 2)):
        point = trajectory.states_at(np.array([t]))[0, :3] + [0.0, 0.002, 0.0]   # off the path
        assert bounces_before(samples, point, floor) == arc, (t, arc)


def test_target_stats_and_table():
    target = (4.5, 0.0, 1.0)
    impacts = np.array([[4.5, -0.1, 1.1], [4.5, -0.1, 0.9], [4.5, 0.3, 1.0]])
    stats = target_stats(target, 4, impacts, hit_radius=0.231)   # 4 shots, one never arrived
    np.testing.assert_allclose(stats.mean_error, [(0.1 + 0.1 - 0.3) / 3, 0.0], atol=1e-15)
    np.testing.assert_allclose(stats.std, [np.std([0.1, 0.1, -0.3], ddof=1), 0.1], atol=1e-15)
    assert stats.hits == 2 and stats.hit_rate == 0.5 and stats.impacts == 3
    assert stats.to_dict()['mean_error_x_cm'] == pytest.approx(-100 / 30)
    lonely = target_stats(target, 1, impacts[:1], 0.231)
    assert np.isnan(lonely.std).all() and lonely.hits == 1
    text = table({'a': [stats], 'b': [lonely]}).splitlines()
    assert len(text) == 3 and text[2].startswith('| 4.5') and '2/4' in text[2] and '1/1' in text[2]


def test_the_demo_counts_an_impact_on_another_arc_as_a_miss():
    """A one-bounce shot that meets the plate before its bounce is not the shot asked for."""
    from turtle_kick.demo.client import ShotRecord
    from turtle_kick.demo.experiment import _on_the_arc
    ball = Ball()
    trajectory = Trajectory(np.array([0.3, 0, ball.radius, 6, 0, 4, 0, -20, 0]), ball)
    path = trajectory.states_at(np.linspace(0, 2.0, 100))[:, :3]
    first = float(trajectory.bounce_time(1))
    before, after = trajectory.states_at(np.array([0.5 * first, first + 0.1]))[:, :3]
    shots = [ShotRecord(tuple(p), True, '', 0.5, p, path) for p in (before, after)]
    shots.append(ShotRecord(tuple(after), True, 'the ball missed the plate', 0.5, None, path))
    early, on_arc, missed = _on_the_arc(shots, 1, ball.radius + 0.1)
    assert early.impact is None and early.arc == 0 and 'after 0 bounce(s), not 1' in early.reason
    assert on_arc.arc == 1 and np.array_equal(on_arc.impact, after) and on_arc.reason == ''
    assert missed == shots[2]
    assert _on_the_arc(shots[:1], 0, ball.radius + 0.1)[0] == replace(shots[0], arc=0)
