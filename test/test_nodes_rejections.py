"""
Check that kick_planner refuses what it cannot shoot.

A refusal is a status with the reason and no duty-cycle command, and the node still fires at
the next valid target. The test node stands in for the hardware.
"""
import math
import time

import pytest
from ros_harness import (
    BALL,
    counts,
    decision_after,
    ERROR,
    FakeHardware,
    FAST_PLANNER,
    fires_once,
    NO_BALL,
    phase_is,
    rejects,
    RosTestNode,
    start,
    status_of,
    stop_all,
    target,
    WARN,
)
from ros_harness import VALID_TARGET as VALID
from turtle_kick.nodes import topics

NAMESPACE, BLIND = '/reject', '/blind'
PLANNER = {**FAST_PLANNER, 'settle_timeout': 0.5}


@pytest.fixture(scope='module')
def rig():
    """Start a planner on stand-in hardware in /reject, and one without any sensors in /blind."""
    processes = [start('kick_planner', namespace, **PLANNER) for namespace in (NAMESPACE, BLIND)]
    ros = RosTestNode('rejections_test')
    try:
        for process in processes:
            process.wait_ready()
        hardware = FakeHardware(ros, NAMESPACE, BALL)
        for namespace in (NAMESPACE, BLIND):
            ros.record(namespace, topics.STATUS, topics.DUTY_CYCLE_CMD, topics.LEVER_ANGLE_CMD)
            ros.handshake(namespace, sensors=namespace == NAMESPACE)
            ros.wait_for_publishers(namespace, topics.DUTY_CYCLE_CMD)
        yield ros, hardware, processes
    finally:
        ros.close()
        codes = stop_all(processes)
    assert set(codes.values()) == {0}, codes


CASES = {
    # name: (hardware change, target, frame, code, reason in the message, level)
    'nan': (None, (math.nan, 0.0, 1.0), 'base_link', 'invalid_target', 'finite', ERROR),
    'inf': (None, (4.0, -math.inf, 1.0), 'base_link', 'invalid_target', 'finite', ERROR),
    'wrong frame': (None, VALID, 'map', 'invalid_target', "frame 'map'", ERROR),
    'behind': (None, (-3.0, 0.0, 1.0), 'base_link', 'out_of_reach', 'behind', ERROR),
    'too far': (None, (40.0, 0.0, 1.0), 'base_link', 'out_of_reach', 'too far', ERROR),
    'too high, empty frame': (None, (4.0, 0.0, 9.0), '', 'out_of_reach', 'too high', ERROR),
    'below the floor': (None, (4.0, 0.0, -1.0), 'base_link', 'out_of_reach', 'below the floor',
                        ERROR),
    'stale potentiometers': ({'potentiometers': None}, VALID, 'base_link', 'stale_sensors',
                             'older than 0.2 s', WARN),
    'stale capacitor voltage': ({'voltage': None}, VALID, 'base_link', 'stale_sensors',
                                'capacitor voltage reading', WARN),
    'no ball': ({'potentiometers': NO_BALL}, VALID, 'base_link', 'no_ball', 'no ball', WARN),
    'capacitor recharging': ({'voltage': 150.0}, VALID, 'base_link', 'capacitor_charging',
                             'capacitor voltage 150.0 V', WARN),
    'capacitor over the map': ({'voltage': 900.0}, VALID, 'base_link', 'out_of_reach',
                               'capacitor voltage 900.0 V', ERROR),
    'lever stuck': ({'lever_offset': 0.3}, VALID, 'base_link', 'lever_not_settled',
                    'did not settle', ERROR),
    'lever shaking': ({'lever_jitter': 0.01}, VALID, 'base_link', 'lever_not_settled',
                      'did not settle', ERROR),
    'lever silent': ({'lever_offset': None}, VALID, 'base_link', 'stale_sensors',
                     'lever angle reading', ERROR),
}
HEALTHY = {'potentiometers': BALL, 'voltage': 400.0, 'lever_offset': 0.0, 'lever_jitter': 0.0}


