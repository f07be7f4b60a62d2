"""
Helpers for the node tests: node processes, a recording rclpy node, stand-in hardware.

The node executables run as separate processes (:mod:`turtle_kick.nodes.processes`) with the
test environment that ``conftest.py`` sets up (localhost DDS, a private domain, ROS_LOG_DIR).
:class:`RosTestNode` lives in its own rclpy context, spun on a background thread; it records
what it subscribes to and waits on a condition variable (never a fixed sleep) with generous
timeouts, since a late-joining endpoint can take seconds to be discovered.
"""
from __future__ import annotations

import contextlib
import itertools
import math
from pathlib import Path
import signal
import threading
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_check_compatible, QoSCompatibility
from std_msgs.msg import Header
from turtle_kick.app.planner import CAPACITOR_CHARGING
from turtle_kick.files.config import config_dir
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.robot.handling import potentiometers_from_offset, volts_from_angles
from turtle_kick.nodes import messages, topics
from turtle_kick.nodes.background_spin import BackgroundSpin
from turtle_kick.nodes.processes import start_node

TIMEOUT = 20.0
#: The paper's experiment: a plate 3.5-6.5 m straight ahead, targets at three heights.
PAPER_TARGETS = [(x, 0.0, z) for x in (3.5, 4.5, 5.5, 6.5) for z in (0.551, 1.008, 1.510)]
VALID_TARGET = (4.5, 0.0, 1.008)
FAR_TARGET = (40.0, 0.0, 1.0)    # always out of reach
#: Faster recharging than the defaults, so that a test shoots every ~0.8 s. The ROS-contract
#: tests run in the paper's world and model (no air: plans in ~1 ms); test_nodes_air flies air.
FAST_PLANNER = {'cooldown': 0.5, 'settle_timeout': 1.0, 'ball_file': 'ball_paper.yaml',
                'learn': False}
FAST_SIM = {'recharge_time_constant': 0.1, 'ball_file': 'ball_paper.yaml'}
#: For the tests that measure a closed loop against kicker_sim, not the sensor guards (those
#: run at their defaults in test_nodes_rejections and test_nodes_safety): ages and waits a
#: loaded machine does not reach. Under the host's CPU steal kicker_sim's 100 Hz readings came
#: 0.2-0.33 s late, even in one process (the planner then rightly aborts the shot, and the test
#: fails); in two workers, with six robots of test_nodes_learning_model beside the other
#: worker's tests, an instant lever's reading did not settle within the default 1 s.
LOAD_TOLERANT = {'max_sensor_age': 1.0, 'settle_timeout': 3.0}
WARN, ERROR = DiagnosticStatus.WARN, DiagnosticStatus.ERROR
#: Seconds the handshake waits for an answer to one probe before it sends another.
HANDSHAKE_RESEND = 3.0
_HANDLER, _RADIUS = load_robot().handler, load_robot().ball.radius
_HANGING = (_HANDLER.angle_range[0] + _HANDLER.no_ball_angle) / 2
#: Potentiometer voltages [V] of a centred, retracted ball and of levers hanging free (no ball).
BALL = tuple(float(v) for v in potentiometers_from_offset(_HANDLER, _RADIUS, (0.0, 0.0)))
NO_BALL = tuple(float(v) for v in volts_from_angles(_HANDLER, _HANGING, _HANGING))


def params_file(node: str):
    return config_dir() / f'{node}.yaml'


def start(node: str, namespace: str, *files, **parameters):
    """
    Start an installed node with its shipped parameter file and the given overrides.

    The shipped parameter file comes first, then ``files``, then ``parameters``.
    """
    return start_node(node, namespace, [params_file(node), *files], parameters)


