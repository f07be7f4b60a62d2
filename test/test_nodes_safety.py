"""
Check kick_planner as a real robot needs it.

No fire on stale data in any mode, none from a second planner or beside a second kicker
driver, none while no kicker listens to the commands, old targets refused, long
frame ids cut, a pending shot reported at a stop, unknown parameters named at start, and
/diagnostics that shows a dead sensor before any target arrives.
"""
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped
import pytest
from rclpy.node import Node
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
    TIMEOUT,
    VALID_TARGET,
    WARN,
)
from std_msgs.msg import Header
from turtle_kick.nodes import diagnostics, messages, topics
import yaml

SAFE, TWICE, STOPPING, DEAD, DRIVERS = '/safe', '/twice', '/stopping', '/dead', '/drivers'
DEAF = '/deaf'
SENSORS = (topics.LEFT_POTENTIOMETER, topics.RIGHT_POTENTIOMETER, topics.LEVER_ANGLE,
           topics.CAPACITOR_VOLTAGE)
HEALTHY = {'potentiometers': BALL, 'voltage': 400.0, 'lever_offset': 0.0, 'lever_jitter': 0.0}


@pytest.fixture(scope='module')
def ros():
    node = RosTestNode('safety_test')
    yield node
    node.close()


@pytest.fixture(scope='module')
def paper_planner(ros):
    """Start a planner with the paper's setting compensate:=false, on stand-in hardware."""
    process = start('kick_planner', SAFE, **FAST_PLANNER, compensate=False)
    try:
        process.wait_ready()
        hardware = FakeHardware(ros, SAFE, BALL)
        ros.record(SAFE, topics.STATUS, topics.DUTY_CYCLE_CMD)
        ros.handshake(SAFE, sensors=True)
        ros.wait_for_publishers(SAFE, topics.DUTY_CYCLE_CMD)
        yield hardware, process
    finally:
        assert process.stop() == 0


def heal(hardware):
    for name, value in HEALTHY.items():
        setattr(hardware, name, value)
    hardware.wait_ticks()


@pytest.mark.parametrize('change, code', [({'potentiometers': None}, 'stale_sensors'),
                                          ({'potentiometers': NO_BALL}, 'no_ball')],
                         ids=['potentiometers stop', 'no ball'])
def test_without_compensation_a_fire_still_needs_fresh_sensors_and_a_ball(
        ros, paper_planner, change, code):
    hardware, _ = paper_planner
    duty, statuses = counts(ros, SAFE)
    hardware.lever_offset = 0.3                 # the lever arrives late
    try:
        ros.publish(SAFE, topics.TARGET, target(VALID_TARGET))
        ros.wait_for(SAFE, topics.STATUS, phase_is('aiming'), statuses)
        for name, value in change.items():
            setattr(hardware, name, value)
        time.sleep(0.5)     # set-up: the readings go stale (0.2 s) while the lever is away
        hardware.lever_offset = 0.0
        decision = decision_after(ros, SAFE, statuses)
        assert status_of(decision)['phase'] == 'aborted', decision.message
        assert status_of(decision)['status'] == code
        assert ros.count(SAFE, topics.DUTY_CYCLE_CMD) == duty
    finally:
        heal(hardware)
    fires_once(ros, SAFE)


def test_a_kicker_that_dies_mid_shot_is_stale_sensors_naming_the_lever(ros, paper_planner):
    hardware, _ = paper_planner
    duty, statuses = counts(ros, SAFE)
    hardware.lever_offset = 0.3
    try:
        ros.publish(SAFE, topics.TARGET, target(VALID_TARGET))
        ros.wait_for(SAFE, topics.STATUS, phase_is('aiming'), statuses)
        hardware.lever_offset = None            # the lever sensor goes silent
        decision = decision_after(ros, SAFE, statuses)
        assert status_of(decision)['status'] == 'stale_sensors'
        assert 'lever angle reading' in decision.message and 's old' in decision.message
        assert ros.count(SAFE, topics.DUTY_CYCLE_CMD) == duty
    finally:
        heal(hardware)


def stamped_target(ros, seconds_ago: float) -> PointStamped:
    stamp = messages.stamp_after(ros.node.get_clock().now().to_msg(), -seconds_ago)
    return messages.point_stamped(VALID_TARGET, Header(frame_id='base_link', stamp=stamp))


def test_targets_stamped_too_long_ago_or_in_the_future_are_refused(ros, paper_planner):
    rejects(ros, SAFE, stamped_target(ros, 5.0), 'stale_target', 'stamped 5.', ERROR)
    rejects(ros, SAFE, stamped_target(ros, -5.0), 'stale_target', 'in the future', ERROR)
    statuses = ros.count(SAFE, topics.STATUS)
    ros.publish(SAFE, topics.TARGET, stamped_target(ros, 0.0))
    assert status_of(decision_after(ros, SAFE, statuses))['phase'] == 'fired'
    ros.wait_for(SAFE, topics.STATUS, phase_is('ready'), statuses)


