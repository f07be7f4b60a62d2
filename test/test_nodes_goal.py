"""
Test kick_planner's shots at a goal over real DDS: kick/goal, kick/keeper, kick/obstacles.

One kick_planner, stand-in hardware on the test node (the lever follows its command at once) and
a keeper the test node publishes at 50 Hz. Consistency, not accuracy: the shot chooser, the
planner and the paper's world without air (FAST_PLANNER) are one model; the test is the wiring:
one fire per goal request at a point away from the keeper, the chance in the status, and no
fire on a stale or NaN keeper or a goal behind the robot.
"""
import math
import time

from geometry_msgs.msg import PointStamped, PoseStamped
import pytest
from ros_harness import (BALL, decision_after, ERROR, FakeHardware, FAST_PLANNER, phase_is,
                         RosTestNode, start, status_of, stop_all, TIMEOUT, WARN)
from std_msgs.msg import Header
from turtle_kick.nodes import topics

NS = '/goal'
GOAL = (5.3, 0.0)          # the mouth's centre, the goal facing the robot (yaw pi)
KEEPER = (5.0, 0.4)        # on its line, off centre to the robot's left


def goal_request(x, y, yaw=math.pi) -> PoseStamped:
    message = PoseStamped(header=Header(frame_id='base_link'))
    message.pose.position.x, message.pose.position.y = float(x), float(y)
    message.pose.orientation.z, message.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return message


def wait_until_the_planner_sees_the_keeper(ros, namespace):
    """
    Send goal requests behind the robot (refused, never fired) until the markers show a keeper.

    The test node receiving the keeper does not mean the planner does: DDS discovers each pair
    of endpoints on its own. The goal markers of a refused request show the keeper it holds.
    """
    deadline = time.monotonic() + TIMEOUT
    while True:
        start = ros.count(namespace, topics.GOAL_MARKERS)
        ros.publish(namespace, topics.GOAL, goal_request(-5.0, 0.0, 0.0))
        shown = ros.wait_for(namespace, topics.GOAL_MARKERS, start=start)[0]
        if 'keeper_reach' in {m.ns for m in shown.markers}:
            return
        assert time.monotonic() < deadline, 'the planner never saw the keeper'
        time.sleep(0.1)


class Keeper:
    """Publish the keeper at 50 Hz while ``position`` is not None."""

    def __init__(self, ros):
        self.ros, self.position, self.sent = ros, KEEPER, 0
        self.timer = ros.node.create_timer(0.02, self._publish)

    def _publish(self):
        if self.position is None:
            return
        message = PointStamped(header=Header(frame_id='base_link'))
        message.point.x, message.point.y = (float(v) for v in self.position)
        self.ros.publish(NS, topics.KEEPER, message)
        self.sent += 1


@pytest.fixture(scope='module')
def planner():
    process = start('kick_planner', NS, **FAST_PLANNER)
    ros = RosTestNode('goal_test')
    hardware = keeper = None
    try:
        process.wait_ready()
        ros.record(NS, topics.STATUS, topics.DUTY_CYCLE_CMD, topics.GOAL_MARKERS)
        hardware = FakeHardware(ros, NS, BALL)
        keeper = Keeper(ros)
        ros.handshake(NS, sensors=True)
        ros.wait_for_subscribers(NS, topics.GOAL)
        ros.wait_for_subscribers(NS, topics.KEEPER)
        wait_until_the_planner_sees_the_keeper(ros, NS)
        yield ros, keeper
    finally:
        if hardware is not None:
            hardware.close()
        ros.close()
        codes = stop_all([process])
    assert set(codes.values()) == {0}, codes


def request(ros, message):
    """Publish a goal request; return its decision and the duty-cycle commands before it."""
    duty = ros.count(NS, topics.DUTY_CYCLE_CMD)
    statuses = ros.count(NS, topics.STATUS)
    ros.publish(NS, topics.GOAL, message)
    return decision_after(ros, NS, statuses), duty, statuses


def request_when_ready(ros, message):
    """Publish a goal request until it is not refused as not ready (WARN: keeper not yet seen)."""
    deadline = time.monotonic() + TIMEOUT
    while True:
        decision, duty, statuses = request(ros, message)
        if decision.level != WARN or time.monotonic() > deadline:
            return decision, duty, statuses


def test_a_goal_request_with_a_keeper_fires_once_away_from_the_keeper_with_its_chance(planner):
    ros, keeper = planner
    sent = keeper.sent
    ros.wait_until(lambda: keeper.sent > sent + 5, 'keeper readings')
    markers = ros.count(NS, topics.GOAL_MARKERS)
    decision, duty, statuses = request_when_ready(ros, goal_request(*GOAL))
    values = status_of(decision)
    assert values['phase'] == 'fired', decision.message
    assert values['request'] == 'goal' and values['branch'] in ('flat', 'lob')
    chance = float(values['chance'])
    assert 0.3 <= chance <= 1.0 and float(values['best_chance']) == chance
    assert float(values['alternative']['chance']) <= chance
    target = [float(v) for v in values['target'].split(', ')]
    assert target == [float(v) for v in values['chosen_target'].split(', ')]
    assert abs(target[0] - GOAL[0]) < 1e-6
    # The keeper's body and frame reach 0.36 m from its centre: the shot goes by the far side.
    assert target[1] < KEEPER[1] - 0.36, target
    ros.wait_for(NS, topics.STATUS, phase_is('ready'), statuses)
    assert ros.count(NS, topics.DUTY_CYCLE_CMD) == duty + 1
    shown = ros.wait_for(NS, topics.GOAL_MARKERS, start=markers)[0]
    assert {'goal', 'keeper_reach', 'crossings'} <= {m.ns for m in shown.markers}


@pytest.mark.parametrize('keeper_position, code', [
    (None, 'stale_opponents'), ((math.nan, 0.4), 'invalid_input')])
def test_a_stale_or_nan_keeper_refuses_the_goal_request(planner, keeper_position, code):
    ros, keeper = planner
    keeper.position = keeper_position
    try:
        sent = keeper.sent
        if keeper_position is None:      # silent: wait until the last reading is 0.2 s old
            clock = ros.node.get_clock()
            until = clock.now().nanoseconds + 400_000_000
            ros.wait_until(lambda: clock.now().nanoseconds > until, 'the keeper reading aged')
        else:
            ros.wait_until(lambda: keeper.sent > sent + 5, 'NaN keeper readings')
        decision, duty, _ = request(ros, goal_request(*GOAL))
        assert status_of(decision)['status'] == code, decision.message
        assert status_of(decision)['phase'] == 'rejected'
        assert decision.level == (WARN if code == 'stale_opponents' else ERROR)
        assert ros.count(NS, topics.DUTY_CYCLE_CMD) == duty
    finally:
        keeper.position = KEEPER


def test_a_goal_behind_the_robot_is_refused(planner):
    ros, keeper = planner
    sent = keeper.sent
    ros.wait_until(lambda: keeper.sent > sent + 5, 'keeper readings')
    decision, duty, _ = request(ros, goal_request(-5.3, 0.0, 0.0))
    assert status_of(decision)['status'] == 'invalid_input', decision.message
    assert 'behind' in decision.message
    assert ros.count(NS, topics.DUTY_CYCLE_CMD) == duty
