"""
Test kick_planner + kicker_sim closed over real DDS.

The paper's 12 targets hit within 2 cm, one duty-cycle command each; two robots in two
namespaces keep to themselves. The second robot's nodes spin on the SingleThreadedExecutor
(parameter ``executor``), the first's on the default EventsExecutor: both shoot.
"""
import numpy as np
import pytest
from ros_harness import (
    closed_loop, counts, FAST_PLANNER, FAST_SIM, LOAD_TOLERANT, robots_running, shoot, status_of,
)
from turtle_kick.nodes import topics

ROBOTS = ('/robot1', '/robot2')
EXECUTORS = {'/robot1': 'events', '/robot2': 'single'}
RECORDED = (topics.STATUS, topics.DUTY_CYCLE_CMD, topics.IMPACT, topics.BALL_VELOCITY,
            topics.LEVER_ANGLE_CMD)


@pytest.fixture(scope='module')
def robots():
    """Two robots, each a kick_planner and a kicker_sim, in /robot1 and /robot2."""
    with robots_running('closed_loop_test', {
            namespace: ({**FAST_PLANNER, **LOAD_TOLERANT, 'executor': EXECUTORS[namespace]},
                        {**FAST_SIM, 'executor': EXECUTORS[namespace]})
            for namespace in ROBOTS}, RECORDED) as ros:
        yield ros


def test_paper_targets_are_hit_within_2_cm_with_one_fire_each(robots):
    ros = robots
    closed_loop(ros, ROBOTS[0], 0.02)


def test_two_robots_do_not_see_each_others_shots(robots):
    ros = robots
    counts = {ns: {t: ros.count(ns, t) for t in RECORDED} for ns in ROBOTS}
    first = shoot(ros, ROBOTS[0], (4.0, 0.5, 1.0))
    second = shoot(ros, ROBOTS[1], (5.0, -0.5, 0.8))
    assert np.linalg.norm(first - (4.0, 0.5, 1.0)) < 0.02, first
    assert np.linalg.norm(second - (5.0, -0.5, 0.8)) < 0.02, second
    for namespace in ROBOTS:
        for name in (topics.DUTY_CYCLE_CMD, topics.IMPACT, topics.BALL_VELOCITY,
                     topics.LEVER_ANGLE_CMD):
            assert ros.count(namespace, name) - counts[namespace][name] == 1, (namespace, name)


def test_every_publisher_subscriber_pair_is_qos_compatible(robots):
    ros = robots
    for namespace in ROBOTS:
        assert ros.incompatible_endpoints(namespace) == []
        for name in (topics.LEVER_ANGLE, topics.LEFT_POTENTIOMETER, topics.TARGET,
                     topics.DUTY_CYCLE_CMD, topics.LEVER_ANGLE_CMD, topics.AIM_YAW):
            nodes = {info.node_name for info in ros.node.get_subscriptions_info_by_topic(
                f'{namespace}/{name}')}
            assert nodes & {'kick_planner', 'kicker_sim'}, (namespace, name)


def test_a_target_refused_while_the_capacitor_recharges_is_shot_once_it_is_charged():
    """
    The harness's pacing: a recharge slower than the cooldown refuses the next target at once.

    kicker_sim recharging with a 2 s time constant (400 V -> 340 V takes 3.8 s) and a planner
    cooling down for 0.5 s: the second target is refused as ``capacitor_charging`` (the
    planner's right answer), and :func:`~ros_harness.shoot` sends it again once a charged
    reading has come: both shots land within 2 cm, with one duty-cycle command each.
    """
    namespace = '/slow_recharge'
    targets = ((4.5, 0.0, 1.008), (5.5, 0.0, 0.551))
    planner, sim = {**FAST_PLANNER, **LOAD_TOLERANT}, {**FAST_SIM, 'recharge_time_constant': 2.0}
    with robots_running('slow_recharge_test', {namespace: (planner, sim)}, RECORDED) as ros:
        duty_before, statuses = counts(ros, namespace)
        hits = [shoot(ros, namespace, xyz) for xyz in targets]
        refusals = [status_of(m)['status'] for m in ros.received(namespace, topics.STATUS)
                    [statuses:] if status_of(m)['phase'] == 'rejected']
        fires = ros.count(namespace, topics.DUTY_CYCLE_CMD) - duty_before
    assert 'capacitor_charging' in refusals
    for hit, xyz in zip(hits, targets):
        assert isinstance(hit, np.ndarray), hit
        assert np.linalg.norm(hit - xyz) < 0.02
    assert fires == 2