def test_a_10_kb_frame_id_is_cut_in_the_status_and_the_log(ros, paper_planner):
    _, process = paper_planner
    frame = 'x' * 10_000
    decision = rejects(ros, SAFE, target(VALID_TARGET, frame), 'invalid_target',
                       '(10000 characters)', ERROR)
    assert len(decision.message) < 300
    assert max(len(line) for line in process.log().splitlines()) < 1000


def diagnostics_of(ros, node_name: str, predicate, timeout=TIMEOUT) -> dict:
    """Return the parts of the first /diagnostics array of ``node_name`` that satisfy it."""
    found, condition = [], threading.Condition()

    def on_array(array):
        parts = {s.name.split(': ', 1)[1]: s for s in array.status
                 if s.name.startswith(node_name + ': ')}
        if parts and predicate(parts):
            with condition:
                found.append(parts)
                condition.notify_all()
    subscription = ros.node.create_subscription(DiagnosticArray, diagnostics.TOPIC, on_array,
                                                diagnostics.QOS)
    try:
        with condition:
            assert condition.wait_for(lambda: found, timeout), f'no diagnostics of {node_name}'
        return found[0]
    finally:
        ros.node.destroy_subscription(subscription)


def test_diagnostics_report_a_dead_sensor_before_any_target(ros):
    process = start('kick_planner', DEAD)
    hardware = None
    try:
        process.wait_ready()
        hardware = FakeHardware(ros, DEAD, BALL)
        hardware.lever_offset = None                      # the lever sensor is dead
        parts = diagnostics_of(ros, f'{DEAD}/kick_planner', lambda parts: parts['sensors']
                               .values and status_of(parts['sensors'])['left potentiometer rate']
                               != '0.0 Hz')
        readiness, sensors = parts['readiness'], status_of(parts['sensors'])
        assert readiness.level == DiagnosticStatus.WARN
        assert 'no lever angle reading received yet' in readiness.message
        assert parts['sensors'].level == DiagnosticStatus.WARN
        assert 'lever angle' in parts['sensors'].message
        assert sensors['lever angle age'] == 'never received'
        assert sensors['lever angle rate'] == '0.0 Hz'
        assert float(sensors['left potentiometer age'].split()[0]) < 0.2
        assert status_of(parts['static map'])['fingerprint'] == parts['static map'].message
        assert 'vx rms' in status_of(parts['static map'])
        assert status_of(parts['shots'])['fired'] == '0'
        assert parts['learned correction'].message.startswith('0 shots learned')
        assert 'estimates' in status_of(parts['learned correction'])
    finally:
        if hardware is not None:
            hardware.close()
        assert process.stop() == 0


def test_kicker_sim_publishes_its_diagnostics(ros):
    process = start('kicker_sim', DEAD)
    try:
        process.wait_ready()
        parts = diagnostics_of(ros, f'{DEAD}/kicker_sim', lambda parts: True)
        assert parts['readiness'].level == DiagnosticStatus.OK
        assert set(parts) >= {'readiness', 'sensors', 'robot', 'shots'}
        assert 'lever angle rate' in status_of(parts['sensors'])
        assert status_of(parts['shots'])['fired'] == '0'
    finally:
        assert process.stop() == 0


def test_two_planners_in_one_namespace_refuse_to_fire_and_name_each_other(ros):
    processes = [start('kick_planner', TWICE, **FAST_PLANNER) for _ in range(2)]
    hardware = None
    try:
        for process in processes:
            process.wait_ready()
        hardware = FakeHardware(ros, TWICE, BALL)
        ros.record(TWICE, topics.STATUS, topics.DUTY_CYCLE_CMD)
        ros.handshake(TWICE, planners=2)      # both have matched this node's target publisher
        for process in processes:       # at start: an ERROR line naming the other node
            ros.wait_until(lambda: f'2 publishers on {TWICE}/kicker/duty_cycle_cmd: '
                           f'{TWICE}/kick_planner, {TWICE}/kick_planner' in process.log(),
                           'the duplicate error')
        statuses = ros.count(TWICE, topics.STATUS)
        ros.publish(TWICE, topics.TARGET, target(VALID_TARGET))
        decisions = ros.wait_for(TWICE, topics.STATUS, phase_is('rejected', 'aborted', 'fired'),
                                 statuses, count=2)
        assert [status_of(m)['status'] for m in decisions] == ['duplicate_planner'] * 2
        assert all(m.level == ERROR and f'{TWICE}/kick_planner' in m.message for m in decisions)
        hardware.wait_ticks(100)              # time for a fire that must not come
        assert ros.count(TWICE, topics.DUTY_CYCLE_CMD) == 0
    finally:
        if hardware is not None:
            hardware.close()
        codes = stop_all(processes)
    assert set(codes.values()) == {0}, codes


