"""
The topic contract of doc/ros.md: every topic's name, message type and QoS, in one table.

Both nodes, the tests and the benchmark take their endpoints from :data:`TOPICS`, so each
publisher/subscriber pair is QoS-compatible by construction (``test_nodes_graph`` checks the live
graph too). Names are relative: ``--ros-args -r __ns:=/robot2`` moves a whole robot.

QoS, by the role of the topic:

``SENSOR`` (best effort, keep last 5, volatile; ``qos_profile_sensor_data``)
    Potentiometers, lever angle, capacitor voltage, odometry, the keeper and the other robots
    seen: periodic streams where only the newest value matters. A lost sample is replaced by
    the next one within 5-10 ms; retransmitting an old one would only delay the new. A
    best-effort subscriber also matches a reliable driver.
``COMMAND`` (reliable, keep last 10, volatile)
    Targets, goal requests and the commands to the hardware (lever angle, aim yaw, duty
    cycle, ``cmd_vel``). Each is an order that must arrive once. *Volatile on purpose*: a
    late-joining kicker must never receive, and fire, a duty-cycle command published before
    it started.
``EVENT`` (reliable, keep last 50, volatile)
    One message per decision or shot (status, planned and true ball velocity, impact, the
    outcome of a shot at a goal). The
    deeper queue keeps a burst of rejections (a fuzzing client, a behaviour engine spamming
    targets) from overwriting decisions before a monitor takes them.
``LATCHED`` (reliable, keep last 1, transient local)
    What RViz shows (markers, predicted and true paths): the newest one, also for a viewer that
    joins later. Compatible with RViz's default (reliable, volatile) subscription.
``OBSERVATION`` (reliable, keep last 100, volatile)
    ``kick/ball_observations``: every point of a seen track counts for the flight estimate (a
    lost one is a gap in the fit), and 100 = 2 s at 50 Hz buffers a whole track for a slow
    subscriber. A best-effort subscriber (a vision bridge's usual choice) matches it too.

rclpy's default QoS-event handlers (a warning for an incompatible QoS or type) are kept on the
reliable subscriptions, the side that would get no data, and left off the publishers and the
best-effort sensor subscriptions (which no QoS can be incompatible with): the Python executor
adds every handler to every wait, and at ~400 sensor messages a second that was a third of the
planner's idle CPU.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64, String
from visualization_msgs.msg import MarkerArray

SENSOR = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST,
                    depth=5, durability=DurabilityPolicy.VOLATILE)
COMMAND = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=10, durability=DurabilityPolicy.VOLATILE)
EVENT = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                   depth=50, durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
OBSERVATION = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                         depth=100, durability=DurabilityPolicy.VOLATILE)

LEFT_POTENTIOMETER = 'ball_handler/left_potentiometer'
RIGHT_POTENTIOMETER = 'ball_handler/right_potentiometer'
LEVER_ANGLE = 'kicker/lever_angle'
CAPACITOR_VOLTAGE = 'kicker/capacitor_voltage'
TARGET = 'kick/target'
LEVER_ANGLE_CMD = 'kicker/lever_angle_cmd'
DUTY_CYCLE_CMD = 'kicker/duty_cycle_cmd'
FIRE_TIME = 'kicker/fire_time'
AIM_YAW = 'kick/aim_yaw'
PLANNED_BALL_VELOCITY = 'kick/planned_ball_velocity'
PREDICTED_PATH = 'kick/predicted_path'
MARKERS = 'kick/markers'
STATUS = 'kick/status'
BALL_VELOCITY = 'kick/ball_velocity'
BALL_PATH = 'kick/ball_path'
IMPACT = 'kick/impact'
BALL_OBSERVATIONS = 'kick/ball_observations'
ODOM = 'odom'
CMD_VEL = 'cmd_vel'
GOAL = 'kick/goal'
KEEPER = 'kick/keeper'
OBSTACLES = 'kick/obstacles'
GOAL_MARKERS = 'kick/goal_markers'
OUTCOME = 'kick/outcome'

#: The kicker's log line when a publisher of one of its command topics matches or leaves
#: (change: matched, left); a volatile command sent before the match is never received.
COMMAND_MATCHED = '{topic}: a publisher {change}'

#: topic -> (message type, QoS profile)
TOPICS = {
    LEFT_POTENTIOMETER: (Float64, SENSOR),
    RIGHT_POTENTIOMETER: (Float64, SENSOR),
    LEVER_ANGLE: (Float64, SENSOR),
    CAPACITOR_VOLTAGE: (Float64, SENSOR),
    TARGET: (PointStamped, COMMAND),
    LEVER_ANGLE_CMD: (Float64, COMMAND),
    DUTY_CYCLE_CMD: (Float64, COMMAND),
    FIRE_TIME: (Time, COMMAND),
    AIM_YAW: (Float64, COMMAND),
    PLANNED_BALL_VELOCITY: (TwistStamped, EVENT),
    PREDICTED_PATH: (Path, LATCHED),
    MARKERS: (MarkerArray, LATCHED),
    STATUS: (DiagnosticStatus, EVENT),
    BALL_VELOCITY: (TwistStamped, EVENT),
    BALL_PATH: (Path, LATCHED),
    IMPACT: (PointStamped, EVENT),
    BALL_OBSERVATIONS: (PointStamped, OBSERVATION),
    ODOM: (Odometry, SENSOR),
    CMD_VEL: (Twist, COMMAND),
    GOAL: (PoseStamped, COMMAND),
    KEEPER: (PointStamped, SENSOR),
    OBSTACLES: (PoseArray, SENSOR),
    GOAL_MARKERS: (MarkerArray, LATCHED),
    OUTCOME: (String, EVENT),
}


def _full(name: str, namespace: str) -> str:
    return f'{namespace}/{name}' if namespace else name


def publisher(node, name: str, namespace: str = '', matched=None):
    """
    Create a publisher on ``name`` with the contract's type and QoS.

    The topic is below ``namespace``, if given. ``matched(status)``, if given, is called
    whenever a subscription matches or leaves.
    """
    message_type, qos = TOPICS[name]
    events = PublisherEventCallbacks(matched=matched, use_default_callbacks=False)
    return node.create_publisher(message_type, _full(name, namespace), qos, event_callbacks=events)


def subscription(node, name: str, callback, namespace: str = '', matched=None):
    """
    Create a subscription to ``name`` (below ``namespace``) with the contract's type and QoS.

    ``matched(status)``, if given, is called whenever a publisher matches or leaves.
    """
    message_type, qos = TOPICS[name]
    events = SubscriptionEventCallbacks(matched=matched, use_default_callbacks=qos is not SENSOR)
    return node.create_subscription(message_type, _full(name, namespace), callback, qos,
                                    event_callbacks=events)
