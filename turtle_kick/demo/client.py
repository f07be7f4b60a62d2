"""
The demo's end of DDS: one rclpy node that shoots at targets and records what comes back.

Import it only after the environment is set (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE,
ROS_LOG_DIR): :mod:`turtle_kick.demo.experiment` does. The node lives in a private rclpy
context (no signal handlers: Ctrl-C stays a KeyboardInterrupt of the caller), spun by a
SingleThreadedExecutor on a background thread that :meth:`DemoClient.close` joins before the
context shuts down. Every wait is on a condition variable with a generous timeout, never a
fixed sleep: a late-joining endpoint can take seconds to be discovered.

One shot (:meth:`DemoClient.shoot`) follows kick_planner's protocol: publish ``kick/target``;
the first decision on ``kick/status`` is ``fired``, ``rejected`` or ``aborted``. A WARN
rejection means "not ready" (cooling down, sensors not yet received): wait and send the target
again. After a fire, kicker_sim answers with ``kick/ball_path`` and, if the ball reaches the
plate, ``kick/impact``; the planner then reports ``ready`` after its cooldown. The planner
publishes ``kick/predicted_path`` when it aims and again when it fires; the fired one is the
last of them.

With ``odometry`` (a robot that drives, doc/moving.md) a target goes out in ``base_link`` stamped
with its time; the client places it in ``odom`` by the latest odometry at that stamp, as
kicker_sim places its plate, and the impact (in ``odom``) comes back in that ``base_link``, so
that misses compare with a standing robot's.
"""
from __future__ import annotations

from dataclasses import dataclass
import threading
import time

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from std_msgs.msg import Header
from turtle_kick.model.robot.motion import predict_pose, to_robot_frame
from turtle_kick.nodes import messages, topics
from turtle_kick.nodes.background_spin import BackgroundSpin

TIMEOUT = 30.0          # s: longest wait for any one answer (discovery can take seconds)
GRACE = 2.0             # s: wait for a message that may legitimately never come
RETRY_PAUSE = 0.05      # s: before re-sending a target the planner was not ready for
DECISIONS = ('fired', 'rejected', 'aborted')
#: Paths are latched (depth 1) for RViz; this reader keeps every one that arrives.
PATH_READER = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                         depth=10, durability=DurabilityPolicy.VOLATILE)
RECORDED = (topics.STATUS, topics.IMPACT, topics.DUTY_CYCLE_CMD, topics.BALL_PATH,
            topics.PREDICTED_PATH)


class NoAnswer(RuntimeError):
    """The nodes did not answer as the protocol says (the message says what was missing)."""


@dataclass(frozen=True)
class ShotRecord:
    """One shot at ``target``: what the nodes answered. Arrays are None where nothing came."""

    target: tuple[float, float, float]
    fired: bool
    reason: str = ''
    duty_cycle: float | None = None
    impact: np.ndarray | None = None            # (3,) base_link
    ball_path: np.ndarray | None = None         # (N, 3) the simulated path
    predicted_path: np.ndarray | None = None    # (M, 3) the planner's path for the fired shot
    arc: int | None = None                      # bounces before the plate (the experiment's)


def _phase(message) -> str:
    return messages.status_values(message).get('phase', '')


def _positions(path_message) -> np.ndarray:
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in path_message.poses]).reshape(-1, 3)