def test_a_stop_with_a_shot_pending_says_so_and_unknown_parameters_are_named(ros, tmp_path):
    custom = tmp_path / 'typos.yaml'
    custom.write_text(yaml.safe_dump({
        '/**/kick_planner': {'ros__parameters': {'max_sensor_agee': 0.5}},
        '/**/kick_planer': {'ros__parameters': {'cooldown': 1.0}}}))
    process = start('kick_planner', STOPPING, custom)
    hardware = None
    try:
        process.wait_ready()
        unknown = 'unknown parameter(s) for kick_planner, ignored: max_sensor_agee'
        # Both warnings, in whichever order the node writes them.
        ros.wait_until(lambda: 'kick_planer' in process.log() and unknown in process.log(),
                       'the start-up warnings')
        log = process.log()
        assert unknown in log
        assert "node selector '/**/kick_planer' matches no node" in log
        hardware = FakeHardware(ros, STOPPING, BALL)
        hardware.lever_offset = 0.3                      # the shot stays pending
        ros.record(STOPPING, topics.STATUS)
        ros.handshake(STOPPING, sensors=True)
        statuses = ros.count(STOPPING, topics.STATUS)
        ros.publish(STOPPING, topics.TARGET, target(VALID_TARGET))
        ros.wait_for(STOPPING, topics.STATUS, phase_is('aiming'), statuses)
        assert process.stop() == 0
        aborted = ros.wait_for(STOPPING, topics.STATUS, phase_is('aborted'), statuses)[0]
        assert status_of(aborted)['status'] == 'shutdown' and 'stopping' in aborted.message
        assert 'the node is stopping; the pending shot is cancelled' in process.log()
    finally:
        if hardware is not None:
            hardware.close()
        process.stop()


def test_a_second_kicker_driver_blocks_firing_naming_the_topic_until_it_goes(ros):
    process = start('kick_planner', DRIVERS, **FAST_PLANNER)
    hardware = None
    try:
        process.wait_ready()
        hardware = FakeHardware(ros, DRIVERS, BALL)
        ros.record(DRIVERS, topics.STATUS, topics.DUTY_CYCLE_CMD)
        ros.handshake(DRIVERS, sensors=True)
        for i, sensor in enumerate(SENSORS):
            topic = f'{DRIVERS}/{sensor}'
            statuses = ros.count(DRIVERS, topics.STATUS)
            second = Node('second_driver', context=ros.context)   # e.g. a second kicker_sim
            try:
                topics.publisher(second, sensor, DRIVERS)
                ros.wait_for(DRIVERS, topics.STATUS, phase_is('blocked'), statuses)
                reason = f'2 publishers on {topic}: /safety_test, /second_driver'
                decision = rejects(ros, DRIVERS, target(VALID_TARGET), 'duplicate_sensor',
                                   reason, ERROR)
                assert 'refusing to fire' in decision.message
                if i == 0:
                    parts = diagnostics_of(ros, f'{DRIVERS}/kick_planner', lambda parts:
                                           parts['readiness'].level == ERROR)
                    assert reason in parts['readiness'].message
            finally:
                second.destroy_node()
            ros.wait_for(DRIVERS, topics.STATUS, phase_is('ready'), statuses)
            fires_once(ros, DRIVERS)
        assert f'one publisher on {DRIVERS}/{SENSORS[-1]} again' in process.log()
    finally:
        if hardware is not None:
            hardware.close()
        assert process.stop() == 0


def test_no_target_is_taken_until_a_kicker_listens_to_the_fire(ros):
    """Sensors flow but nobody subscribes to kicker/duty_cycle_cmd: no_kicker, WARN, no lever."""
    process = start('kick_planner', DEAF, **FAST_PLANNER)
    hardware = None
    try:
        process.wait_ready()
        hardware = FakeHardware(ros, DEAF, BALL, hears_fire=False)
        lever_commands = []
        topics.subscription(ros.node, topics.LEVER_ANGLE_CMD, lever_commands.append, DEAF)
        ros.handshake(DEAF)
        hardware.wait_ticks()
        statuses = ros.count(DEAF, topics.STATUS)
        ros.publish(DEAF, topics.TARGET, target(VALID_TARGET))
        decision = decision_after(ros, DEAF, statuses)
        assert status_of(decision)['status'] == 'no_kicker', decision.message
        assert decision.level == WARN
        assert 'no kicker subscribed to kicker/duty_cycle_cmd' in decision.message
        hardware.wait_ticks()
        assert lever_commands == []
        ros.record(DEAF, topics.DUTY_CYCLE_CMD)          # a kicker driver comes up
        ros.handshake(DEAF, sensors=True)                # its subscription has matched
        fires_once(ros, DEAF)
        assert len(lever_commands) == 1
        # The kicker driver goes: its going (a matched event) ends the planner's knowledge that
        # a kicker listens. A target the planner takes before that event arrives is aborted at
        # its fire, whose check asks the graph afresh; one after it is rejected at once.
        ros.node.destroy_subscription(ros.recorders.pop(f'{DEAF}/{topics.DUTY_CYCLE_CMD}'))
        for _ in range(20):
            statuses = ros.count(DEAF, topics.STATUS)
            ros.publish(DEAF, topics.TARGET, target(VALID_TARGET))
            decision = decision_after(ros, DEAF, statuses)
            assert status_of(decision)['status'] == 'no_kicker', decision.message
            if status_of(decision)['phase'] == 'rejected':
                break
        assert status_of(decision)['phase'] == 'rejected', decision.message
    finally:
        if hardware is not None:
            hardware.close()
        assert process.stop() == 0