@pytest.mark.parametrize('case', CASES, ids=list(CASES))
def test_rejection_has_a_reason_fires_nothing_and_the_node_lives_on(rig, case):
    ros, hardware, processes = rig
    change, xyz, frame, code, reason, level = CASES[case]
    try:
        if change:
            for name, value in change.items():
                setattr(hardware, name, value)
            time.sleep(0.3)  # set-up, not the check: a stopped sensor goes stale (max age 0.2 s)
        rejects(ros, NAMESPACE, target(xyz, frame), code, reason, level)
    finally:
        for name, value in HEALTHY.items():
            setattr(hardware, name, value)
        hardware.wait_ticks()
    assert all(process.alive for process in processes)
    fires_once(ros, NAMESPACE)


def test_sensors_never_received_then_the_planner_fires_once_they_come(rig):
    ros, _, _ = rig
    rejects(ros, BLIND, target(VALID), 'stale_sensors', 'no potentiometer reading received', WARN)
    late = FakeHardware(ros, BLIND, BALL)
    try:
        ros.handshake(BLIND, sensors=True)
        fires_once(ros, BLIND)
    finally:
        late.close()


def test_targets_during_the_cooldown_are_rejected(rig):
    ros, _, _ = rig
    duty, statuses = counts(ros, NAMESPACE)
    ros.publish(NAMESPACE, topics.TARGET, target(VALID))
    assert status_of(decision_after(ros, NAMESPACE, statuses))['phase'] == 'fired'
    decision = rejects(ros, NAMESPACE, target(VALID), 'cooldown', 'cooling down', WARN)
    assert status_of(decision)['phase'] == 'rejected'
    ros.wait_for(NAMESPACE, topics.STATUS, phase_is('ready'), statuses)
    assert ros.count(NAMESPACE, topics.DUTY_CYCLE_CMD) == duty + 1
    fires_once(ros, NAMESPACE)


def test_a_new_target_replaces_the_pending_one_and_a_rejected_one_cancels_it(rig):
    ros, hardware, _ = rig
    duty, statuses = counts(ros, NAMESPACE)
    hardware.lever_offset = 0.3                       # the lever cannot arrive: the shot waits
    try:
        ros.publish(NAMESPACE, topics.TARGET, target((3.5, 0.0, 0.551)))
        ros.publish(NAMESPACE, topics.TARGET, target((6.5, 0.0, 1.51)))
        aiming = ros.wait_for(NAMESPACE, topics.STATUS, phase_is('aiming'), statuses, count=2)
        assert 'replaces the pending shot' in aiming[1].message
    finally:
        hardware.lever_offset = 0.0
    decision = decision_after(ros, NAMESPACE, statuses)
    assert status_of(decision)['phase'] == 'fired'
    assert status_of(decision)['target'] == '6.5, 0, 1.51'
    ros.wait_for(NAMESPACE, topics.STATUS, phase_is('ready'), statuses)
    assert ros.count(NAMESPACE, topics.DUTY_CYCLE_CMD) == duty + 1

    statuses = ros.count(NAMESPACE, topics.STATUS)
    hardware.lever_offset = 0.3
    try:
        ros.publish(NAMESPACE, topics.TARGET, target(VALID))
        ros.wait_for(NAMESPACE, topics.STATUS, phase_is('aiming'), statuses)
        cancelled = rejects(ros, NAMESPACE, target((math.nan, 0.0, 1.0)), 'invalid_target',
                            'the pending shot is cancelled', ERROR)
        assert status_of(cancelled)['phase'] == 'rejected'
    finally:
        hardware.lever_offset = 0.0
    fires_once(ros, NAMESPACE)
    assert ros.count(NAMESPACE, topics.DUTY_CYCLE_CMD) == duty + 2
