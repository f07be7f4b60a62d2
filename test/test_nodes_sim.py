"""
Test kicker_sim on its own, driven by the test as a planner would drive it.

Covered: lever dynamics with a steady error, potentiometers, a capacitor that a kick empties,
the shot's outputs, an absurd aim yaw, the seed.
"""
import numpy as np
import pytest
from ros_harness import BALL, RosTestNode, start, stop_all, target
from turtle_kick.nodes import messages, topics

#: A slow recharge (2 s): the capacitor stays below a fifth of its charge for 0.45 s after a
#: kick, so that a kicker_sim held up for a while on a loaded machine still shows it empty.
SLOW = {'recharge_time_constant': 2.0}
SIMS = {'/sim_a': {'seed': 1, 'capacitor_spread': 0.05, 'lever_error': 0.02, **SLOW},
        '/sim_b': {'seed': 1, 'capacitor_spread': 0.05, **SLOW},
        '/sim_c': {'seed': 2, 'capacitor_spread': 0.05}}
RECORDED = (topics.CAPACITOR_VOLTAGE, topics.BALL_VELOCITY, topics.BALL_PATH, topics.IMPACT)


@pytest.fixture(scope='module')
def sims():
    ros = RosTestNode('sim_test')
    for namespace in SIMS:                       # recording from before the nodes start
        ros.record(namespace, *RECORDED)
    ros.record('/sim_a', topics.LEVER_ANGLE, topics.LEFT_POTENTIOMETER,
               topics.RIGHT_POTENTIOMETER)
    processes = {ns: start('kicker_sim', ns, **params) for ns, params in SIMS.items()}
    try:
        for namespace, process in processes.items():
            process.wait_ready()
            ros.wait_for(namespace, topics.CAPACITOR_VOLTAGE)
            commands = (topics.DUTY_CYCLE_CMD, topics.LEVER_ANGLE_CMD, topics.TARGET,
                        topics.AIM_YAW)
            for name in commands:
                ros.wait_for_subscribers(namespace, name)
            process.wait_commanded(commands=commands)     # and it has matched this node's
        yield ros, processes
    finally:
        ros.close()
        codes = stop_all(processes.values())
    assert set(codes.values()) == {0}, codes


def values(ros, namespace, name, start=0):
    return np.array([m.data for m in ros.received(namespace, name)[start:]])


def test_sensors_stream_and_the_lever_settles_first_order_at_command_plus_error(sims):
    ros, _ = sims
    assert values(ros, '/sim_a', topics.LEFT_POTENTIOMETER)[-1] == pytest.approx(BALL[0])
    assert values(ros, '/sim_a', topics.RIGHT_POTENTIOMETER)[-1] == pytest.approx(BALL[1])
    start = ros.count('/sim_a', topics.LEVER_ANGLE)
    ros.publish('/sim_a', topics.LEVER_ANGLE_CMD, messages.float64(0.3))
    ros.wait_for('/sim_a', topics.LEVER_ANGLE, lambda m: abs(m.data - 0.32) < 1e-5, start)
    path = values(ros, '/sim_a', topics.LEVER_ANGLE, start)
    assert np.all(np.diff(path) >= 0) and path[0] < 0.1 and abs(path[-1] - 0.32) < 1e-5


def test_a_fire_publishes_the_true_state_path_and_impact_and_empties_the_capacitor(sims):
    ros, _ = sims
    ros.publish('/sim_b', topics.TARGET, target((5.0, 0.0, 1.0)))
    ros.publish('/sim_b', topics.AIM_YAW, messages.float64(0.1))
    voltages = ros.count('/sim_b', topics.CAPACITOR_VOLTAGE)
    # Topics are not ordered against each other: give the target and yaw 20 voltage periods
    # to arrive before the fire.
    charged = ros.wait_for('/sim_b', topics.CAPACITOR_VOLTAGE, start=voltages, count=20)[-1].data
    voltages += 20
    ros.publish('/sim_b', topics.DUTY_CYCLE_CMD, messages.float64(0.8))
    velocity = ros.wait_for('/sim_b', topics.BALL_VELOCITY)[0].twist.linear
    impact = ros.wait_for('/sim_b', topics.IMPACT)[0]
    path = ros.wait_for('/sim_b', topics.BALL_PATH)[0]
    assert impact.header.frame_id == 'base_link' and impact.point.x == pytest.approx(5.0)
    assert np.arctan2(velocity.y, velocity.x) == pytest.approx(0.1, abs=0.02)   # turned by yaw
    assert path.poses[-1].pose.position.x > 5.0
    # Empty after the kick, then recharging towards a new level (drawn with the spread).
    drop = ros.wait_for('/sim_b', topics.CAPACITOR_VOLTAGE, lambda m: m.data < 0.2 * charged,
                        voltages)[0]
    ros.wait_for('/sim_b', topics.CAPACITOR_VOLTAGE, lambda m: m.data > 0.75 * charged,
                 ros.received('/sim_b', topics.CAPACITOR_VOLTAGE).index(drop))


def test_without_a_target_there_is_no_plate_and_no_impact(sims):
    ros, processes = sims
    ros.publish('/sim_c', topics.DUTY_CYCLE_CMD, messages.float64(0.5))
    ros.wait_for('/sim_c', topics.BALL_VELOCITY)
    ros.wait_until(lambda: 'no plate, no impact' in processes['/sim_c'].log(), 'the warning')
    assert ros.count('/sim_c', topics.IMPACT) == 0


def test_an_absurd_aim_yaw_is_refused_with_one_line(sims):
    ros, processes = sims
    ros.wait_for_subscribers('/sim_c', topics.AIM_YAW)
    ros.publish('/sim_c', topics.AIM_YAW, messages.float64(1e9))
    ros.wait_until(lambda: 'ignoring aim yaw 1e+09 rad (must be in [-pi, pi])'
                   in processes['/sim_c'].log(), 'the warning')


def test_the_seed_repeats_the_capacitor_spread(sims):
    ros, _ = sims
    first = {ns: values(ros, ns, topics.CAPACITOR_VOLTAGE)[0] for ns in SIMS}
    assert first['/sim_a'] == first['/sim_b'] != first['/sim_c']
    assert 300.0 < first['/sim_c'] < 500.0 and first['/sim_a'] != 400.0
