"""
The learning demo settings over DDS, in a short mode.

``turtle-kick demo --settings learning no-learning``: every shot in firing order with its miss,
the learning curve, Table I, and learning already ahead after a few shots.
"""
import json
import subprocess
import sys

import matplotlib.image
import pytest

SHOTS = 14


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    output = tmp_path_factory.mktemp('demo_learning')
    out = subprocess.run([sys.executable, '-m', 'turtle_kick', 'demo', '--shots', str(SHOTS),
                          '--settings', 'learning', 'no-learning', '--output-dir', str(output),
                          '--json'], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout), output


def test_every_shot_is_listed_in_firing_order_with_its_miss(run):
    summary, _ = run
    for name in ('learning', 'no-learning'):
        shots = summary['settings'][name]['shots']
        assert len(shots) == SHOTS
        assert [tuple(s['target']) for s in shots[:12]] == [
            tuple(t) for t in summary['experiment']['targets']]       # in turn
        for shot in shots:
            assert (shot['miss'] is None) == (not shot['fired'])
            assert shot['miss'] is None or 0.0 <= shot['miss'] < 2.0


def test_learning_is_ahead_after_a_few_shots(run):
    summary, _ = run
    late = {name: [s['miss'] for s in summary['settings'][name]['shots'][6:]
                   if s['miss'] is not None] for name in ('learning', 'no-learning')}
    assert len(late['learning']) >= 6
    mean = {name: sum(v) / len(v) for name, v in late.items()}
    assert mean['learning'] * 2 <= mean['no-learning'], mean
    assert summary['settings']['learning']['parameters']['kick_planner']['learn'] is True


def test_learning_curve_png_table_and_the_runs_own_correction_file(run):
    summary, output = run
    image = matplotlib.image.imread(summary['files']['learning_curve'])
    assert image.shape[0] > 100 and image.shape[1] > 100
    assert 'learning' in summary['table'] and 'no-learning' in summary['table']
    correction = json.loads((output / 'correction_learning.json').read_text())
    assert correction['shots'] >= SHOTS // 2
    assert not (output / 'correction_no-learning.json').exists()
