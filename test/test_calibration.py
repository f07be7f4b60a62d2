"""
``turtle-kick calibrate`` and the map correction on synthetic shot logs (no ROS).

World: the truth robot ``config/robot_truth_example.yaml`` (kick with the full interaction
model), seen by the camera model of :mod:`turtle_kick.model.estimation.observations` with its
default noise, launched a few milliseconds after the logged fire; the planner's model is the
shipped robot and map.
"""
from dataclasses import replace
import json
import shutil

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from turtle_kick.app.calibration import measure
from turtle_kick.cli import main
from turtle_kick.files.robot_config import load_robot
from turtle_kick.files.shot_log import _messages, ShotRecord, TOPICS, TYPESTORE, write_shot
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation.flight import EstimationError
from turtle_kick.model.estimation.observations import ObservationModel, observe
from turtle_kick.model.map import correction
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.map.static_map import StaticMapError
from turtle_kick.model.robot.kicker import kick

FIRED = 1_797_000_000_000_000_000
BASE, ROBOT = load_checked_map()
#: Synthetic logs (each estimate in air takes ~1-3 s here) and how many of them to calibrate on.
SHOTS, TRAIN = 28, 20


def shots(count: int, seed: int, robot_file='robot_truth_example.yaml', ball=None):
    """Return (records, true q0 in the map's frame) of ``count`` shots of the truth robot."""
    truth = load_robot(robot_file)
    ball = ball or truth.ball
    rng = np.random.default_rng(seed)
    records, true = [], []
    for i in range(count):
        u = np.array([rng.uniform(0.55, 1.0), rng.uniform(-0.35, 0.6), rng.uniform(0.0, 0.01),
                      rng.uniform(-0.005, 0.005), rng.uniform(380.0, 400.0)])
        yaw, delay = rng.uniform(-0.05, 0.05), rng.uniform(0.002, 0.01)
        q0 = kick(truth, *u).ball_state
        track = observe(ball_path(rotate(q0, yaw), ball), ObservationModel(), rng)
        fired = FIRED + i * 3_000_000_000
        records.append(ShotRecord(
            fired_at=fired, target=np.array([5.0, 0.0, 1.0]), left_volts=2.0, right_volts=2.0,
            lever_angle=u[1], capacitor_voltage=u[4], ball_offset=u[2:4], lever_angle_cmd=u[1],
            duty_cycle=u[0], aim_yaw=yaw, planned_state=rotate(BASE.predict(u), yaw),
            path_times=np.zeros(0), path_positions=np.zeros((0, 3)),
            observation_stamps=fired + np.round((track.times + delay) * 1e9).astype(np.int64),
            observation_positions=track.positions, values={}))
        true.append(q0)
    return records, np.array(true)


@pytest.fixture(scope='module')
def logs(tmp_path_factory):
    root = tmp_path_factory.mktemp('logs')
    records, true = shots(SHOTS, seed=3)
    bags = [write_shot(root, record) for record in records]
    return bags, records, true


@pytest.fixture(scope='module')
def calibrated(logs, tmp_path_factory):
    """Return (exit code, JSON answer, output directory) of calibrate on the first TRAIN logs."""
    output = tmp_path_factory.mktemp('calibrated')
    code = main(['calibrate', *map(str, logs[0][:TRAIN]), '--fit', 'map', '--output',
                 str(output), '--json'])
    return code, output


def calibrate(capsys, *args):
    code = main(['calibrate', *map(str, args), '--json'])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if code == 0 else captured.err)


