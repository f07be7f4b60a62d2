"""
Send 1,000 random bad messages on every input of kick_planner, in bursts at 1 kHz.

Meanwhile the stand-in hardware keeps streaming good sensor values: no crash, no command, and
the planner still fires (once) at the valid target that follows.
"""
import math
import time

import numpy as np
import pytest
from ros_harness import (
    BALL,
    FakeHardware,
    FAST_PLANNER,
    fires_once,
    RosTestNode,
    start,
    status_of,
    target,
)
from turtle_kick.nodes import messages, topics

NAMESPACE = '/fuzz'
MESSAGES, BURST = 1000, 100
SENSORS = (topics.LEFT_POTENTIOMETER, topics.RIGHT_POTENTIOMETER, topics.LEVER_ANGLE,
           topics.CAPACITOR_VOLTAGE)
BAD_NUMBERS = (math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 0.0, -0.0)
FRAMES = ('map', 'odom', 'BASE_LINK', 'base_link ', '/base_link', 'robot2/base_link', 'ßäse',
          'x' * 300)


def bad_number(rng):
    return BAD_NUMBERS[rng.integers(len(BAD_NUMBERS))] if rng.random() < 0.5 else \
        float(rng.normal(0.0, 10.0 ** rng.integers(0, 300)))


def bad_target(rng):
    """Return a target that must never fire: non-finite or huge, behind, or in a wrong frame."""
    xyz = [float(v) for v in rng.uniform((3.0, -1.0, 0.3), (6.0, 1.0, 1.5))]
    kind = rng.integers(4)
    if kind == 0:
        xyz[rng.integers(3)] = BAD_NUMBERS[rng.integers(3)]
    elif kind == 1:
        xyz[rng.integers(3)] = float(rng.choice([-1, 1]) * 10.0 ** rng.integers(3, 308))
        xyz[0] = -abs(xyz[0]) if rng.random() < 0.3 else xyz[0]
    elif kind == 2:
        xyz[0] = -xyz[0]
    frame = FRAMES[rng.integers(len(FRAMES))] if kind == 3 or rng.random() < 0.2 else 'base_link'
    return target(xyz, frame)


@pytest.fixture(scope='module')
def fuzzed():
    process = start('kick_planner', NAMESPACE, **FAST_PLANNER)
    ros = RosTestNode('fuzz_test')
    try:
        process.wait_ready()
        hardware = FakeHardware(ros, NAMESPACE, BALL)
        ros.record(NAMESPACE, topics.STATUS, topics.DUTY_CYCLE_CMD, topics.LEVER_ANGLE_CMD)
        ros.handshake(NAMESPACE, sensors=True)
        ros.wait_for_publishers(NAMESPACE, topics.DUTY_CYCLE_CMD)
        yield ros, hardware, process
    finally:
        ros.close()
        code = process.stop()
    assert code == 0, process.log()[-2000:]


def test_random_messages_on_every_input_fire_nothing_and_the_planner_lives_on(fuzzed):
    ros, hardware, process = fuzzed
    rng = np.random.default_rng(5)
    statuses = ros.count(NAMESPACE, topics.STATUS)
    for burst in range(MESSAGES // BURST):
        for _ in range(BURST):                       # 1 kHz within a burst
            name = (topics.TARGET, *SENSORS)[rng.integers(1 + len(SENSORS))]
            ros.publish(NAMESPACE, name, bad_target(rng) if name == topics.TARGET
                        else messages.float64(bad_number(rng)))
            time.sleep(0.001)
        hardware.wait_ticks(4)                         # good values in between the bursts
    # Reliable and in order: once the end marker is answered, every target before it was seen.
    ros.publish(NAMESPACE, topics.TARGET, target((4.0, 0.0, 1.0), 'end_of_fuzz'))
    ros.wait_for(NAMESPACE, topics.STATUS, lambda m: "'end_of_fuzz'" in m.message, statuses)
    decisions = [status_of(m) for m in ros.received(NAMESPACE, topics.STATUS)[statuses:]]
    assert process.alive
    assert len(decisions) > 50
    assert {d['phase'] for d in decisions} == {'rejected'}
    assert 'internal_error' not in {d['status'] for d in decisions}
    assert ros.count(NAMESPACE, topics.DUTY_CYCLE_CMD) == 0
    assert ros.count(NAMESPACE, topics.LEVER_ANGLE_CMD) == 0
    hardware.wait_ticks()
    fires_once(ros, NAMESPACE)
