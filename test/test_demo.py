"""
Test ``turtle-kick demo`` end to end over DDS in a short mode.

The ideal run hits every target within 2 cm, compensation beats the paper's uncompensated
planner, the PNGs are real images of the documented size, and the same seed repeats a run.
"""
import json
import math
import os
import subprocess
import sys

import matplotlib.image
import pytest
from turtle_kick.analysis import plots
from turtle_kick.cli import demo as cli_demo
from turtle_kick.demo import experiment as demo

SHOTS = 2
SEED = 3
SETTINGS = ('ideal', 'paper', 'paper-compensated')


def start_demo(output_dir, domain):
    """
    Start the demo as a user runs it, in a subprocess (it sets up DDS before rclpy loads).

    Its output goes to ``stdout.txt`` and ``stderr.txt`` beside ``output_dir``: files, not
    pipes, so that two demos side by side never wait on a full pipe.
    """
    streams = [open(output_dir.parent / f'{output_dir.name}_{name}.txt', 'w+')
               for name in ('stdout', 'stderr')]
    process = subprocess.Popen([sys.executable, '-m', 'turtle_kick', 'demo', '--shots',
                                str(SHOTS), '--seed', str(SEED), '--settings', *SETTINGS,
                                '--output-dir', str(output_dir), '--json'],
                               stdout=streams[0], stderr=streams[1], text=True,
                               env=os.environ | {'TURTLE_KICK_DEMO_DOMAIN_ID': domain})
    return process, streams


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """Two runs with the same seed, side by side, each on a DDS domain of its own."""
    domains = (os.environ['TURTLE_KICK_DEMO_DOMAIN_ID'],
               os.environ['TURTLE_KICK_TEST_SPARE_DOMAIN_ID'])
    demos = [start_demo(tmp_path_factory.mktemp(f'demo{i}'), domain)
             for i, domain in enumerate(domains)]
    results = []
    try:
        for process, (out, err) in demos:
            process.wait(timeout=300)
            out.seek(0)
            err.seek(0)
            assert process.returncode == 0, err.read()
            results.append(json.loads(out.read()))
    finally:
        for process, streams in demos:
            if process.poll() is None:      # a run that failed or hung: no orphan left behind
                process.kill()
                process.wait()
            for stream in streams:
                stream.close()
    return results


def test_ideal_run_hits_every_target_within_2_cm(runs):
    ideal = runs[0]['settings']['ideal']
    assert len(ideal['targets']) == 12 and not ideal['not_fired']
    for target in ideal['targets']:
        assert target['impacts'] == SHOTS and target['hits'] == SHOTS
        assert target['max_miss_cm'] <= 2.0, target


def test_compensation_beats_the_uncompensated_planner(runs):
    settings = runs[0]['settings']
    assert settings['paper-compensated']['mean_miss_cm'] < settings['paper']['mean_miss_cm']
    assert settings['paper']['parameters']['kick_planner']['compensate'] is False


def test_pngs_are_images_of_the_documented_size(runs):
    files = runs[0]['files']
    assert set(files) == {'impacts_ideal', 'impacts_paper', 'impacts_paper-compensated',
                          'trajectory', 'summary'}
    for key, path in files.items():
        assert os.path.getsize(path) > 0
        if key == 'summary':
            assert json.loads(open(path).read())['settings'].keys() == set(SETTINGS)
            continue
        image = matplotlib.image.imread(path)
        width, height = plots.pixel_size('trajectory' if key == 'trajectory' else 'impacts')
        assert image.shape[:2] == (height, width), key
        assert image[..., :3].std() > 0.01, key