@pytest.mark.slow
def test_calibrate_halves_the_held_out_velocity_error_and_the_map_loads(logs, calibrated):
    _, records, true = logs
    code, output = calibrated
    assert code == 0
    result = json.loads((output / 'calibration.json').read_text())
    corrected, _ = load_checked_map(output / 'static_map_calibrated.json')
    assert corrected.base_fingerprint == BASE.fingerprint != corrected.fingerprint
    assert corrected.correction['shots'] == result['shots'] >= TRAIN - 2, result['skipped']
    assert len(corrected.correction['logs']) == result['shots']
    inputs = np.array([r.inputs for r in records[TRAIN:]])
    before = correction.velocity_errors(BASE.predict(inputs), true[TRAIN:]).mean()
    after = correction.velocity_errors(corrected.predict(inputs), true[TRAIN:]).mean()
    assert after <= 0.5 * before, (before, after)
    held = result['map']['held_out_velocity_rms']
    assert held['after'] < held['before']
    assert (output / 'calibration_velocity.png').stat().st_size > 10_000


@pytest.mark.slow
def test_the_spin_prior_measures_every_logged_shot(calibrated):
    # Spin-free, the fits in air of two of these 20 tracks ended in a wrong-spin optimum (3-4
    # cm rms left on the track) and were skipped; the map's predicted spin as a prior keeps them.
    code, output = calibrated
    result = json.loads((output / 'calibration.json').read_text())
    assert code == 0 and result['skipped'] == {} and result['shots'] == TRAIN


def test_the_camera_weights_the_flight_estimate_of_a_shot():
    records, true = shots(1, seed=11)
    isotropic = measure(records[0], BASE, ROBOT.ball)
    weighted = measure(records[0], BASE, ROBOT.ball, camera=ObservationModel())
    assert not np.allclose(weighted.estimate.state, isotropic.estimate.state, atol=1e-4)
    assert np.linalg.norm(weighted.measured[3:6] - true[0][3:6]) < 0.1


@pytest.mark.slow
def test_a_correction_that_does_not_help_is_refused_with_numbers(tmp_path, capsys):
    # The model robot itself: the base map is already right, a correction can only fit noise.
    records, _ = shots(15, seed=5, robot_file='robot.yaml')
    for record in records:
        write_shot(tmp_path / 'logs', record)
    code, error = calibrate(capsys, tmp_path / 'logs', '--fit', 'map', '--output',
                            tmp_path / 'out')
    assert code == 2 and error.count('\n') == 1
    assert 'correction refused' in error and 'm/s corrected vs' in error
    assert not (tmp_path / 'out').exists()


def test_the_correction_is_the_maps_own_constant_and_linear_terms():
    rng = np.random.default_rng(0)
    inputs = BASE.lower + (BASE.upper - BASE.lower) * rng.uniform(size=(50, 5))
    residual = correction.Residual(rng.normal(scale=0.1, size=(6, 9)), 0.0)
    assert np.allclose(correction.apply(BASE, residual).predict(inputs),
                       residual.predict(BASE, inputs), atol=1e-10)


def test_a_known_linear_residual_is_recovered():
    rng = np.random.default_rng(1)
    inputs = BASE.lower + (BASE.upper - BASE.lower) * rng.uniform(size=(60, 5))
    truth = np.zeros((6, 9))
    truth[:, 3:6] = rng.normal(scale=0.2, size=(6, 3))
    measured = correction.Residual(truth, 0.0).predict(BASE, inputs)
    fitted = correction.fit_residual(BASE, inputs, measured, ridge=1e-9)
    assert np.allclose(fitted.coefficients, truth, atol=1e-6)


@pytest.mark.slow
def test_an_edited_correction_is_refused(logs, calibrated, tmp_path, capsys):
    bags = logs[0]
    path = tmp_path / 'static_map_calibrated.json'
    data = json.loads((calibrated[1] / path.name).read_text())
    data['correction']['residual'][0][3] += 0.1
    path.write_text(json.dumps(data))
    with pytest.raises(StaticMapError, match='does not match its correction'):
        load_checked_map(path)
    code, error = calibrate(capsys, *bags[:20], '--map-file', path, '--output', tmp_path)
    assert code == 2 and 'does not match its correction' in error