def wait_ready(processes, ros: RosTestNode | None = None) -> None:
    """
    Wait until every process is ready and each kicker_sim among them hears a planner.

    Each kicker_sim must have matched a publisher of the lever, fire-time and duty-cycle
    commands: they are volatile, so a command sent before that match would be lost (and the
    shot with it). With ``ros``, each must also have matched ``ros``'s ``kick/target``
    publisher: a target it never receives puts up no plate, and the shot has no impact.
    """
    for process in processes:
        process.wait_ready()
    for process in processes:
        if Path(process.command[0]).name == 'kicker_sim':
            process.wait_commanded()
            if ros is not None:
                ros.publisher(process.namespace, topics.TARGET)
                process.wait_commanded(commands=(topics.TARGET,))


@contextlib.contextmanager
def robots_running(test_node: str, robots: dict, recorded):
    """
    Run a kick_planner and a kicker_sim in each namespace of ``robots``; yield a test node.

    ``robots``: {namespace: (the planner's parameters, kicker_sim's)}. The node (named
    ``test_node``) records ``recorded`` in each namespace and is yielded once every planner
    answers with fresh sensors and each kicker_sim's impacts and planner's duty-cycle commands
    are matched; afterwards every process is stopped and must exit cleanly.
    """
    processes = [start(node, namespace, **parameters) for namespace, pair in robots.items()
                 for node, parameters in zip(('kick_planner', 'kicker_sim'), pair)]
    ros = RosTestNode(test_node)
    try:
        wait_ready(processes, ros)
        for namespace in robots:
            ros.record(namespace, *recorded)
            ros.handshake(namespace, sensors=True)
            ros.wait_for_publishers(namespace, topics.IMPACT)
            ros.wait_for_publishers(namespace, topics.DUTY_CYCLE_CMD)
        yield ros
    finally:
        try:
            ros.close()
        finally:
            codes = stop_all(processes)
    assert set(codes.values()) == {0}, codes


def stop_all(processes, signum=signal.SIGINT) -> dict:
    """Stop the processes with ``signum`` (SIGINT); returns {pid: exit code}."""
    return {process.pid: process.stop(signum=signum) for process in processes}


def status_of(message) -> dict:
    return messages.status_values(message)


def phase_is(*phases):
    return lambda message: status_of(message).get('phase') in phases


def target(xyz, frame: str = 'base_link') -> PointStamped:
    return messages.point_stamped(xyz, Header(frame_id=frame))