class DemoClient:
    """Publishes targets to, and records the answers of, the nodes in ``namespace``."""

    def __init__(self, namespace: str, name: str = 'turtle_kick_demo', odometry: bool = False):
        self.namespace, self.odometry, self.reference = namespace, None, None
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(name, namespace=namespace, context=self.context)
        self.condition = threading.Condition()
        self.records = {topic: [] for topic in RECORDED}
        for topic in RECORDED:
            if topic in (topics.BALL_PATH, topics.PREDICTED_PATH):
                message_type = topics.TOPICS[topic][0]
                self.node.create_subscription(message_type, topic,
                                              lambda m, t=topic: self._store(t, m), PATH_READER)
            else:
                topics.subscription(self.node, topic, lambda m, t=topic: self._store(t, m))
        self.target_publisher = topics.publisher(self.node, topics.TARGET)
        self._wants_odometry = odometry
        if odometry:
            topics.subscription(self.node, topics.ODOM, self._on_odometry)
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self.node)
        self.spin = BackgroundSpin(executor)

    def close(self) -> None:
        self.spin.close()
        self.node.destroy_node()
        self.context.try_shutdown()

    # -- recording -----------------------------------------------------------------------------
    def _store(self, topic: str, message) -> None:
        with self.condition:
            self.records[topic].append(message)
            self.condition.notify_all()

    def _on_odometry(self, message) -> None:
        stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
        with self.condition:
            self.odometry = (*messages.odometry_values(message), stamp)
            self.condition.notify_all()

    def _marks(self) -> dict:
        with self.condition:
            return {topic: len(messages_) for topic, messages_ in self.records.items()}

    def _wait(self, topic: str, start: int, what: str, predicate=lambda m: True,
              count: int = 1, timeout: float = TIMEOUT, required: bool = True):
        """
        Wait for the ``count``-th message on ``topic`` that satisfies ``predicate``.

        Messages count from index ``start`` on; NoAnswer (or None if not ``required``) after
        ``timeout``.
        """
        def matching():
            return [m for m in self.records[topic][start:] if predicate(m)]
        with self.condition:
            if self.condition.wait_for(lambda: len(matching()) >= count, timeout):
                return matching()[count - 1]
            if not required:
                return None
        raise NoAnswer(f'no {what} on {self.namespace}/{topic} within {timeout:g} s')

    def _wait_until(self, condition, what: str, timeout: float = TIMEOUT) -> None:
        deadline = time.monotonic() + timeout
        with self.condition:
            while not condition():
                if time.monotonic() > deadline:
                    raise NoAnswer(f'timed out after {timeout:g} s waiting for {what}')
                self.condition.wait(0.05)     # graph changes do not notify: poll them

    # -- the protocol --------------------------------------------------------------------------
    def publish_target(self, xyz, frame_id: str = 'base_link') -> None:
        header = Header(frame_id=frame_id)
        if self.odometry is not None and frame_id == 'base_link':
            now = self.node.get_clock().now()
            header.stamp = now.to_msg()
            pose, twist, stamp = self.odometry
            self.reference = predict_pose(pose, twist, now.nanoseconds * 1e-9 - stamp)
        self.target_publisher.publish(messages.point_stamped(xyz, header))

    def connect(self) -> None:
        """Wait until both nodes are on the graph and the planner answers a target."""
        if self._wants_odometry:
            self._wait_until(lambda: self.odometry is not None, 'odometry from kicker_sim')

        def subscribed(topic, node_name):
            infos = self.node.get_subscriptions_info_by_topic(f'{self.namespace}/{topic}')
            return node_name in {info.node_name for info in infos}
        self._wait_until(lambda: self.target_publisher.get_subscription_count() >= 2,
                         'kick_planner and kicker_sim to subscribe to kick/target')
        self._wait_until(lambda: subscribed(topics.DUTY_CYCLE_CMD, 'kicker_sim')
                         and subscribed(topics.LEVER_ANGLE, 'kick_planner')
                         and all(self.node.count_publishers(f'{self.namespace}/{t}')
                                 for t in (topics.STATUS, topics.IMPACT, topics.BALL_PATH)),
                         'the kicker and planner endpoints')
        # A target in a frame of its own name must come back as a rejection naming that frame.
        deadline = time.monotonic() + TIMEOUT
        while True:
            start = self._marks()[topics.STATUS]
            self.publish_target((1.0, 0.0, 1.0), 'handshake')
            if self._wait(topics.STATUS, start, 'handshake answer',
                          lambda m: "'handshake'" in m.message, timeout=1.0, required=False):
                return
            if time.monotonic() > deadline:
                raise NoAnswer('kick_planner does not answer on kick/status')

    def shoot(self, target) -> ShotRecord:
        """One shot at ``target`` (base_link), re-sent while the planner is not ready."""
        target = tuple(float(v) for v in target)
        deadline = time.monotonic() + TIMEOUT
        while True:
            marks = self._marks()
            sent = self.node.get_clock().now().nanoseconds
            self.publish_target(target)
            decision = self._wait(topics.STATUS, marks[topics.STATUS], 'decision',
                                  lambda m: _phase(m) in DECISIONS)
            if _phase(decision) == 'fired':
                break
            if decision.level != DiagnosticStatus.WARN:
                return ShotRecord(target, False, decision.message)
            if time.monotonic() > deadline:
                raise NoAnswer(f'kick_planner stayed not ready for {target}: {decision.message}')
            with self.condition:
                self.condition.wait(RETRY_PAUSE)
        return self._outcome(target, marks, sent)

    def _outcome(self, target, marks, sent: int) -> ShotRecord:
        """
        Return what came of the shot fired at ``target`` (sent at ``sent``, ns).

        The ball path and the impact are stamped with the kick: one stamped before the target
        went out belongs to an earlier shot (a message late on a loaded machine) and is skipped.
        """
        def kicked_since(message):
            return Time.from_msg(message.header.stamp).nanoseconds >= sent
        duty = self._wait(topics.DUTY_CYCLE_CMD, marks[topics.DUTY_CYCLE_CMD], 'duty cycle')
        path = self._wait(topics.BALL_PATH, marks[topics.BALL_PATH], 'ball path after the fire',
                          kicked_since)
        self._wait(topics.STATUS, marks[topics.STATUS], "'ready' after the cooldown",
                   lambda m: _phase(m) == 'ready')
        impact = self._wait(topics.IMPACT, marks[topics.IMPACT], 'impact', kicked_since,
                            timeout=GRACE, required=False)
        # Aiming and fired paths; if the aiming one was overtaken, the fired one is alone.
        predicted = (self._wait(topics.PREDICTED_PATH, marks[topics.PREDICTED_PATH],
                                'fired plan', count=2, timeout=GRACE, required=False)
                     or self._wait(topics.PREDICTED_PATH, marks[topics.PREDICTED_PATH], 'plan'))
        point = None if impact is None else np.array(messages.point_xyz(impact.point))
        flown = _positions(path)
        if self.reference is not None:       # odom -> base_link at the target's stamp
            flown = to_robot_frame(flown, self.reference)
            point = None if point is None else to_robot_frame(point, self.reference)
        return ShotRecord(target, True, '' if point is not None else 'the ball missed the plate',
                          float(duty.data), point, flown, _positions(predicted))