def fitted_ball(tmp_path, capsys, ball, entry):
    """Calibrate --fit ball on 8 logged shots of ``ball``; return the fit of ``entry``, file."""
    records, _ = shots(8, seed=7, ball=ball)
    for record in records:
        write_shot(tmp_path / 'logs', record)
    code, result = calibrate(capsys, tmp_path / 'logs', '--fit', 'ball', '--output',
                             tmp_path / 'out')
    assert code == 0, result
    written = load_robot('robot.yaml', tmp_path / 'out' / 'ball_calibrated.yaml').ball
    return result['ball']['fitted'][entry], written


@pytest.mark.slow
def test_the_ball_is_fitted_from_tracks_with_bounces(tmp_path, capsys):
    fit, written = fitted_ball(tmp_path, capsys, replace(ROBOT.ball, restitution=0.78),
                               'restitution')
    assert fit['ci95'][0] - 0.01 <= 0.78 <= fit['ci95'][1] + 0.01, fit
    text = (tmp_path / 'out' / 'ball_calibrated.yaml').read_text()
    assert 'fitted by turtle-kick calibrate' in text
    assert written.restitution == pytest.approx(fit['value'], abs=1e-6)


@pytest.mark.slow
def test_the_lift_scale_is_fitted_from_tracks_with_bounces(tmp_path, capsys):
    assert ROBOT.ball.lift_coefficient_max == pytest.approx(0.485)
    fit, written = fitted_ball(tmp_path, capsys,
                               replace(ROBOT.ball, lift_coefficient_max=0.3),
                               'lift_coefficient_max')
    assert fit['ci95'][0] <= 0.3 <= fit['ci95'][1] and fit['ci95'][1] < 0.485, fit
    assert written.lift_coefficient_max == pytest.approx(fit['value'], abs=1e-6)


@pytest.mark.parametrize('args, message', [
    (['nowhere', '--output', 'x'], 'no such shot log'),
    (['.', '--output', 'x', '--folds', '1'], '--folds must be at least 2'),
    (['.', '--output', 'x', '--camera', '0', '0', '1'], '--camera needs --ray-ratio'),
    (['.', '--output', 'x', '--ray-ratio', '0'], '--ray-ratio must be > 0'),
])
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, error = calibrate(capsys, *args)
    assert code == 2 and message in error and error.count('\n') == 1


def test_a_track_that_does_not_come_from_the_kicker_gives_no_launch_state():
    records, _ = shots(1, seed=11)
    record = records[0]
    assert measure(record, BASE, ROBOT.ball).launch_delay > 0
    record.observation_positions = record.observation_positions + [1.0, 0.5, 0.0]
    with pytest.raises(EstimationError, match='does not begin on the flight from the kicker'):
        measure(record, BASE, ROBOT.ball)


