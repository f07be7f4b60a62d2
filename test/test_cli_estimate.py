"""
``turtle-kick estimate --track FILE``: the JSON contract and one-line errors (exit 2).

The tracks are flown by the paper's model (``ball_paper.yaml``), so the estimates fly it too.
"""
import json
import time

import numpy as np
import pytest
from turtle_kick.cli import main
from turtle_kick.cli.estimate import read_track
from turtle_kick.model.ball import automaton, Ball
from turtle_kick.model.estimation import estimate_flight
from turtle_kick.model.estimation.observations import ObservationModel

PAPER = 'ball_paper.yaml'
Q0 = np.array([0.3, 0.0, Ball().radius, 6.0, 0.4, 4.0, 2.0, -20.0, 0.0])


def write_track(path, times, positions, header='t,x,y,z'):
    lines = [header] + [','.join(repr(float(v)) for v in (t, *p))
                        for t, p in zip(times, positions)]
    path.write_text('\n'.join(lines) + '\n')
    return path


@pytest.fixture
def track_file(tmp_path):
    rng = np.random.default_rng(0)
    times = 10.0 + np.arange(0.0, 1.2, 0.02)               # any clock: a ROS stamp, say
    positions = np.array([automaton.state_at(Q0, Ball(), t - 10.0)[0, 0:3] for t in times])
    positions += rng.normal(0.0, 0.015, positions.shape)
    positions[7] += (2.5, 1.0, 0.3)                         # a misdetection
    return write_track(tmp_path / 'track.csv', times, positions)


def test_estimate_prints_the_contract_json(run_cli, track_file):
    out = run_cli('estimate', '--track', track_file, '--ball-config', PAPER, '--json')
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert {'ball_state', 'time', 'covariance', 'residual_rms', 'outliers',
            'bounces'} <= set(result)
    assert len(result['ball_state']) == 9 and result['time'] == 10.0
    assert np.array(result['covariance']).shape == (9, 9)
    assert result['covariance'][8][8] is None               # w_z unseen: infinite variance
    assert result['outliers'] == [7] and 0.005 < result['residual_rms'] < 0.03
    assert np.allclose(result['ball_state'][3:6], Q0[3:6], rtol=0.02, atol=0.05)
    bounce = result['bounces'][0]
    assert {'time', 'position', 'before', 'after'} <= set(bounce)
    assert bounce['time'] == pytest.approx(10.0 + automaton.simulate(Q0, Ball()).time[0, 0],
                                           abs=0.01)


def in_process(capsys, *args):
    """Run ``turtle-kick ARGS`` in this process: (exit code, stdout, stderr)."""
    try:
        code = main([str(arg) for arg in args])
    except SystemExit as exit_:                       # argparse errors
        code = exit_.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_estimate_without_json_prints_readable_lines(capsys, track_file):
    code, out, _ = in_process(capsys, 'estimate', '--track', track_file, '--ball-config', PAPER)
    assert code == 0 and 'state at t = 10.0000 s' in out


def test_estimate_can_fit_the_restitution(capsys, track_file):
    code, out, err = in_process(capsys, 'estimate', '--track', track_file, '--ball-config',
                                PAPER, '--fit-ball', 'restitution', '--json')
    assert code == 0, err
    value = json.loads(out)['parameters']['restitution']
    assert value['value'] == pytest.approx(0.84, abs=4 * value['standard_deviation'])


def test_estimate_weights_by_the_camera_given_by_its_flags(capsys, track_file):
    times, positions = read_track(str(track_file))
    camera = ObservationModel(noise=0.02, ray_ratio=3.0, camera=(0.1, 0.0, 0.6))
    expected = estimate_flight(times, positions, Ball(), camera=camera)
    isotropic = estimate_flight(times, positions, Ball(), noise=0.02)
    code, out, err = in_process(capsys, 'estimate', '--track', track_file, '--ball-config',
                                PAPER, '--noise', '0.02', '--ray-ratio', '3', '--camera', '0.1',
                                '0', '0.6', '--json')
    assert code == 0, err
    state = np.array(json.loads(out)['ball_state'])
    assert np.allclose(state, expected.state, atol=1e-9)
    assert not np.allclose(state[0:6], isotropic.state[0:6], atol=1e-4)


