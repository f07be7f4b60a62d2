"""
Shot logs to a calibrated robot, over real DDS, against kicker_sim's truth robot.

World: kicker_sim with ``config/robot_truth_example.yaml`` (a robot that differs from the
planner's model). kick_planner, with the model's map, logs 40 shots to bags; the bags are read
back with rosbags and, independently, with the ``mcap`` reader; ``turtle-kick calibrate`` on 30
of them must halve the initial-velocity error on the other 10 (against the sim's true q0,
which the calibration never sees); and kick_planner with the calibrated map must hit the
paper's 12 targets within 3 cm where the model's map misses by more. Two such robots (the same
truth) shoot side by side, half of the shots each: the time of one.
"""
from __future__ import annotations

import json
from pathlib import Path
import shutil
import struct
import tempfile

import numpy as np
import pytest
from ros_harness import (
    FAST_PLANNER, FAST_SIM, PAPER_TARGETS, RosTestNode, shoot_each, start, stop_all,
    wait_ready,
)
from turtle_kick.cli import main as cli_main
from turtle_kick.files.config import config_dir
from turtle_kick.files.shot_log import find_shots, read_shot, TOPICS
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.map.inversion import rotate
from turtle_kick.nodes import topics

pytest.importorskip('mcap')
TRUTH = config_dir() / 'robot_truth_example.yaml'
#: The two robots; the first logs the first half of the shots, the second the rest.
NAMESPACES = ('/calibration_a', '/calibration_b')
SHOTS, TRAIN = 40, 30
HIT = 0.03   # m
# Generous timeouts: on a loaded machine (the whole suite beside other checkouts' suites) the
# lever check and the sensor streams can lag by more than the shipped 1 s and 0.2 s.
PLANNER = {**FAST_PLANNER, 'shot_log_window': 1.0, 'cooldown': 0.9, 'settle_timeout': 5.0,
           'max_sensor_age': 1.0}


def _targets(seed: int = 12):
    """Yield the paper's 12 targets and random ones over the same region, shuffled, then more."""
    rng = np.random.default_rng(seed)

    def random_targets(count):
        return [(float(x), float(y), float(z)) for x, y, z in zip(
            rng.uniform(3.5, 6.5, count), rng.uniform(-0.3, 0.3, count),
            rng.uniform(0.55, 1.5, count))]
    targets = PAPER_TARGETS + random_targets(SHOTS - 12)
    yield from (targets[i] for i in rng.permutation(SHOTS))
    yield from random_targets(SHOTS)    # spares for random targets the planner cannot reach


