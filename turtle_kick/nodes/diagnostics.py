"""
Publish ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) at 1 Hz, as ROS tools expect it.

The diagnostic aggregator and rqt_robot_monitor read this topic. Unlike ``kick/status``,
which answers targets, it reports the node's health whether or not a target ever arrives: a
dead sensor shows up within a second. Each node publishes one
DiagnosticStatus per part, named ``<node's full name>: <part>`` (hardware_id: the node's full
name), values as text with their units:

kick_planner
    ``readiness`` (OK ready / WARN not ready yet, e.g. a stale sensor or the cooldown / ERROR
    another publisher on ``kicker/duty_cycle_cmd`` or a sensor topic, named with the count),
    ``sensors`` (each sensor's age and rate),
    ``static map`` (fingerprint, box and fit quality), ``shots`` (fired, and refused by phase
    and reason), ``learned correction`` (the online correction's state: shots learned, whether
    it is applied and why not, its estimates and their sigmas), ``storage`` (WARN: what is not
    saved, a shot log or the learned correction, and why: :mod:`turtle_kick.nodes.storage`).
kicker_sim
    ``readiness`` (the capacitor charge), ``sensors`` (the age and rate of what it publishes),
    ``robot`` (the parameters' fingerprint), ``shots`` (kicks, and duty-cycle commands refused
    by reason).
"""
from __future__ import annotations

from collections import Counter, deque
import math

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header
from turtle_kick.nodes import messages

TOPIC = '/diagnostics'
QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                 depth=10, durability=DurabilityPolicy.VOLATILE)
PERIOD = 1.0        # s
RATE_WINDOW = 2.0   # s over which a sensor's rate is counted
LEARNED_CORRECTION = 'learned correction'


class SensorMonitor:
    """The age and rate of each named message stream, from the times its messages came."""

    def __init__(self, names, window: float = RATE_WINDOW):
        self.window = window
        self.times = {name: deque() for name in names}

    def seen(self, name: str, now: float) -> None:
        """Record a message of stream ``name`` at ``now`` [s]."""
        times = self.times[name]
        times.append(now)
        while times[0] < now - self.window:
            times.popleft()

    def age(self, name: str, now: float) -> float | None:
        """Return the seconds since the last message, None if there never was one."""
        times = self.times[name]
        return now - times[-1] if times else None

    def rate(self, name: str, now: float) -> float:
        """Return the messages per second over the last ``window`` seconds."""
        return sum(1 for t in self.times[name] if t >= now - self.window) / self.window

    def values(self, now: float) -> dict:
        """Return ``{'<name> age': ..., '<name> rate': ...}`` as text with units."""
        values = {}
        for name in self.times:
            age = self.age(name, now)
            values[f'{name} age'] = 'never received' if age is None else f'{age:.3f} s'
            values[f'{name} rate'] = f'{self.rate(name, now):.1f} Hz'
        return values


class ShotCounter:
    """Shots fired, and refused by phase and reason, from the statuses a node publishes."""

    def __init__(self):
        self.fired = 0
        self.refused: Counter = Counter()

    def count(self, phase: str, code: str) -> None:
        """Count one decision: ``fired``, or a refusal (any other phase but the informative)."""
        if phase == 'fired':
            self.fired += 1
        elif phase in ('rejected', 'aborted'):
            self.refused[f'{phase} {code}'] += 1

    def values(self) -> dict:
        """Return ``{'fired': n, '<phase> <reason>': n, ...}``."""
        refused = {key: str(n) for key, n in sorted(self.refused.items())}
        return {'fired': str(self.fired), **refused}


class Diagnostics:
    """
    Publish ``parts(now)`` on /diagnostics every :data:`PERIOD`.

    ``parts`` returns ``[(part, level, message, values)]`` with level 'ok', 'warn' or 'error'.
    With ``learned_correction`` (a callable returning the online correction's state as a dict)
    a part of that name is added.
    """

    def __init__(self, node, parts, learned_correction=None):
        self.node, self.parts = node, parts
        self.learned_correction = learned_correction
        self.publisher = node.create_publisher(DiagnosticArray, TOPIC, QOS)
        self.timer = node.create_timer(PERIOD, self.publish)

    def array(self) -> DiagnosticArray:
        """Return the DiagnosticArray of now."""
        clock = self.node.get_clock().now()
        parts = list(self.parts(clock.nanoseconds * 1e-9))
        if self.learned_correction is not None:
            learned = self.learned_correction()
            state = ('applied' if learned.get('active') else 'not applied') + (
                f": {learned['reason']}" if learned.get('reason') else '')
            message = f"{learned.get('shots', 0)} shots learned, {state}"
            parts.append((LEARNED_CORRECTION, 'ok', message, learned))
        name = self.node.get_fully_qualified_name()
        statuses = []
        for part, level, message, values in parts:
            status = messages.status(f'{name}: {part}', level, message, values)
            status.hardware_id = name
            statuses.append(status)
        return DiagnosticArray(header=Header(stamp=clock.to_msg()), status=statuses)

    def publish(self) -> None:
        """Publish the DiagnosticArray of now."""
        self.publisher.publish(self.array())