@pytest.mark.parametrize('content, message', [
    (None, 'cannot read track'),
    ('', 'empty file'),
    ('time,x,y,z\n0,1,2,3\n', 'missing t'),
    ('t,x,y,z\n0,1,2\n', 'expected numbers'),
    ('t,x,y,z\n0,1,two,3\n', 'expected numbers'),
    ('t,x,y,z\n0,1,nan,3\n', 'non-finite'),
    ('t,x,y,z\n', 'no observations'),
    ('t,x,y,z\n0,1,0,1\n0.02,1.1,0,1\n', 'too few points'),
    ('t,x,y,z\n' + ''.join(f'{t},{1 + t},0,1\n' for t in (0, .02, .02, .04, .06)), 'increase'),
])
def test_a_bad_track_file_is_one_line_on_stderr_and_exit_2(capsys, tmp_path, content, message):
    path = tmp_path / 'bad.csv'
    if content is not None:
        path.write_text(content)
    code, out, err = in_process(capsys, 'estimate', '--track', path, '--json')
    assert code == 2 and out == ''
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err


@pytest.mark.parametrize('args', [('--ball-config', 'missing_ball.yaml'), ('--noise', '-1'),
                                  ('--noise', 'nan'), ('--fit-ball', 'colour'),
                                  ('--spin-sd', '0'), ('--spin', '1', '2'),
                                  ('--ray-ratio', '0'), ('--ray-ratio', '-2'),
                                  ('--camera', '0', '0', '0.75'),
                                  ('--ray-ratio', '2', '--camera', '0', '0')])
def test_bad_options_are_one_line_and_exit_2(capsys, track_file, args):
    code, out, err = in_process(capsys, 'estimate', '--track', track_file, *args)
    assert code == 2 and out == '' and len(err.strip().splitlines()) == 1, err


def test_a_bad_file_in_a_real_process_exits_2_without_a_traceback(run_cli, tmp_path):
    out = run_cli.subprocess('estimate', '--track', tmp_path / 'missing.csv')
    assert out.returncode == 2 and 'Traceback' not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def _bytes(path, data: bytes):
    path.write_bytes(data)
    return path


def _zigzag(path):
    # A track no flight follows: a fit of it runs off to an overflow of the model.
    positions = np.zeros((200, 3))
    positions[::2] = 999.0
    return write_track(path, np.linspace(0.0, 5.0, 200), positions)


@pytest.mark.parametrize('make, message', [
    (lambda path: write_track(path, 1e9 * np.arange(0.0, 1.2, 0.02), np.ones((60, 3))),
     'times in seconds'),
    (lambda path: write_track(path, np.arange(0.0, 1.2, 0.02), np.full((60, 3), 1e300)),
     'not a ball on a field'),
    (lambda path: write_track(path, np.arange(0.0, 8.004, 0.004), np.ones((2002, 3))),
     'too many points'),
    (lambda path: write_track(path, np.arange(0.0, 1.2, 0.02),
                              np.outer(np.arange(60.0), [10.0, 0.0, 0.0])), 'not a kicked ball'),
    (_zigzag, 'ran off to no ball flight'),
    (lambda path: _bytes(path, bytes(range(256)) * 8), 'binary file'),
    (lambda path: _bytes(path, 't,x,y,z\n0,1,0,1 # Hôhe\n'.encode('latin-1')), 'not a UTF-8'),
    (lambda path: '/dev/zero', 'larger than'),
])
def test_an_absurd_track_is_refused_in_bounded_time(run_cli, tmp_path, make, message):
    path = make(tmp_path / 'absurd.csv')
    start = time.monotonic()
    out = run_cli('estimate', '--track', path)
    elapsed = time.monotonic() - start
    assert out.returncode == 2 and 'Traceback' not in out.stderr, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert elapsed < 30.0, elapsed


def test_a_utf8_bom_before_the_header_is_read(run_cli, track_file, tmp_path):
    bom = tmp_path / 'bom.csv'
    bom.write_text(track_file.read_text(), encoding='utf-8-sig')
    assert bom.read_bytes().startswith(b'\xef\xbb\xbf')
    out = run_cli('estimate', '--track', bom, '--ball-config', PAPER, '--json')
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)['time'] == 10.0