def _bad_bags(root, good, record) -> dict:
    """Write logs calibrate cannot use below ``root``: {kind: (log, {skipped path: why})}."""
    truncated = root / 'truncated'
    shutil.copytree(good, truncated)
    (mcap,) = truncated.glob('*.mcap')
    mcap.write_bytes(mcap.read_bytes()[:mcap.stat().st_size // 2])
    foreign = root / 'foreign'
    foreign.mkdir()
    (foreign / 'metadata.yaml').write_text('not: a bag\n')
    wrong = root / 'wrong_type'
    with Writer(wrong, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {}
        for topic, ns, message in _messages(record):   # all topics, kick/target a Float64
            kind = 'std_msgs/msg/Float64' if topic == 'kick/target' else TOPICS[topic]
            if topic == 'kick/target':
                message = TYPESTORE.types[kind](data=1.0)
            if topic not in connections:
                connections[topic] = writer.add_connection(f'/{topic}', kind, typestore=TYPESTORE)
            writer.write(connections[topic], ns, TYPESTORE.serialize_cdr(message, kind))
    nan = write_shot(root / 'nan', replace(record, duty_cycle=float('nan')))
    (root / 'more' / 'unfinished').mkdir(parents=True)
    return {'truncated': (truncated, {truncated: 'not a readable'}),
            'foreign': (foreign, {foreign: 'not a readable'}),
            'wrong type': (wrong, {wrong: 'kick/target is a std_msgs/msg/Float64'}),
            'nan': (nan, {nan: 'non-finite duty_cycle'}),
            'unfinished': (root / 'more', {root / 'more' / 'unfinished': 'no metadata.yaml',
                                           root / 'more': 'no shot bags'}),
            'missing': (root / 'nowhere', {root / 'nowhere': 'no such shot log'})}


KINDS = ('truncated', 'foreign', 'wrong type', 'nan', 'unfinished', 'missing')


@pytest.mark.slow
@pytest.mark.parametrize('kind', KINDS)
def test_a_bad_log_is_skipped_and_named_and_the_rest_used(logs, tmp_path, run_cli, kind):
    bags, records, _ = logs
    log, expected = _bad_bags(tmp_path / 'bad', bags[SHOTS - 1], records[SHOTS - 1])[kind]
    out = run_cli('calibrate', *bags[:13], log, '--fit', 'map', '--folds', 2, '--output',
                  tmp_path / 'out', '--json')
    assert out.returncode == 0 and 'Traceback' not in out.stderr, out.stderr
    result = json.loads(out.stdout)
    assert result['shots'] == 13 and result['logs'] == 13 + len(expected)
    assert set(result['skipped']) == set(map(str, expected)), result['skipped']
    for path, why in expected.items():
        assert why in result['skipped'][str(path)]
        assert f'skipped {path}: {result["skipped"][str(path)]}' in out.stderr
    assert len(out.stderr.strip().splitlines()) == len(expected)
    assert sorted(p.name for p in (tmp_path / 'out').iterdir()) == [
        'calibration.json', 'calibration_velocity.png', 'static_map_calibrated.json']


def test_no_usable_log_is_one_line_and_leaves_the_output_as_it_was(logs, tmp_path, run_cli):
    bags, records, _ = logs
    bad = _bad_bags(tmp_path / 'bad', bags[SHOTS - 1], records[SHOTS - 1])
    output = tmp_path / 'out'
    output.mkdir()
    (output / 'ball_calibrated.yaml').write_text('an earlier run')
    out = run_cli('calibrate', *(log for log, _ in bad.values()), '--output', output)
    assert out.returncode == 2 and 'Traceback' not in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and 'can be read' in out.stderr
    assert [p.name for p in output.iterdir()] == ['ball_calibrated.yaml']


@pytest.mark.parametrize('output, message', [('file', 'is not a directory'),
                                             ('file/out', 'cannot write')])
def test_an_unwritable_output_is_refused_before_any_work(tmp_path, run_cli, output, message):
    # The logs do not exist: a run that reads them first says so instead.
    (tmp_path / 'file').write_text('a file')
    out = run_cli('calibrate', tmp_path / 'nowhere', '--output', tmp_path / output)
    assert out.returncode == 2 and 'Traceback' not in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and message in out.stderr, out.stderr


@pytest.mark.slow
def test_a_reused_output_ends_with_only_the_new_runs_files(logs, tmp_path, run_cli):
    output = tmp_path / 'out'
    output.mkdir()
    for name in ('static_map_calibrated.json', 'ball_calibrated.yaml', 'calibration.json'):
        (output / name).write_text('an earlier run')
    (output / 'notes.txt').write_text("not calibrate's")
    out = run_cli('calibrate', *logs[0][:13], '--fit', 'map', '--folds', 2, '--output', output)
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in output.iterdir()) == [
        'calibration.json', 'calibration_velocity.png', 'notes.txt',
        'static_map_calibrated.json']
    assert 'an earlier run' not in (output / 'static_map_calibrated.json').read_text()
    assert json.loads((output / 'calibration.json').read_text())['shots'] == 13