class RosTestNode:
    """A recording rclpy node in a private context, spun on a background thread."""

    def __init__(self, name: str):
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(name, context=self.context)
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self.node)
        self.condition = threading.Condition()
        self.records: dict[str, list] = {}
        self.recorders: dict[str, object] = {}      # topic -> its recording subscription
        self.publishers: dict[str, object] = {}
        self.spin = BackgroundSpin(executor)

    def close(self) -> None:
        self.spin.close()
        self.node.destroy_node()
        self.context.try_shutdown()

    # -- recording -----------------------------------------------------------------------------
    def record(self, namespace: str, *names: str) -> None:
        """Record every message on each topic ``namespace/name``."""
        for name in names:
            topic = f'{namespace}/{name}'
            self.records.setdefault(topic, [])
            self.recorders[topic] = topics.subscription(
                self.node, name, lambda m, t=topic: self._store(t, m), namespace)

    def _store(self, topic: str, message) -> None:
        with self.condition:
            self.records[topic].append(message)
            self.condition.notify_all()

    def received(self, namespace: str, name: str) -> list:
        with self.condition:
            return list(self.records[f'{namespace}/{name}'])

    def count(self, namespace: str, name: str) -> int:
        return len(self.received(namespace, name))

    def wait_for(self, namespace: str, name: str, predicate=lambda m: True, start: int = 0,
                 count: int = 1, timeout: float = TIMEOUT) -> list:
        """
        Return the first ``count`` messages that satisfy ``predicate``.

        Only the messages from index ``start`` on count.
        """
        topic = f'{namespace}/{name}'
        with self.condition:
            if not self.condition.wait_for(
                    lambda: len([m for m in self.records[topic][start:] if predicate(m)]) >= count,
                    timeout):
                raise AssertionError(f'{topic}: fewer than {count} matching message(s) after '
                                     f'{timeout:g} s; got {self.records[topic][start:][-5:]}')
            return [m for m in self.records[topic][start:] if predicate(m)][:count]

    def wait_until(self, condition, what: str, timeout: float = TIMEOUT) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')
            time.sleep(0.02)

    # -- publishing ----------------------------------------------------------------------------
    def publisher(self, namespace: str, name: str):
        topic = f'{namespace}/{name}'
        if topic not in self.publishers:
            self.publishers[topic] = topics.publisher(self.node, name, namespace)
        return self.publishers[topic]

    def publish(self, namespace: str, name: str, message) -> None:
        self.publisher(namespace, name).publish(message)

    def wait_for_subscribers(self, namespace: str, name: str, count: int = 1) -> None:
        publisher = self.publisher(namespace, name)
        self.wait_until(lambda: publisher.get_subscription_count() >= count,
                        f'{count} subscriber(s) of {namespace}/{name}')

    def wait_for_publishers(self, namespace: str, name: str, count: int = 1) -> None:
        """
        Wait for ``count`` publishers of ``namespace/name``: matched, for a recorded topic.

        A recorded topic's messages are volatile: one sent before the recording subscription
        matched its publisher is lost, though the graph already shows the publisher.
        """
        topic = f'{namespace}/{name}'
        recorder = self.recorders.get(topic)
        if recorder is None:
            self.wait_until(lambda: self.node.count_publishers(topic) >= count,
                            f'{count} publisher(s) of {topic}')
        else:
            self.wait_until(lambda: recorder.get_publisher_count() >= count,
                            f'{count} matched publisher(s) of {topic}')

    def incompatible_endpoints(self, namespace: str) -> list[str]:
        """Publisher/subscription pairs of the contract's topics whose QoS do not match."""
        problems = []
        for name in topics.TOPICS:
            topic = f'{namespace}/{name}'
            for pub in self.node.get_publishers_info_by_topic(topic):
                for sub in self.node.get_subscriptions_info_by_topic(topic):
                    verdict, reason = qos_check_compatible(pub.qos_profile, sub.qos_profile)
                    if verdict != QoSCompatibility.OK:
                        problems.append(f'{topic}: {pub.node_name} -> {sub.node_name}: {reason}')
        return problems

    def handshake(self, namespace: str, sensors: bool = False, planners: int = 1) -> None:
        """
        Wait until the kick_planner in ``namespace`` answers targets.

        It answers when a target in a frame of its own name comes back rejected. With
        ``sensors``, also wait until it receives fresh sensor values: a target too far away then
        comes back out_of_reach, not stale_sensors. With ``planners`` > 1 (several in one
        namespace), each probe has a frame of its own and all must answer the same one.
        """
        if f'{namespace}/{topics.STATUS}' not in self.records:
            self.record(namespace, topics.STATUS)
        self.wait_for_subscribers(namespace, topics.TARGET, planners)
        self.wait_for_publishers(namespace, topics.STATUS)
        deadline = time.monotonic() + TIMEOUT
        for attempt in itertools.count():
            frame = 'handshake' if planners == 1 else f'handshake{attempt}'
            if sensors:
                probe = target(FAR_TARGET)

                def expected(m):
                    return status_of(m)['status'] == 'out_of_reach'
            else:
                probe = target(FAR_TARGET, frame)

                def expected(m, frame=frame):
                    return f"'{frame}'" in m.message
            start = self.count(namespace, topics.STATUS)
            self.publish(namespace, topics.TARGET, probe)
            try:
                answers = self.wait_for(namespace, topics.STATUS, phase_is('rejected'), start,
                                        count=planners, timeout=HANDSHAKE_RESEND)
            except AssertionError:
                # A probe sent before a planner matched this publisher is lost: send again.
                answers = []
            if answers and all(expected(answer) for answer in answers):
                return
            if time.monotonic() > deadline:
                why = answers[-1].message if answers else 'no answer to any probe'
                raise AssertionError(f'{namespace}: kick_planner not ready: {why}')
            time.sleep(0.1)


