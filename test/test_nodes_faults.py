"""
Check that the second planning step corrects the paper's two largest error sources (section V-B).

With the lever settling 2 degrees off its command and the capacitor charged 5 % low, the duty
cycle re-solved for the measured lever angle and voltage keeps every impact within 3 cm.
"""
import math

import pytest
from ros_harness import (
    closed_loop, FAST_PLANNER, FAST_SIM, LOAD_TOLERANT, RosTestNode, start, stop_all, wait_ready,
)
from test_nodes_closed_loop import RECORDED
from turtle_kick.nodes import topics

NAMESPACE = '/faulty'


@pytest.fixture(scope='module', params=[2.0, -2.0], ids=['lever+2deg', 'lever-2deg'])
def faulty_robot(request):
    processes = [start('kick_planner', NAMESPACE, **FAST_PLANNER, **LOAD_TOLERANT),
                 start('kicker_sim', NAMESPACE, **FAST_SIM, capacitor_voltage_error=-0.05,
                       lever_error=math.radians(request.param))]
    ros = RosTestNode('faults_test')
    try:
        wait_ready(processes, ros)
        ros.record(NAMESPACE, *RECORDED)
        ros.handshake(NAMESPACE, sensors=True)
        ros.wait_for_publishers(NAMESPACE, topics.IMPACT)
        yield ros
    finally:
        ros.close()
        codes = stop_all(processes)
    assert set(codes.values()) == {0}, codes


def test_lever_error_and_low_capacitor_are_corrected_within_3_cm(faulty_robot):
    closed_loop(faulty_robot, NAMESPACE, 0.03)
