"""
Check that the second planning step corrects the paper's two largest error sources (section V-B).

With the lever settling 2 degrees off its command and the capacitor charged 5 % low, the duty
cycle re-solved for the measured lever angle and voltage keeps every impact within 3 cm.
"""
import math

import pytest
from ros_harness import closed_loop, FAST_PLANNER, FAST_SIM, LOAD_TOLERANT, robots_running
from test_nodes_closed_loop import RECORDED

NAMESPACE = '/faulty'


@pytest.fixture(scope='module', params=[2.0, -2.0], ids=['lever+2deg', 'lever-2deg'])
def faulty_robot(request):
    sim = {**FAST_SIM, 'capacitor_voltage_error': -0.05,
           'lever_error': math.radians(request.param)}
    with robots_running('faults_test', {NAMESPACE: ({**FAST_PLANNER, **LOAD_TOLERANT}, sim)},
                        RECORDED) as ros:
        yield ros


def test_lever_error_and_low_capacitor_are_corrected_within_3_cm(faulty_robot):
    closed_loop(faulty_robot, NAMESPACE, 0.03)
