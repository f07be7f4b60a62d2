"""The ``turtle-kick`` command line: JSON contracts and one-line errors (doc/design.md)."""
import json
import subprocess
import sys

import numpy as np
import pytest
from turtle_kick.files.config import load_section
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.ball.trajectory import Trajectory

STATE = ['0.25', '0', '0.1155', '6', '0.3', '4', '0', '-20', '0']


def test_predict_json_shape(run_cli):
    out = run_cli('predict', '--state', *STATE, '--times', 0, 0.5, 1.0, 2.0, '--json', check=True)
    data = json.loads(out.stdout)
    assert np.shape(data['states']) == (4, 9)
    assert data['bounces'] and set(data['bounces'][0]) == {'time', 'before', 'after', 'landing'}
    assert all(len(b['before']) == 9 and len(b['after']) == 9 for b in data['bounces'])
    assert data['bounces'][-1]['time'] <= 2.0
    shipped = load_section(Ball, 'ball', 'ball.yaml')            # real air on turf
    expected = ball_path(np.array(STATE, float), shipped).states_at([0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(data['states'], expected, atol=1e-12)


def test_predict_with_the_papers_ball_is_the_closed_form(run_cli):
    out = run_cli('predict', '--state', *STATE, '--times', 0, 0.5, 1.0, 2.0, '--json',
                  '--ball-config', 'ball_paper.yaml', check=True)
    expected = Trajectory(np.array(STATE, float), Ball()).states_at([0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(json.loads(out.stdout)['states'], expected, atol=1e-12)


def test_aim_json_shape_and_round_trip(run_cli):
    out = run_cli('aim', '--target', 5.5, 0.2, 1.008, '--ball-position', 0.25, 0, '--json',
                  check=True)
    data = json.loads(out.stdout)
    assert set(data) >= {'ball_state', 'time_of_arrival', 'strategy', 'reachable', 'reason'}
    assert data['reachable'] and len(data['ball_state']) == 9
    shipped = load_section(Ball, 'ball', 'ball.yaml')
    path = ball_path(np.array(data['ball_state']), shipped)
    position = path.state_at(data['time_of_arrival'])[:3]
    np.testing.assert_allclose(position, [5.5, 0.2, 1.008], atol=1e-3)


def test_unreachable_aim_is_an_answer_not_an_error(run_cli):
    out = run_cli('aim', '--target', -4, 0, 1, '--json')
    assert out.returncode == 0
    data = json.loads(out.stdout)
    assert (data['reachable'] is False and 'behind' in data['reason']
            and data['ball_state'][0] is None)


def test_human_readable_output(run_cli):
    out = run_cli('aim', '--target', 5.5, 0.2, 1.008, check=True)
    assert 'ball state' in out.stdout and 'arrives after' in out.stdout


@pytest.fixture
def negative_radius_config(tmp_path):
    from turtle_kick.files.config import config_dir
    text = (config_dir() / 'ball.yaml').read_text().replace('value: 0.1155', 'value: -0.1155')
    path = tmp_path / 'ball.yaml'
    path.write_text(text)
    return path


@pytest.mark.parametrize('args', [
    ['predict', '--state', *STATE[:8], '--times', '1'],
    ['predict', '--state', *STATE[:8], 'nan', '--times', '1'],
    ['predict', '--state', *STATE, '--times', 'inf'],
    ['predict', '--state', *STATE, '--times', '-1'],
    ['predict', '--state', '0', '0', '0.01', *STATE[3:], '--times', '1'],
    ['aim', '--target', '5', 'nan', '1'],
    ['aim', '--target', '5', '1'],
    ['aim', '--target', '5', '0', '1', '--bounces', '-1'],
    ['aim', '--target', '5', '0', '1', '--ball-config', 'missing.yaml'],
    ['aim', '--target', '5', '0', '1', '--bounces', 'two'],
    ['frobnicate'],
    [],
])
def test_bad_input_exits_2_with_one_line(run_cli, args):
    out = run_cli(*args)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert 'Traceback' not in out.stderr and out.stdout == ''


def test_negative_radius_in_a_config_file_exits_2(run_cli, negative_radius_config):
    out = run_cli('aim', '--target', 5, 0, 1, '--ball-config', negative_radius_config)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1
    assert "'radius'" in out.stderr


def test_python_dash_m_and_help(run_cli):
    out = run_cli.subprocess('--help', check=True)
    for command in ('predict', 'aim', 'bench'):
        assert command in out.stdout


def test_bench_quick_runs_and_reports_json(run_cli):
    out = run_cli('bench', '--section', 'free_ball', '--quick', '--json', check=True)
    data = json.loads(out.stdout)
    assert data['machine']['cores'] >= 1
    names = [r['name'] for r in data['results']]
    assert any('predict' in n for n in names) and any('aim k=0' in n for n in names)
    assert all(r['value'] > 0 for r in data['results'])


def test_a_reader_that_goes_away_gets_no_traceback():
    """``turtle-kick ... | head -c 1``: the pipe closes before the output is written."""
    arguments = ['predict', '--state', 0.25, 0, 0.12, 8, 0, 3, 0, 0, 0, '--times', 0.1, 0.2]
    process = subprocess.Popen([sys.executable, '-m', 'turtle_kick', *map(str, arguments)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()
    stderr = process.communicate(timeout=120)[1].decode()
    assert process.returncode == 141 and 'Traceback' not in stderr and not stderr.strip(), stderr