class FakeHardware:
    """
    Stand in for the kicker's drivers on the test node.

    Publishes potentiometers, capacitor voltage and a lever that follows its command at once
    (plus ``lever_offset``) at 200 Hz. Set ``potentiometers``, ``voltage`` or ``lever_offset``
    to None to stop that sensor; ``lever_jitter`` [rad] makes the lever shake so that it never
    settles. It listens to the duty-cycle command unless ``hears_fire`` is false.
    """

    def __init__(self, ros: RosTestNode, namespace: str, potentiometers, voltage: float = 400.0,
                 hears_fire: bool = True):
        self.ros, self.namespace = ros, namespace
        self.potentiometers, self.voltage = potentiometers, voltage
        self.lever, self.lever_offset, self.lever_jitter, self.ticks = 0.0, 0.0, 0.0, 0
        topics.subscription(ros.node, topics.LEVER_ANGLE_CMD, self._on_command, namespace)
        if hears_fire:   # a kicker listens to the fire; the planner refuses until one does
            topics.subscription(ros.node, topics.DUTY_CYCLE_CMD, lambda _: None, namespace)
        self.timer = ros.node.create_timer(0.005, self._publish)

    def _on_command(self, message) -> None:
        if math.isfinite(message.data):
            self.lever = message.data

    def _publish(self) -> None:
        self.ticks += 1

        def send(name, value):
            self.ros.publish(self.namespace, name, messages.float64(value))
        if self.potentiometers is not None:
            send(topics.LEFT_POTENTIOMETER, self.potentiometers[0])
            send(topics.RIGHT_POTENTIOMETER, self.potentiometers[1])
        if self.voltage is not None:
            send(topics.CAPACITOR_VOLTAGE, self.voltage)
        if self.lever_offset is not None:
            shake = self.lever_jitter * (1 if self.ticks % 2 else -1)
            send(topics.LEVER_ANGLE, self.lever + self.lever_offset + shake)

    def wait_ticks(self, ticks: int = 10) -> None:
        """Wait until the sensors have been published ``ticks`` more times (5 ms each)."""
        until = self.ticks + ticks
        self.ros.wait_until(lambda: self.ticks >= until, f'{ticks} sensor ticks')

    def close(self) -> None:
        self.ros.node.destroy_timer(self.timer)


# -- shots ------------------------------------------------------------------------------------
def decision_after(ros, namespace, start):
    """Return the first decision after status index ``start``: fired, rejected or aborted."""
    return ros.wait_for(namespace, topics.STATUS, phase_is('fired', 'rejected', 'aborted'),
                        start)[0]


def counts(ros, namespace) -> tuple[int, int]:
    """How many duty-cycle commands and statuses have been received so far."""
    return ros.count(namespace, topics.DUTY_CYCLE_CMD), ros.count(namespace, topics.STATUS)


def fires_once(ros, namespace, xyz=VALID_TARGET):
    """
    Check that a valid target fires exactly once.

    The planner must also be ready again after the cooldown.
    """
    duty, statuses = counts(ros, namespace)
    ros.publish(namespace, topics.TARGET, target(xyz))
    decision = decision_after(ros, namespace, statuses)
    assert status_of(decision)['phase'] == 'fired', decision.message
    ros.wait_for(namespace, topics.STATUS, phase_is('ready'), statuses)
    assert ros.count(namespace, topics.DUTY_CYCLE_CMD) == duty + 1


