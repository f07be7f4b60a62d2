"""
Node parameters: declared with a description, unit and range, shipped in config/*.yaml,
loaded with --params-file in any namespace; out-of-range values are refused.
"""
import math
import subprocess

import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from ros_harness import params_file, RosTestNode, start, TIMEOUT
from turtle_kick.nodes import kick_planner, kicker_sim
from turtle_kick.nodes.processes import node_executable, ros_arguments
import yaml

NODES = {'kick_planner': kick_planner.PARAMETERS, 'kicker_sim': kicker_sim.PARAMETERS}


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
    ('kicker_sim', 'lever_error', 0.5), ('kicker_sim', 'ball_offset_x', 0.09),
])
def test_a_bad_parameter_stops_the_node_at_start_with_one_clear_line(node, parameter, value,
                                                                      tmp_path):
    out = subprocess.run([node_executable(node), *ros_arguments(parameters={parameter: value})],
                         capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert len(lines) == 1 and 'cannot start' in lines[0], lines
    assert parameter in lines[0] or 'ball offset' in lines[0]


def test_a_params_file_applies_in_a_namespace_and_parameters_are_read_only(tmp_path):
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
        values = call(client.get_parameters(['cooldown', 'max_sensor_age'])).values
        assert [v.double_value for v in values] == [7.5, 0.2]
        descriptor = call(client.describe_parameters(['max_sensor_age'])).descriptors[0]
        assert descriptor.type == ParameterType.PARAMETER_DOUBLE and '[s]' in descriptor.description
        assert (descriptor.floating_point_range[0].from_value,
                descriptor.floating_point_range[0].to_value) == (0.001, 10.0)
        result = call(client.set_parameters([Parameter('cooldown', value=1.0)])).results[0]
        assert not result.successful
        assert math.isclose(call(client.get_parameters(['cooldown'])).values[0].double_value, 7.5)
    finally:
        ros.close()
        assert process.stop() == 0
