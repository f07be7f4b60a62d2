"""
Benchmark of the nodes over real DDS.

* Latency from a ``kick/target`` message to the ``kicker/lever_angle_cmd`` it causes, across
  processes: the benchmark publishes a target, spins until the command arrives, and repeats
  after a gap of :data:`GAP`.
  The measured lever angle is held far from every command, so no shot fires and each target
  replaces the pending one (the planner's full step 1 runs every time).
* The same round trip through a bare node that echoes a Float64 (:mod:`turtle_kick.bench.echo`),
  spun as the nodes are (rclpy's EventsExecutor), measured in turn with the targets: the node
  latency is also given as a ratio to it, a figure that travels between machines. And through
  the same echo spun by rclpy's SingleThreadedExecutor (what ``rclpy.spin`` uses): what the
  executor alone saves.
* The planner's CPU use while idle with the sensors streaming at 100 Hz (its utime + stime from
  /proc over a few seconds, in % of one core).
* The latency again with the shipped ball (real air on turf) in a second planner.

DDS stays on this machine and on a domain of its own, set before rclpy starts.
"""
from __future__ import annotations

from collections import deque
import os
import statistics
import sys
import tempfile
import time

import numpy as np
from turtle_kick.bench import Measurement
from turtle_kick.files.config import ConfigError

SECTION = 'nodes'
NAMESPACE = '/bench'
#: A measured lever angle [rad] no planned shot commands (the map's lever box is [-0.4, 0.5]).
FAR_LEVER = 1.05
#: Time [s] before each round trip, so that each target finds the planner done with the path
#: and markers of the one before. With the two echoes in between, the paper's ball gets a target
#: every ~60 ms; the air phase sends targets only, every ~20 ms (50 Hz, faster than any
#: behaviour engine sends them).
GAP = 0.02
#: The executors of the echo: the nodes' own first (the ratio's reference), then rclpy.spin's.
ECHO_EXECUTORS = ('events', 'single')
#: The benchmark's planners: no learning, and a sensor age [s] that a loaded machine does not
#: exceed. The bench times the command path, not the sensor guard (0.2 s by default): its
#: sensors come from its own 100 Hz timer, which a busy machine can hold for 0.2-0.3 s, and a
#: target the planner refuses as stale gets no lever command at all.
PLANNER = {'learn': False, 'max_sensor_age': 1.0}


def _isolate() -> None:
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ['ROS_DOMAIN_ID'] = os.environ.get('TURTLE_KICK_BENCH_DOMAIN_ID',
                                                 str(1 + (os.getpid() + 50) % 100))
    os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='turtle_kick_bench_roslog_'))


def _cpu_seconds(pid: int) -> float:
    with open(f'/proc/{pid}/stat') as stat:
        fields = stat.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')   # utime + stime


