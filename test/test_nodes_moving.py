"""
Shooting on the move over DDS (doc/moving.md): kick_planner with odometry, a driving kicker_sim.

World = model (consistency): kicker_sim's world is the planner's model (the paper's ball, no
air, no errors), and its robot drives with the constant twist the planner predicts (after a
cmd_vel ramp of 10-40 ms); what is tested is the wiring (odom, frames, the second step at the
fire) and the DDS latency between the fire's decision and the kick. One node pair.

A turning robot's heading moves omega x that latency (1-20 ms under load) before the kick:
at 4.5 m, 3 cm allow 6.7 mrad, so the turning case turns at 0.2 rad/s (33 ms of latency). With
a stamped fire (``stamp_fire``: kicker_sim kicks at the stamped instant, 20 ms after the
decision) the latency drops out, and the robot turns at 2 rad/s.
"""
from contextlib import contextmanager
import math
import os
import signal

import numpy as np
import pytest
from ros_harness import (
    FAST_PLANNER, FAST_SIM, LOAD_TOLERANT, phase_is, RosTestNode, start, status_of, stop_all,
    wait_ready,
)
from std_msgs.msg import Header
from turtle_kick.model.robot.motion import to_world_frame
from turtle_kick.nodes import messages, topics

NS, STAMPED, HELD = '/moving', '/stamped', '/held'
RECORDED = (topics.STATUS, topics.DUTY_CYCLE_CMD, topics.IMPACT, topics.ODOM)
#: The odometry's age as loose as the sensors' (LOAD_TOLERANT): 0.5 s, not the default 0.1 s.
PLANNER = {**FAST_PLANNER, **LOAD_TOLERANT, 'use_odometry': True, 'max_odometry_age': 0.5}
SIM = {**FAST_SIM, 'drive': True, 'max_linear_acceleration': 100.0,
       'max_angular_acceleration': 200.0}
#: The target relative to the robot when it is published: the paper's middle plate.
AHEAD = (4.5, 0.0, 1.008)


@contextmanager
def moving_pair(namespace, recorded=RECORDED, **planner):
    """Run a kick_planner with use_odometry (and ``planner``) and a driving kicker_sim."""
    processes = {'planner': start('kick_planner', namespace, **PLANNER, **planner),
                 'sim': start('kicker_sim', namespace, **SIM)}
    ros = RosTestNode(f'{namespace[1:]}_test')
    try:
        wait_ready(processes.values(), ros)
        ros.record(namespace, *recorded)
        ros.handshake(namespace, sensors=True)
        ros.wait_for_subscribers(namespace, topics.CMD_VEL)
        ros.wait_for_publishers(namespace, topics.IMPACT)
        yield ros, processes
    finally:
        ros.close()
        codes = stop_all(processes.values())
    assert set(codes.values()) == {0}, codes


@pytest.fixture(scope='module')
def robot():
    """Start a kick_planner with use_odometry and a kicker_sim that drives, in /moving."""
    with moving_pair(NS) as pair:
        yield pair


def drive(ros, twist, ns=NS):
    """Command ``twist`` and return the first odometry that has reached it."""
    start = ros.count(ns, topics.ODOM)
    ros.publish(ns, topics.CMD_VEL, messages.twist(twist))
    return ros.wait_for(ns, topics.ODOM, lambda m: np.allclose(
        messages.odometry_values(m)[1], twist, atol=1e-9), start)[0]


def world_target(odometry, ahead=AHEAD):
    """Return the point ``ahead`` of the robot at ``odometry`` in odom."""
    pose, _ = messages.odometry_values(odometry)
    return tuple(to_world_frame(ahead, pose).tolist())


def shoot_world(ros, xyz, then=None, ns=NS):
    """Shoot at ``xyz`` in odom (``then()`` once aiming); return the miss [m] or the reason."""
    impacts, statuses = ros.count(ns, topics.IMPACT), ros.count(ns, topics.STATUS)
    ros.publish(ns, topics.TARGET, messages.point_stamped(xyz, Header(frame_id='odom')))
    aiming = ros.wait_for(ns, topics.STATUS, phase_is('aiming', 'rejected'), statuses)[0]
    assert status_of(aiming)['phase'] == 'aiming', aiming.message
    if then is not None:
        then()
    fired = ros.wait_for(ns, topics.STATUS, phase_is('fired', 'aborted'), statuses)[0]
    assert status_of(fired)['phase'] == 'fired', fired.message
    impact = ros.wait_for(ns, topics.IMPACT, start=impacts)[0]
    ros.wait_for(ns, topics.STATUS, phase_is('ready'), statuses)
    assert impact.header.frame_id == 'odom'
    return float(np.linalg.norm(np.array(messages.point_xyz(impact.point)) - xyz))


@pytest.fixture(scope='module')
def stamped_robot():
    """
    Start the same pair in /stamped, the planner stamping its fire 50 ms ahead (stamp_fire).

    The test checks that the kick comes at the stamped instant: 20 ms (the demo's) was once too
    short for the duty-cycle command on this loaded 2-core machine (kicker_sim then kicks on its
    arrival, and says so).
    """
    with moving_pair(STAMPED, RECORDED + (topics.FIRE_TIME, topics.BALL_VELOCITY),
                     stamp_fire=True, fire_latency=0.05) as (ros, _):
        yield ros


