"""
Check that bad input meets one clear line, never a traceback.

A map file with non-finite coefficients, negative numbers in exponent notation, an unwritable
output, magnitudes beyond anything physical, and a ROS_LOG_DIR that does not exist yet.
"""
import json
import os
import subprocess

import pytest
from turtle_kick.files.static_map_file import default_map_path
from turtle_kick.model.map import static_map
from turtle_kick.nodes.processes import node_executable, NodeProcess, ros_arguments

STATE = ['0', '0', '0.1155', '5', '0', '3', '0', '0', '0']


@pytest.fixture
def nan_map(tmp_path):
    """Write the shipped map with one NaN coefficient: its fingerprint still matches."""
    data = json.loads(default_map_path().read_text())
    data['coefficients'][3][2] = float('nan')
    path = tmp_path / 'nan_map.json'
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize('change, words', [
    (lambda d: d['coefficients'][0].__setitem__(0, float('nan')), 'not finite'),
    (lambda d: d['inputs'][1].__setitem__('upper', float('inf')), 'box'),
    (lambda d: d['inputs'][0].update(lower=1.0, upper=0.0), 'box'),
], ids=['nan coefficient', 'infinite bound', 'empty box'])
def test_a_map_with_bad_numbers_is_refused_where_it_is_loaded(tmp_path, change, words):
    data = json.loads(default_map_path().read_text())
    change(data)
    path = tmp_path / 'map.json'
    path.write_text(json.dumps(data))
    with pytest.raises(static_map.StaticMapError, match=words):
        static_map.load(path)


def test_plan_with_a_nan_map_is_one_line_exit_2(run_cli, nan_map):
    out = run_cli('plan', '--target', 4, 0, 0.5, '--map', nan_map)
    assert out.returncode == 2 and 'not finite' in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and out.stdout == ''


@pytest.mark.slow
def test_kick_planner_does_not_start_on_a_nan_map(tmp_path, nan_map):
    out = subprocess.run([node_executable('kick_planner'),
                          *ros_arguments(parameters={'map_file': str(nan_map)})],
                         capture_output=True, text=True, timeout=60, cwd=tmp_path)
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert out.returncode == 2 and len(lines) == 1, lines
    assert 'cannot start' in lines[0] and 'not finite' in lines[0]


def test_negative_numbers_in_exponent_notation_are_values(run_cli):
    out = run_cli('aim', '--target', '4', '-1e-3', '0.5', '--json')
    assert out.returncode == 0, out.stderr
    out = run_cli('predict', '--state', *STATE[:4], '-2E+0', *STATE[5:], '--times', '0',
                  '--json')
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)['states'][0][4] == pytest.approx(-2.0)


@pytest.mark.parametrize('args, words', [
    (['plan', '--target', '1e308', '0', '0.5'], 'physical'),
    (['aim', '--target', '4', '0', '-1e300'], 'physical'),
    (['predict', '--state', *STATE[:3], '1e308', '0', '1e308', *STATE[6:], '--times', '1'],
     'physical'),
    (['plot', 'trajectory', '--state', *STATE, '--output', '/proc/m.png'], 'cannot write'),
])
def test_unphysical_magnitudes_and_unwritable_outputs_are_one_line_exit_2(run_cli, args, words):
    out = run_cli(*args)
    assert out.returncode == 2, out.stderr
    assert words in out.stderr and 'Traceback' not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_a_missing_ros_log_dir_is_created_for_a_node_process(tmp_path):
    log_dir = tmp_path / 'not' / 'yet'
    process = NodeProcess('/bin/true', env={**os.environ, 'ROS_LOG_DIR': str(log_dir)},
                          log_dir=str(log_dir))
    assert process.process.wait(30) == 0
    assert log_dir.is_dir() and process.log_path.parent == log_dir
