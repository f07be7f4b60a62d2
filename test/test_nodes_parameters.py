"""
Test the node parameters.

They are declared with a description, unit and range, shipped in config/*.yaml, loaded with
--params-file in any namespace; out-of-range values are refused; the tunable ones change at
runtime through the parameter services, validated with the reason of a refusal.
"""
import math
import subprocess

import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from ros_harness import params_file, RosTestNode, start, TIMEOUT
from turtle_kick.nodes import kick_planner, kicker_sim, opponents_sim
from turtle_kick.nodes.processes import node_executable, ros_arguments
import yaml

NODES = {'kick_planner': kick_planner.PARAMETERS, 'kicker_sim': kicker_sim.PARAMETERS,
         'opponents_sim': opponents_sim.PARAMETERS}


@pytest.mark.parametrize('node', NODES)
def test_every_parameter_has_a_description_and_numbers_have_a_unit_and_range(node):
    for param in NODES[node]:
        assert len(param.description) > 10, param.name
        if isinstance(param.default, (int, float)) and not isinstance(param.default, bool):
            assert param.unit and param.low <= param.default <= param.high, param.name


@pytest.mark.parametrize('node', NODES)
def test_the_shipped_parameter_file_holds_every_parameter_with_its_default(node):
    data = yaml.safe_load(params_file(node).read_text())
    assert list(data) == [f'/**/{node}']
    shipped = data[f'/**/{node}']['ros__parameters']
    assert shipped == {param.name: param.default for param in NODES[node]}


@pytest.mark.parametrize('node, parameter, value', [
    ('kick_planner', 'max_sensor_age', -1.0), ('kick_planner', 'bounces', 7),
    ('kick_planner', 'cooldown', 2), ('kick_planner', 'route', 'sideways'),
    ('kick_planner', 'settle_time', 1.5),          # longer than settle_timeout (1 s)
    ('kick_planner', 'use_odometry', True),        # with learn true (the shipped default)
    ('kicker_sim', 'lever_error', 0.5), ('kicker_sim', 'ball_offset_x', 0.09),
    ('kick_planner', 'executor', 'threaded'), ('kicker_sim', 'executor', ''),
])
def test_a_bad_parameter_stops_the_node_at_start_with_one_clear_line(node, parameter, value,
                                                                     tmp_path):
    out = subprocess.run([node_executable(node), *ros_arguments(parameters={parameter: value})],
                         capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert len(lines) == 1 and 'cannot start' in lines[0], lines
    assert parameter in lines[0] or 'ball offset' in lines[0]


def test_a_params_file_applies_in_a_namespace_and_runtime_changes_are_validated(tmp_path):
    custom = tmp_path / 'custom.yaml'
    custom.write_text(yaml.safe_dump({'/**/kick_planner': {'ros__parameters': {'cooldown': 7.5}}}))
    process = start('kick_planner', '/params', custom)
    ros = RosTestNode('parameters_test')
    try:
        process.wait_ready()
        client = AsyncParameterClient(ros.node, '/params/kick_planner')
        assert client.wait_for_services(TIMEOUT)

        def call(future):
            ros.wait_until(future.done, 'a parameter service reply')
            return future.result()

        def values(*names):
            return [v.double_value for v in call(client.get_parameters(list(names))).values]

        def set_one(name, value):
            return call(client.set_parameters([Parameter(name, value=value)])).results[0]
        assert values('cooldown', 'max_sensor_age') == [7.5, 0.2]
        descriptor = call(client.describe_parameters(['max_sensor_age'])).descriptors[0]
        assert (descriptor.type == ParameterType.PARAMETER_DOUBLE
                and '[s]' in descriptor.description)
        assert (descriptor.floating_point_range[0].from_value,
                descriptor.floating_point_range[0].to_value) == (0.001, 10.0)
        # Accepted at runtime: a tunable parameter within its range.
        assert set_one('cooldown', 1.0).successful
        assert math.isclose(values('cooldown')[0], 1.0)
        # Refused with the reason: inconsistent, out of range, wrong type, read-only.
        refused = set_one('settle_time', 1.5)
        assert not refused.successful and 'settle_timeout' in refused.reason
        assert not set_one('max_sensor_age', -1.0).successful
        assert not set_one('cooldown', 'soon').successful
        read_only = set_one('map_file', 'other.json')
        assert not read_only.successful and 'read-only' in read_only.reason
        assert values('settle_time', 'cooldown') == [0.05, 1.0]
        assert 'parameters changed: cooldown = 1.0' in process.log()
    finally:
        ros.close()
        assert process.stop() == 0