def _log_shots(ros) -> dict:
    """
    Shoot until each robot has fired half of SHOTS, side by side.

    Returns {namespace: {target: impact}} of the fired ones, each in firing order.
    """
    targets, refused = _targets(), {}
    fired = {namespace: {} for namespace in NAMESPACES}
    while wanting := [n for n in NAMESPACES if len(fired[n]) < SHOTS // 2]:
        aimed = {namespace: next(targets) for namespace in wanting}
        for namespace, outcome in shoot_each(ros, aimed).items():
            if isinstance(outcome, np.ndarray):
                fired[namespace][aimed[namespace]] = outcome
            else:
                refused[aimed[namespace]] = outcome
    print(f'not fired (model map): {refused}')
    assert all(any(t in shots for shots in fired.values()) for t in PAPER_TARGETS), refused
    return fired


def _misses(impacts: dict) -> dict:
    return {t: (float(np.linalg.norm(r - t)) if isinstance(r, np.ndarray) else np.inf)
            for t, r in impacts.items()}


def _connect(ros, namespace, logged: bool = False) -> None:
    """
    Wait until both nodes take targets and the planner answers with fresh sensors.

    ``logged``: and until the graph holds the camera's publisher and the shot log's
    subscription of the observations: their stream is volatile, and a fresh-clone CI run
    logged its first shot without a single frame (the subscription had not matched yet).
    """
    ros.handshake(namespace, sensors=True)
    ros.wait_for_subscribers(namespace, topics.TARGET, 2)
    ros.wait_for_publishers(namespace, topics.IMPACT)
    ros.wait_for_publishers(namespace, topics.DUTY_CYCLE_CMD)
    observations = f'{namespace}/{topics.BALL_OBSERVATIONS}'
    if logged:
        ros.wait_until(lambda: ros.node.count_publishers(observations) >= 1
                       and ros.node.count_subscribers(observations) >= 1,
                       f'the camera and the shot log on {observations}')


def _true_launch(ros, namespace) -> list:
    """Return the sim's true launch velocity and spin (6 each), in firing order."""
    return [np.array([*(getattr(m.twist.linear, a) for a in 'xyz'),
                      *(getattr(m.twist.angular, a) for a in 'xyz')])
            for m in ros.received(namespace, topics.BALL_VELOCITY)]


@pytest.fixture(scope='module')
def world():
    """Log 40 shots with the model's map, calibrate on 30, shoot the paper's 12 calibrated."""
    if not TRUTH.is_file():
        pytest.skip(f'no truth robot {TRUTH}')
    # Not tmp_path_factory: pytest sessions of other checkouts prune its numbered directories.
    scratch = Path(tempfile.mkdtemp(prefix='turtle_kick_calibration_'))
    logs = {namespace: scratch / 'shot_logs' / namespace.strip('/') for namespace in NAMESPACES}
    output = scratch / 'calibration'
    ros = RosTestNode('calibration_test')
    sims, planners = {}, {}
    try:
        for namespace in NAMESPACES:
            sims[namespace] = start('kicker_sim', namespace, **FAST_SIM, robot_file=str(TRUTH))
            planners[namespace] = start('kick_planner', namespace, **PLANNER,
                                        shot_log_dir=str(logs[namespace]))
        wait_ready([*sims.values(), *planners.values()], ros)
        for namespace in NAMESPACES:
            ros.record(namespace, topics.IMPACT, topics.BALL_VELOCITY)
            _connect(ros, namespace, logged=True)
        before = _log_shots(ros)
        bags, truth = [], []
        for namespace in NAMESPACES:
            assert planners[namespace].stop() == 0
            ros.wait_until(lambda n=namespace: len(find_shots([logs[n]])) == SHOTS // 2,
                           f'{SHOTS // 2} shot bags in {namespace}', 30.0)
            bags += find_shots([logs[namespace]])
            truth += _true_launch(ros, namespace)
        assert len(truth) == SHOTS, 'every target must fire once'
        # The ball the world flies (FAST_SIM's ball_file) is the one the flights are fitted with.
        code = cli_main(['calibrate', *map(str, bags[:TRAIN]), '--fit', 'map',
                         '--ball-config', FAST_SIM['ball_file'], '--output', str(output),
                         '--json'])
        assert code == 0
        calibrated = output / 'static_map_calibrated.json'
        heard = {namespace: len(sim.log()) for namespace, sim in sims.items()}
        for namespace in NAMESPACES:
            planners[namespace] = start('kick_planner', namespace, **PLANNER,
                                        map_file=str(calibrated))
        for namespace in NAMESPACES:
            planners[namespace].wait_ready()
            sims[namespace].wait_commanded(after=heard[namespace])
            _connect(ros, namespace)
        after = {}
        for pair in zip(PAPER_TARGETS[0::2], PAPER_TARGETS[1::2]):
            aimed = dict(zip(NAMESPACES, pair))
            after.update({aimed[n]: outcome for n, outcome in shoot_each(ros, aimed).items()})
        fired = {t: r for shots in before.values() for t, r in shots.items()}
        yield {'bags': bags, 'truth': truth, 'output': output, 'calibrated': calibrated,
               'before': _misses({t: fired[t] for t in PAPER_TARGETS}),
               'after': _misses(after)}
    finally:
        ros.close()
        stop_all([*sims.values(), *planners.values()])
        shutil.rmtree(scratch, ignore_errors=True)


def test_one_bag_per_shot_with_its_observations(world):
    records = [read_shot(bag) for bag in world['bags']]
    assert len(records) == SHOTS
    for record in records:
        # 0.2 s of 50 Hz frames at least (a loaded machine can deliver late frames after the
        # window has closed: the estimator copes with a short track or refuses it).
        assert record.observation_times.size >= 10, record.path
        assert np.all(np.diff(record.observation_times) > 0)
        assert 0.0 <= record.duty_cycle <= 1.0 and record.impact is not None
        assert record.values['map_fingerprint'] == load_checked_map()[0].fingerprint


def _cdr_string(data: bytes, at: int) -> tuple[str, int]:
    (length,) = struct.unpack_from('<I', data, at)
    return data[at + 4:at + 4 + length - 1].decode(), at + 4 + length


def _point_stamped(data: bytes):
    """Decode a CDR geometry_msgs/PointStamped by hand (little endian, 4-byte header)."""
    assert data[:2] == b'\x00\x01'                       # CDR_LE
    body = data[4:]
    sec, nanosec = struct.unpack_from('<iI', body, 0)
    frame, end = _cdr_string(body, 8)
    end += -end % 8
    return sec * 10 ** 9 + nanosec, frame, np.array(struct.unpack_from('<3d', body, end))


def test_bags_read_back_the_same_with_the_mcap_reader(world):
    from mcap.reader import make_reader
    for bag in world['bags'][:5]:
        record = read_shot(bag)
        (file,) = bag.glob('*.mcap')
        counts, observations = {}, []
        with open(file, 'rb') as stream:
            reader = make_reader(stream)
            channels = {c.topic: reader.get_summary().schemas[c.schema_id].name
                        for c in reader.get_summary().channels.values()}
            for _, channel, message in reader.iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if channel.topic.endswith('kick/ball_observations'):
                    observations.append(_point_stamped(message.data))
                if channel.topic.endswith('kicker/duty_cycle_cmd'):
                    assert struct.unpack_from('<d', message.data, 4)[0] == record.duty_cycle
                if channel.topic.endswith('kick/target'):
                    assert np.array_equal(_point_stamped(message.data)[2], record.target)
        namespace = NAMESPACES[0]                      # the first bags are the first robot's
        assert {topic: kind.replace('/msg/', '/') for topic, kind in channels.items()} == {
            f'{namespace}/{name}': kind.replace('/msg/', '/') for name, kind in TOPICS.items()}
        assert counts[f'{namespace}/kick/ball_observations'] == record.observation_times.size
        stamps = np.array([o[0] for o in sorted(observations, key=lambda o: o[0])])
        assert np.array_equal(stamps, record.observation_stamps)
        assert np.array_equal(np.array([o[2] for o in sorted(observations, key=lambda o: o[0])]),
                              record.observation_positions)


def test_calibration_halves_the_held_out_initial_velocity_error(world):
    base, _ = load_checked_map()
    corrected, _ = load_checked_map(world['calibrated'])
    report = json.loads((world['output'] / 'calibration.json').read_text())
    assert report['logs'] == TRAIN and report['shots'] >= TRAIN - 3, report['skipped']
    assert report['map']['base_fingerprint'] == base.fingerprint
    errors = {'before': [], 'after': []}
    for bag, true_q0 in zip(world['bags'][TRAIN:], world['truth'][TRAIN:]):
        record = read_shot(bag)
        true_velocity = rotate(np.r_[np.zeros(3), true_q0], -record.aim_yaw)[3:6]
        for name, static_map in (('before', base), ('after', corrected)):
            errors[name].append(np.linalg.norm(static_map.predict(record.inputs)[3:6]
                                               - true_velocity))
    before, after = np.mean(errors['before']), np.mean(errors['after'])
    print(f'held-out initial-velocity error vs the truth: {100 * before:.2f} cm/s -> '
          f'{100 * after:.2f} cm/s')
    assert after <= 0.5 * before
    assert (world['output'] / 'calibration_velocity.png').stat().st_size > 10_000


def test_the_calibrated_map_hits_the_paper_targets(world):
    def text(misses):
        return ', '.join(f'{x:g}/{z:g}: {1000 * m:.0f}' for (x, _, z), m in misses.items())
    print(f'misses [mm], model map: {text(world["before"])}')
    print(f'misses [mm], calibrated: {text(world["after"])}')
    assert max(world['before'].values()) > HIT
    assert max(world['after'].values()) <= HIT, text(world['after'])