@pytest.mark.parametrize('twist', [(0.0, 0.0, 2.0), (2.0, 0.0, -2.0)], ids=['turning', 'arc'])
def test_a_stamped_fire_hits_from_a_robot_turning_at_2_rad_s_within_3_cm(stamped_robot, twist):
    """The kick at the stamped instant: the DDS latency no longer turns the robot off its aim."""
    ros = stamped_robot
    fires = ros.count(STAMPED, topics.FIRE_TIME)
    target = world_target(drive(ros, twist, STAMPED))
    miss = shoot_world(ros, target, ns=STAMPED)
    drive(ros, (0.0, 0.0, 0.0), STAMPED)
    print(f'stamped, twist {twist}: miss {1000 * miss:.1f} mm')
    fire_time = ros.received(STAMPED, topics.FIRE_TIME)[fires:][0]
    kicked = ros.received(STAMPED, topics.BALL_VELOCITY)[-1].header.stamp
    assert (kicked.sec, kicked.nanosec) == (fire_time.sec, fire_time.nanosec)
    assert miss < 0.03


@pytest.mark.parametrize('twist', [(2.0, 0.0, 0.0), (1.0, -1.0, 0.0), (1.0, 0.0, 0.2)],
                         ids=['forward', 'diagonal', 'turning'])
def test_a_world_target_is_hit_from_a_moving_robot_within_3_cm(robot, twist):
    ros, _ = robot
    target = world_target(drive(ros, twist))
    miss = shoot_world(ros, target)
    drive(ros, (0.0, 0.0, 0.0))
    print(f'twist {twist}: miss {1000 * miss:.1f} mm')
    assert miss < 0.03


def test_a_robot_that_stops_while_aiming_hits_as_a_standing_one(robot):
    ros, _ = robot
    target = world_target(drive(ros, (2.0, 0.0, 0.0)))
    miss = shoot_world(ros, target, then=lambda: ros.publish(
        NS, topics.CMD_VEL, messages.twist((0.0, 0.0, 0.0))))
    last = ros.received(NS, topics.ODOM)[-1]
    assert messages.odometry_values(last)[1] == (0.0, 0.0, 0.0)
    assert miss < 0.03, miss
    assert shoot_world(ros, world_target(last)) < 0.02     # standing: the 2 cm of closed loop


def test_stale_odometry_is_refused_naming_it(robot):
    ros, processes = robot
    drive(ros, (0.0, 0.0, 0.0))
    sim = processes['sim'].pid
    os.kill(sim, signal.SIGSTOP)                 # no odometry (nor sensors) from now on
    try:
        def rejected_for_odometry():
            start = ros.count(NS, topics.STATUS)
            ros.publish(NS, topics.TARGET, messages.point_stamped(
                AHEAD, Header(frame_id='base_link')))
            answer = ros.wait_for(NS, topics.STATUS, phase_is('rejected', 'aiming'), start)[0]
            return status_of(answer)['phase'] == 'rejected' and 'odometry' in answer.message
        ros.wait_until(rejected_for_odometry, 'a rejection naming the odometry')
    finally:
        os.kill(sim, signal.SIGCONT)
    answer = ros.received(NS, topics.STATUS)[-1]
    assert status_of(answer)['status'] == 'stale_sensors'
    assert math.isfinite(float(answer.message.split('odometry reading ')[1].split(' s')[0]))


def test_kicker_sim_holds_the_fire_until_its_time_and_not_for_a_time_past(tmp_path):
    """
    A fire time 0.5 s ahead: the kick is stamped with it; one 1 s past: at once, warned.

    Held up to 1 s: a kicker_sim held up for a while (0.3 s once in CI) still holds the
    command for the fire time rather than finding it past.
    """
    sim = start('kicker_sim', HELD, **FAST_SIM, max_fire_hold=1.0)
    ros = RosTestNode('held_test')
    try:
        sim.wait_ready()
        ros.record(HELD, topics.BALL_VELOCITY)
        for name in (topics.FIRE_TIME, topics.DUTY_CYCLE_CMD):
            ros.wait_for_subscribers(HELD, name)
        sim.wait_commanded(commands=(topics.FIRE_TIME, topics.DUTY_CYCLE_CMD))
        heard = len(sim.log())
        for ahead in (0.5, -1.0):
            kicks = ros.count(HELD, topics.BALL_VELOCITY)
            at = messages.stamp_after(ros.node.get_clock().now().to_msg(), ahead)
            ros.publish(HELD, topics.FIRE_TIME, at)
            ros.publish(HELD, topics.DUTY_CYCLE_CMD, messages.float64(0.5))
            kicked = ros.wait_for(HELD, topics.BALL_VELOCITY, start=kicks)[0].header.stamp
            late = (kicked.sec - at.sec) + 1e-9 * (kicked.nanosec - at.nanosec)
            if ahead > 0:
                assert late == 0.0
            else:
                assert late > 0.9
                sim.wait_log('kicking now', heard)
    finally:
        ros.close()
        assert sim.stop() == 0
