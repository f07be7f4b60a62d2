"""Shot logs (turtle_kick.files.shot_log): rosbag2 (MCAP) bags written and read without ROS."""
import numpy as np
import pytest
from turtle_kick.files.shot_log import find_shots, read_shot, ShotLogError, ShotRecord, write_shot
import yaml

FIRED = 1_797_000_000_123_456_789


def record(observations: int = 25, impact=True) -> ShotRecord:
    rng = np.random.default_rng(observations)
    return ShotRecord(
        fired_at=FIRED, target=np.array([4.5, -0.1, 1.008]), left_volts=2.31, right_volts=1.97,
        lever_angle=0.123456789, capacitor_voltage=398.25, ball_offset=np.array([0.004, -0.002]),
        lever_angle_cmd=0.125, duty_cycle=0.7654321, aim_yaw=-0.0123,
        planned_state=rng.normal(size=9), path_times=np.linspace(0.0, 0.8, 7),
        path_positions=rng.normal(size=(7, 3)),
        observation_stamps=FIRED + 4_000_000 + 20_000_000 * np.arange(observations),
        observation_positions=rng.normal(size=(observations, 3)),
        impact=np.array([4.5, -0.09, 1.01]) if impact else None,
        values={'map_fingerprint': 'abc-123', 'bounces': '0'})


def test_a_shot_reads_back_as_written(tmp_path):
    written = record()
    bag = write_shot(tmp_path, written, '/robot2')
    read = read_shot(bag)
    for name in ('target', 'ball_offset', 'planned_state', 'path_positions',
                 'observation_stamps', 'observation_positions', 'impact'):
        assert np.array_equal(getattr(read, name), getattr(written, name)), name
    for name in ('fired_at', 'left_volts', 'right_volts', 'lever_angle', 'capacitor_voltage',
                 'lever_angle_cmd', 'duty_cycle', 'aim_yaw', 'values', 'frame_id'):
        assert getattr(read, name) == getattr(written, name), name
    assert np.allclose(read.path_times, written.path_times, atol=1e-9)
    assert np.allclose(read.observation_times, 0.004 + 0.02 * np.arange(25))
    assert read.inputs.tolist() == [0.7654321, 0.123456789, 0.004, -0.002, 398.25]


def test_metadata_is_a_rosbag2_v9_mcap_bag_with_absolute_topics(tmp_path):
    bag = write_shot(tmp_path, record(observations=7, impact=False), '/robot2')
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert [bag / name for name in info['relative_file_paths']] == list(bag.glob('*.mcap'))
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert topics['/robot2/kick/ball_observations']['message_count'] == 7
    assert topics['/robot2/kick/target']['topic_metadata']['type'] == \
        'geometry_msgs/msg/PointStamped'
    assert '/robot2/kick/impact' not in topics
    assert info['message_count'] == sum(t['message_count'] for t in topics.values())
    assert read_shot(bag).impact is None


def test_find_shots_takes_bags_their_files_and_directories(tmp_path):
    first = write_shot(tmp_path / 'logs', record(5))
    second = write_shot(tmp_path / 'logs', _later(record(6)))
    assert find_shots([tmp_path / 'logs']) == [first, second]
    assert find_shots([first, next(second.glob('*.mcap'))]) == [first, second]


def _later(shot: ShotRecord) -> ShotRecord:
    shot.fired_at += 1_000_000_000
    shot.observation_stamps = shot.observation_stamps + 1_000_000_000
    return shot


@pytest.mark.parametrize('make, message', [
    (lambda root: root / 'nothing', 'no such shot log'),
    (lambda root: root, 'no shot bags'),
    (lambda root: (root / 'metadata.yaml').write_text('not: a bag') and root,
     'not a readable rosbag2 shot log'),
])
def test_what_is_not_a_shot_log_is_named(tmp_path, make, message):
    path = make(tmp_path)
    with pytest.raises(ShotLogError, match=message):
        [read_shot(bag) for bag in find_shots([path])]


def test_the_shot_loggers_worker_process_writes_the_bag_with_the_planned_path(tmp_path):
    """write_logged_shot in a Worker process (kick_planner's) writes what it writes here."""
    import os
    from turtle_kick.app.planner import predicted_path, ShotPlan
    from turtle_kick.app.shot_writer import write_logged_shot
    from turtle_kick.app.worker_process import Worker
    from turtle_kick.files.config import load_section
    from turtle_kick.model.ball import Ball

    ball = load_section(Ball, 'ball', 'ball.yaml')
    plan = ShotPlan('ok', '', (4.5, 0.0, 1.008), 0, ball_state=np.array(
        [0.1, 0.0, ball.radius, 8.0, 0.0, 3.5, 0.0, -20.0, 0.0]), time_of_arrival=0.6)
    worker = Worker('test_shot_log')
    try:
        assert not worker.fallback
        assert worker.submit(os.getpid).result(timeout=60) != os.getpid()
        there = worker.submit(write_logged_shot, tmp_path / 'worker', record(), plan, ball,
                              '/robot2').result(timeout=60)
    finally:
        worker.shutdown()
    here = write_logged_shot(tmp_path / 'here', record(), plan, ball, '/robot2')
    times, states, _ = predicted_path(plan, ball)
    for bag in (read_shot(there), read_shot(here)):
        assert np.allclose(bag.path_times, times, atol=1e-9)
        assert np.array_equal(bag.path_positions, states[:, :3])