def planner_parts(node, now: float) -> list:
    """Return the parts of a kick_planner (see the module docstring)."""
    planner, p = node.planner, node.p
    problem = planner.sensor_problem((math.nan,) * 3, 0, now)
    if node.duplicates.current:
        readiness = ('error', f'will not fire: {node.duplicates.reason()}')
    elif problem is not None:
        readiness = ('warn', f'not ready: {problem.reason}')
    elif node.sequence.state == 'cooldown':
        readiness = ('warn', 'not ready: cooling down for '
                     f'{node.sequence.ready_at - now:.2f} s more')
    else:
        readiness = ('ok', 'aiming' if node.sequence.state == 'aiming' else 'ready')
    sensors = node.sensors.values(now)
    ages = {name: node.sensors.age(name, now) for name in node.sensors.times}
    stale = [name for name, age in ages.items() if name != 'capacitor voltage'
             and (age is None or age > p['max_sensor_age'])]
    sensor_level = ('warn', 'stale: ' + ', '.join(stale)) if stale else ('ok', 'all fresh')
    static_map = planner.static_map
    quality = {f'{name} rms': f'{fit["rms"]:.3g}' for name, fit in static_map.quality.items()
               if isinstance(fit, dict) and 'rms' in fit}
    quality.update({f'{name} r2': f'{fit["r2"]:.6f}' for name, fit in static_map.quality.items()
                    if isinstance(fit, dict) and 'r2' in fit})
    box = {'lower': static_map.lower, 'upper': static_map.upper}
    lost = node.storage.lost
    storage = ('warn', 'not saved: ' + ', '.join(lost)) if lost else ('ok', 'nothing lost')
    return [
        ('readiness', *readiness, {'state': node.sequence.state, 'compensate': p['compensate']}),
        ('sensors', *sensor_level, {**sensors, 'max_sensor_age': f'{p["max_sensor_age"]:g} s'}),
        ('static map', 'ok', static_map.fingerprint,
         {'fingerprint': static_map.fingerprint, **box, **quality}),
        ('shots', 'ok', f'{node.shots.fired} fired', node.shots.values()),
        ('storage', *storage, dict(lost)),
    ]


def sim_parts(node, now: float) -> list:
    """Return the parts of a kicker_sim (see the module docstring)."""
    voltage = node.sim.capacitor_voltage(now)
    charged = voltage >= 0.98 * node.sim.charged
    readiness = ('ok', 'charged') if charged else ('warn', f'recharging: {voltage:.1f} V')
    return [
        ('readiness', *readiness, {'capacitor voltage': f'{voltage:.1f} V',
                                   'charge level': f'{node.sim.charged:.1f} V'}),
        ('sensors', 'ok', 'publishing', node.sensors.values(now)),
        ('robot', 'ok', node.robot_fingerprint, {'fingerprint': node.robot_fingerprint}),
        ('shots', 'ok', f'{node.shots.fired} kicks', node.shots.values()),
    ]


class MonitoredPublisher:
    """A publisher that records each message in a :class:`SensorMonitor` as it sends it."""

    def __init__(self, node, publisher, monitor: SensorMonitor, name: str):
        self.node, self.publisher, self.monitor, self.name = node, publisher, monitor, name

    def publish(self, message) -> None:
        """Publish ``message`` and record it."""
        self.monitor.seen(self.name, self.node.get_clock().now().nanoseconds * 1e-9)
        self.publisher.publish(message)

    def __getattr__(self, attribute):
        return getattr(self.publisher, attribute)


def monitored(node, publishers: dict, names: dict) -> tuple[SensorMonitor, dict]:
    """Return a monitor of the ``names`` (topic -> sensor name) and ``publishers`` wrapped."""
    monitor = SensorMonitor(names.values())
    return monitor, {topic: MonitoredPublisher(node, publisher, monitor, names[topic])
                     if topic in names else publisher for topic, publisher in publishers.items()}
