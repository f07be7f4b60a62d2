"""
Real air over DDS (doc/air.md): kicker_sim's world is a ball in real air on FIFA turf (ball.yaml).

A planner that flies the air model hits the paper's 12 targets within 2 cm (accuracy against
that world, which here is also the planner's model: consistency of the air path end to end);
one that flies the paper's model (no air, concrete) misses the far ones by decimetres.
"""
import numpy as np
import pytest
from ros_harness import closed_loop, FAST_PLANNER, FAST_SIM, robots_running, shoot
from turtle_kick.nodes import topics

WORLD = {**FAST_SIM, 'ball_file': 'ball.yaml'}
#: A plan with air takes ~0.1 s (several times that on a loaded machine) and blocks the node
#: meanwhile: sensor readings and the lever's settling get the time that takes.
SLOW_PLANS = {'max_sensor_age': 2.0, 'settle_timeout': 5.0}
PLANNERS = {'/air_model': {**FAST_PLANNER, **SLOW_PLANS, 'ball_file': 'ball.yaml'},
            '/paper_model': {**FAST_PLANNER, **SLOW_PLANS, 'ball_file': 'ball_paper.yaml'}}


@pytest.fixture(scope='module')
def robots():
    """Start a kicker_sim in air on turf and a kick_planner per model, one namespace each."""
    with robots_running('air_closed_loop_test',
                        {namespace: (planner, WORLD) for namespace, planner in PLANNERS.items()},
                        (topics.STATUS, topics.DUTY_CYCLE_CMD, topics.IMPACT)) as ros:
        yield ros


def test_planner_with_the_air_model_hits_the_paper_targets_in_air_on_turf(robots):
    closed_loop(robots, '/air_model', 0.02)


def test_planner_with_the_papers_model_lands_low_and_short_in_air(robots):
    target = np.array((6.5, 0.0, 1.008))
    impact = shoot(robots, '/paper_model', tuple(target))
    assert isinstance(impact, np.ndarray), impact
    assert impact[2] < target[2] - 0.1, impact              # drag: ~30 cm low at 6.5 m