def rejects(ros, namespace, message, code, reason, level):
    """Publish ``message``; assert the decision's code, reason and level and that nothing fired."""
    duty, statuses = counts(ros, namespace)
    ros.publish(namespace, topics.TARGET, message)
    decision = decision_after(ros, namespace, statuses)
    assert status_of(decision)['status'] == code, decision.message
    assert reason in decision.message
    assert decision.level == level
    assert ros.count(namespace, topics.DUTY_CYCLE_CMD) == duty
    return decision


def shoot(ros, namespace, xyz):
    """
    Publish one target and return the outcome of the shot.

    Returns the impact point once the planner is ready again, or the reason of a shot that did
    not fire.
    """
    return shoot_each(ros, {namespace: xyz})[namespace]


def shoot_each(ros, targets: dict) -> dict:
    """
    Publish a target in each namespace of ``targets`` ({namespace: xyz}) at once.

    Returns {namespace: outcome}, each as :func:`shoot`'s: robots side by side shoot in the
    time of one. A target refused while the capacitor recharges is sent again (twice at most)
    when a new reading at the map's lowest voltage has come (:func:`wait_charged`): the
    planner's refusal is right, the pacing of the test's shots is the test's (under the
    host's CPU steal the readings of a recharge reached a planner 0.3 s late, after its
    cooldown).
    """
    outcomes = {}
    for attempt in range(3):
        marks = {namespace: (ros.count(namespace, topics.IMPACT),
                             ros.count(namespace, topics.STATUS)) for namespace in targets}
        for namespace, xyz in targets.items():
            ros.publish(namespace, topics.TARGET, target(xyz))
        charging = {}
        for namespace, (impacts, statuses) in marks.items():
            outcome = decision_after(ros, namespace, statuses)
            values = status_of(outcome)
            if values['phase'] != 'fired':
                if attempt < 2 and values['status'] == CAPACITOR_CHARGING:
                    charging[namespace] = targets[namespace]
                else:
                    outcomes[namespace] = outcome.message
                continue
            impact = ros.wait_for(namespace, topics.IMPACT, start=impacts)[0].point
            ros.wait_for(namespace, topics.STATUS, phase_is('ready'), start=statuses)
            outcomes[namespace] = np.array([impact.x, impact.y, impact.z])
        for namespace in charging:
            wait_charged(ros, namespace)
        targets = charging
        if not targets:
            break
    return outcomes


def wait_charged(ros, namespace, volts: float = 340.0) -> None:
    """Wait for a new capacitor reading of at least ``volts`` (the shipped map's lowest)."""
    if f'{namespace}/{topics.CAPACITOR_VOLTAGE}' not in ros.recorders:
        ros.record(namespace, topics.CAPACITOR_VOLTAGE)
        ros.wait_for_publishers(namespace, topics.CAPACITOR_VOLTAGE)
    start = ros.count(namespace, topics.CAPACITOR_VOLTAGE)
    ros.wait_for(namespace, topics.CAPACITOR_VOLTAGE, lambda m: m.data >= volts, start)


def closed_loop(ros, namespace, limit):
    """Shoot at the paper's targets; assert each impact within ``limit`` and one fire each."""
    duty_before = ros.count(namespace, topics.DUTY_CYCLE_CMD)
    results = {xyz: shoot(ros, namespace, xyz) for xyz in PAPER_TARGETS}
    errors = {xyz: np.linalg.norm(r - xyz) if isinstance(r, np.ndarray) else np.inf
              for xyz, r in results.items()}
    report = ', '.join(f'{x:g}/{z:g}: ' + (f'{1000 * errors[(x, y, z)]:.1f}' if
                                           np.isfinite(errors[(x, y, z)]) else r)
                       for (x, y, z), r in results.items())
    print(f'{namespace} impact errors [mm]: {report}')
    assert max(errors.values()) <= limit, f'impact errors [mm]: {report}'
    assert ros.count(namespace, topics.DUTY_CYCLE_CMD) - duty_before == len(PAPER_TARGETS)