def run(quick: bool) -> list[Measurement]:
    _isolate()
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import Header
    from turtle_kick.model.robot.handling import potentiometers_from_offset
    from turtle_kick.nodes import messages, topics
    from std_msgs.msg import Float64
    from turtle_kick.bench.echo import PING, PONG
    from turtle_kick.nodes.processes import NodeProcess, ros_arguments, start_node
    from turtle_kick.files.robot_config import load_robot

    robot = load_robot()
    left, right = (float(v) for v in potentiometers_from_offset(robot.handler, robot.ball.radius,
                                                                (0.0, 0.0)))
    sensors = ((topics.LEFT_POTENTIOMETER, left), (topics.RIGHT_POTENTIOMETER, right),
               (topics.CAPACITOR_VOLTAGE, robot.solenoid.nominal_voltage),
               (topics.LEVER_ANGLE, FAR_LEVER))
    targets = [(x, 0.0, z) for x in (3.5, 4.5, 5.5, 6.5) for z in (0.551, 1.008, 1.510)]
    count, idle_seconds = (100, 2.0) if quick else (1000, 5.0)

    # The paper's ball (no air) first, then the shipped ball (real air on turf).
    planners = [start_node('kick_planner', NAMESPACE,
                           parameters={**PLANNER, 'ball_file': 'ball_paper.yaml'})]
    planner = planners[0]
    # One echo per executor, each in a namespace of its own below the benchmark's.
    echoes = {kind: NodeProcess(sys.executable, ['-m', 'turtle_kick.bench.echo', *ros_arguments(
        f'{NAMESPACE}/{kind}', parameters={'executor': kind})]) for kind in ECHO_EXECUTORS}
    context = Context()
    rclpy.init(context=context)
    node = Node('bench_nodes', namespace=NAMESPACE, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        publishers = {name: topics.publisher(node, name) for name, _ in sensors}
        node.create_timer(0.01, lambda: [publishers[name].publish(messages.float64(value))
                                         for name, value in sensors])
        target_publisher = topics.publisher(node, topics.TARGET)
        received, echoed = [], {kind: [] for kind in ECHO_EXECUTORS}
        topics.subscription(node, topics.LEVER_ANGLE_CMD,
                            lambda _: received.append(time.perf_counter()))
        said = deque(maxlen=1)                             # what a silent planner said last
        topics.subscription(node, topics.STATUS, lambda message: said.append(message))
        # The bench is the kicker: without a duty-cycle listener the planner refuses (no_kicker).
        topics.subscription(node, topics.DUTY_CYCLE_CMD, lambda _: None)
        pings = {kind: node.create_publisher(Float64, f'{kind}/{PING}', topics.COMMAND)
                 for kind in ECHO_EXECUTORS}
        for kind, answers in echoed.items():
            node.create_subscription(
                Float64, f'{kind}/{PONG}',
                lambda _, answers=answers: answers.append(time.perf_counter()), topics.COMMAND)
        for process in (planner, *echoes.values()):
            try:
                process.wait_ready()
            except RuntimeError:
                raise ConfigError(f'{process.command[0]} did not start: '
                                  + process.log().strip().splitlines()[-1]) from None

        def spin_until(condition, timeout: float) -> None:
            deadline = time.monotonic() + timeout
            while not condition():
                if time.monotonic() > deadline:
                    last = f' (its last status: {said[-1].message})' if said else ''
                    raise RuntimeError(f'kick_planner did not answer{last}:\n'
                                       f'{planner.log()[-2000:]}')
                executor.spin_once(timeout_sec=0.05)       # returns as soon as a message is in

        def round_trip(publisher, message, answers) -> float:
            pause = time.monotonic() + GAP              # the planner finishes the last plan
            spin_until(lambda: time.monotonic() > pause, 1.0)
            before = len(answers)
            sent = time.perf_counter()
            publisher.publish(message)
            spin_until(lambda: len(answers) > before, 20.0)
            return answers[before] - sent

        def latency(xyz) -> float:
            message = messages.point_stamped(xyz, Header(frame_id='base_link'))
            return round_trip(target_publisher, message, received)

        def echo_latency(kind: str) -> float:
            return round_trip(pings[kind], messages.float64(1.0), echoed[kind])

        spin_until(lambda: target_publisher.get_subscription_count() > 0, 30.0)
        for ping in pings.values():
            spin_until(lambda ping=ping: ping.get_subscription_count() > 0, 30.0)
        spin_until(lambda: node.count_subscribers(topics.LEVER_ANGLE) > 0, 30.0)
        end = time.monotonic() + 1.0                       # sensors flowing, planner warm
        spin_until(lambda: time.monotonic() > end, 5.0)
        for xyz in targets:
            latency(xyz)
            for kind in ECHO_EXECUTORS:
                echo_latency(kind)
        rounds = [(latency(targets[i % len(targets)]), *map(echo_latency, ECHO_EXECUTORS))
                  for i in range(count)]
        times, echo_times, single_times = (np.array(column) * 1e3 for column in zip(*rounds))
        end = time.monotonic() + 1.5                       # the last shot times out: idle
        spin_until(lambda: time.monotonic() > end, 5.0)
        start_cpu, start_wall = _cpu_seconds(planner.pid), time.monotonic()
        end = start_wall + idle_seconds
        spin_until(lambda: time.monotonic() > end, idle_seconds + 5.0)
        cpu = (_cpu_seconds(planner.pid) - start_cpu) / (time.monotonic() - start_wall) * 100
        planner.stop()                                     # then the shipped ball, in air
        spin_until(lambda: target_publisher.get_subscription_count() == 0, 30.0)
        said.clear()
        planner = start_node('kick_planner', NAMESPACE, parameters=PLANNER)
        planners.append(planner)
        planner.wait_ready()
        spin_until(lambda: target_publisher.get_subscription_count() > 0, 30.0)
        end = time.monotonic() + 1.0
        spin_until(lambda: time.monotonic() > end, 5.0)
        for xyz in targets:
            latency(xyz)
        air_times = np.array([latency(targets[i % len(targets)]) for i in range(count)]) * 1e3
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
        for process in planners:
            process.stop()
        for echo in echoes.values():
            echo.stop()
    ratio = statistics.median(times) / statistics.median(echo_times)
    return [
        Measurement(SECTION, f'target -> lever-angle command latency, median of {count}',
                    statistics.median(times), 'ms', 2.0),
        Measurement(SECTION, f'target -> lever-angle command latency, p99 of {count}',
                    float(np.percentile(times, 99)), 'ms', 5.0),
        Measurement(SECTION, 'bare rclpy Float64 echo round trip (EventsExecutor), median of '
                    f'{count}', statistics.median(echo_times), 'ms'),
        Measurement(SECTION, 'bare rclpy Float64 echo round trip (EventsExecutor), p99 of '
                    f'{count}', float(np.percentile(echo_times, 99)), 'ms'),
        Measurement(SECTION, 'the same echo spun by the SingleThreadedExecutor, '
                    f'median of {count}', statistics.median(single_times), 'ms'),
        Measurement(SECTION, 'the same echo spun by the SingleThreadedExecutor, '
                    f'p99 of {count}', float(np.percentile(single_times, 99)), 'ms'),
        Measurement(SECTION, 'target -> lever-angle command latency / echo round trip, medians',
                    ratio, 'x'),
        Measurement(SECTION, 'with air (ball.yaml): target -> lever-angle command latency, '
                    f'median of {count}', statistics.median(air_times), 'ms', 2.0),
        Measurement(SECTION, f'with air (ball.yaml): target -> lever-angle command latency, '
                    f'p99 of {count}', float(np.percentile(air_times, 99)), 'ms', 5.0),
        Measurement(SECTION, 'kick_planner CPU while idle, sensors at 100 Hz', cpu,
                    '% of a core'),
    ]