def test_the_same_seed_repeats_the_numbers(runs):
    # The seeded draws repeat exactly; the fire's instant does not (real time over DDS): the
    # lever still settles and the capacitor still recharges, exponentially, so the duty cycle
    # re-solved for their readings varies by up to ~2e-4 (seen on an idle machine).
    first, second = (run['settings'] for run in runs)
    for name in SETTINGS:
        for a, b in zip(first[name]['targets'], second[name]['targets']):
            assert b['duty_cycles'] == pytest.approx(a['duty_cycles'], abs=1e-3)
            assert ([p is None for p in b['impact_points']]
                    == [p is None for p in a['impact_points']])
            for p, q in zip(a['impact_points'], b['impact_points']):
                assert q == (None if p is None else pytest.approx(p, abs=2e-3))
            assert b['hits'] == a['hits']


def test_summary_table_and_text(runs):
    table = runs[0]['table'].splitlines()
    assert len(table) == 2 + 12 and 'paper-compensated: hits' in table[0]
    text = cli_demo.summary_text(runs[0])
    assert runs[0]['table'] in text and all(path in text for path in runs[0]['files'].values())


@pytest.mark.parametrize('args, message', [
    (('--shots', '0'), '--shots'),
    (('--settings', 'noisy'), 'invalid choice'),
    (('--settings', 'ideal', 'ideal'), 'twice'),
    (('--settings', 'on-the-move', 'on-the-move-arc-2'), 'twice'),
    (('--bounces', '3'), 'invalid choice'),
    (('--output-dir', __file__), 'not a directory'),
])
def test_bad_options_are_one_line_exit_2(run_cli, args, message):
    out = run_cli('demo', *args)
    assert out.returncode == 2 and message in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and 'Traceback' not in out.stderr


def test_on_the_move_is_each_motion_with_and_without_the_odometry():
    names = demo.GROUPS['on-the-move']
    assert len(names) == 2 * len(demo.MOTIONS) == 12
    for motion, (vx, vy, omega) in demo.MOTIONS.items():
        for name, odometry in ((f'on-the-move-{motion}', True),
                               (f'on-the-move-{motion}-standing', False)):
            setting = demo.SETTINGS[name]
            assert setting.planner['use_odometry'] is odometry and setting.sim['drive']
            assert (setting.sim['twist_x'], setting.sim['twist_y'], setting.sim['twist_yaw']) == (
                vx, vy, omega)
    assert max(abs(omega) for *_, omega in demo.MOTIONS.values()) == 2.0
    fastest = max(math.hypot(vx, vy) for vx, vy, _ in demo.MOTIONS.values())
    assert fastest == pytest.approx(3.0, abs=0.01)


def test_dds_stays_on_this_machine_and_on_a_domain_of_its_own(monkeypatch):
    monkeypatch.delenv('ROS_AUTOMATIC_DISCOVERY_RANGE', raising=False)
    monkeypatch.delenv('TURTLE_KICK_DEMO_DOMAIN_ID', raising=False)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    monkeypatch.delenv('ROS_LOG_DIR', raising=False)
    log_dir = demo.isolate_dds()
    try:
        assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
        assert os.environ['ROS_DOMAIN_ID'] != str(1 + os.getpid() % 100)
        assert 0 <= int(os.environ['ROS_DOMAIN_ID']) <= 101
        assert log_dir.is_dir() and os.environ['ROS_LOG_DIR'] == str(log_dir)
    finally:
        log_dir.rmdir()
    monkeypatch.setenv('TURTLE_KICK_DEMO_DOMAIN_ID', '77')     # given: taken as it is
    monkeypatch.setenv('ROS_LOG_DIR', str(log_dir.parent))
    assert demo.isolate_dds() is None and os.environ['ROS_DOMAIN_ID'] == '77'


def test_every_fired_shot_is_logged_to_a_bag(runs):
    from turtle_kick.files.shot_log import find_shots, read_shot
    shots = os.path.join(os.path.dirname(runs[0]['files']['summary']), 'shots')
    for name in SETTINGS:
        fired = sum(t['impacts'] for t in runs[0]['settings'][name]['targets'])
        bags = find_shots([os.path.join(shots, name)])
        assert len(bags) == fired == 12 * SHOTS
        record = read_shot(bags[0])
        assert record.observation_times.size > 0 and record.impact is not None
