"""
kick_planner learning over real DDS against a truth robot that differs from its model.

kicker_sim flies a robot whose coil is weaker than the planner's model (resistance 2.2 instead
of 2.0 ohm) and weakens further over the shots (``coil_drift``), with the paper's ball (no
air). The test plays the robot's camera (kicker_sim's own is off): from each shot's true path
(``kick/ball_path``) it publishes noisy, seeded ``kick/ball_observations`` stamped with their
capture times, so that it can also show a track of NaNs and one of another flight.
"""
import json
import re

from geometry_msgs.msg import PointStamped
import numpy as np
import pytest
from ros_harness import (
    decision_after, FAST_SIM, LOAD_TOLERANT, phase_is, RosTestNode, start, status_of, stop_all,
    target,
)
from turtle_kick.files.config import config_dir
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.map.online_correction import OnlineCorrection
from turtle_kick.nodes import topics

LEARN, PLAIN = '/learn', '/plain'
TARGETS = [(x, 0.0, z) for x in (3.5, 4.5, 5.5, 6.5) for z in (0.551, 1.008, 1.510)]
#: The paper's world and model (no air: the flight estimate takes ~35 ms, plans ~1 ms), as the
#: other ROS-contract tests; learning in air is test_learning's and the demo's.
PLANNER = {'cooldown': 1.3, 'settle_timeout': 1.0, 'learn_window': 1.0,
           'ball_file': 'ball_paper.yaml', **LOAD_TOLERANT}
SIM = FAST_SIM | {'coil_drift': -0.0005, 'observation_rate': 0.0}   # the test is the camera
RECORDED = (topics.STATUS, topics.DUTY_CYCLE_CMD, topics.IMPACT, topics.BALL_PATH)


def truth_robot(directory):
    text = (config_dir() / 'robot.yaml').read_text()
    assert 'resistance: {value: 2.0,' in text
    path = directory / 'robot_truth.yaml'
    path.write_text(text.replace('resistance: {value: 2.0,', 'resistance: {value: 2.2,'))
    return path


class Camera:
    """Noisy observations of each true path, published after the shot (seeded)."""

    def __init__(self, ros, seed=0):
        self.ros, self.rng = ros, np.random.default_rng(seed)

    def observe(self, namespace, path, shift=1.0, nan=False, frame='base_link'):
        for i, pose in enumerate(path.poses[1::2]):
            p = pose.pose.position
            xyz = np.array([p.x * shift, p.y, p.z]) + self.rng.normal(0.0, 0.015, 3)
            if nan and i % 3 == 0:
                xyz[1] = np.nan
            message = PointStamped()
            message.header = pose.header
            message.header.frame_id = frame
            message.point.x, message.point.y, message.point.z = (float(v) for v in xyz)
            self.ros.publish(namespace, topics.BALL_OBSERVATIONS, message)


def shots(ros, camera, namespaces, xyz, **observe):
    """
    Fire at xyz in every namespace at once, show each the camera's track (in that order).

    Returns {namespace: (miss or None, learning status or the decision that did not fire)}.
    """
    marks = {n: (ros.count(n, topics.STATUS), ros.count(n, topics.BALL_PATH),
                 ros.count(n, topics.IMPACT)) for n in namespaces}
    for namespace in namespaces:
        ros.publish(namespace, topics.TARGET, target(xyz))
    results = {}
    for namespace in namespaces:
        decision = decision_after(ros, namespace, marks[namespace][0])
        if status_of(decision)['phase'] != 'fired':
            results[namespace] = (None, decision)
    fired = [n for n in namespaces if n not in results]
    for namespace in fired:
        path = ros.wait_for(namespace, topics.BALL_PATH, start=marks[namespace][1])[0]
        camera.observe(namespace, path, **observe)
    for namespace in fired:
        statuses, _, impacts = marks[namespace]
        impact = ros.wait_for(namespace, topics.IMPACT, start=impacts)[0].point
        learned = None
        if namespace == LEARN:
            learned = ros.wait_for(namespace, topics.STATUS, phase_is('learned'),
                                   start=statuses)[0]
        ros.wait_for(namespace, topics.STATUS, phase_is('ready'), start=statuses, timeout=30)
        miss = float(np.linalg.norm(np.array([impact.x, impact.y, impact.z]) - xyz))
        results[namespace] = (miss, learned)
    return results


def shot(ros, camera, namespace, xyz, **observe):
    """Fire at xyz, show the camera's track; return (miss or None, learning status or None)."""
    return shots(ros, camera, (namespace,), xyz, **observe)[namespace]


@pytest.fixture(scope='module')
def world(tmp_path_factory):
    directory = tmp_path_factory.mktemp('learning')
    robot = truth_robot(directory)
    correction = directory / 'correction.json'
    processes = {}

    def launch(namespace, learn):
        sim = processes[(namespace, 'kicker_sim')]
        heard = len(sim.log())
        processes[(namespace, 'kick_planner')] = start(
            'kick_planner', namespace, **PLANNER, learn=learn, correction_file=str(correction))
        processes[(namespace, 'kick_planner')].wait_ready()
        sim.wait_commanded(after=heard)

    for namespace in (LEARN, PLAIN):
        processes[(namespace, 'kicker_sim')] = start('kicker_sim', namespace, **SIM,
                                                     robot_file=str(robot))
        processes[(namespace, 'kicker_sim')].wait_ready()
        launch(namespace, namespace == LEARN)
    ros = RosTestNode('learning_test')
    try:
        for namespace in (LEARN, PLAIN):       # kicker_sim puts its plate through our targets
            ros.publisher(namespace, topics.TARGET)
            processes[(namespace, 'kicker_sim')].wait_commanded(commands=(topics.TARGET,))
            ros.record(namespace, *RECORDED)
            ros.handshake(namespace, sensors=True)
            ros.wait_for_publishers(namespace, topics.IMPACT)
        ros.wait_for_subscribers(LEARN, topics.BALL_OBSERVATIONS)
        yield ros, Camera(ros), processes, launch, correction
    finally:
        ros.close()
        codes = stop_all(list(processes.values()))
    assert set(codes.values()) == {0}, codes


def test_learning_makes_the_last_10_of_40_shots_3_times_better_and_survives_a_restart(world):
    ros, camera, processes, launch, correction = world
    misses = {LEARN: [], PLAIN: []}
    for i in range(40):                       # the two robots shoot side by side
        for namespace, (miss, learned) in shots(ros, camera, (LEARN, PLAIN),
                                                TARGETS[i % 12]).items():
            misses[namespace].append(miss)
            if learned is not None:
                assert 'shots' in status_of(learned)['correction']
    learn, plain = (np.array(misses[n], dtype=float) for n in (LEARN, PLAIN))
    print(f'last 10 of 40: learning {100 * np.mean(learn[-10:]):.1f} cm, '
          f'without {100 * np.mean(plain[-10:]):.1f} cm')
    assert np.mean(learn[-10:]) * 3 <= np.mean(plain[-10:])
    # restart: the planner saves on shutdown and loads at start
    assert stop_all([processes.pop((LEARN, 'kick_planner'))]) != {}
    saved = json.loads(correction.read_text())
    assert saved['shots'] >= 30
    launch(LEARN, True)
    ros.handshake(LEARN, sensors=True)
    first, _ = shot(ros, camera, LEARN, TARGETS[40 % 12])
    assert first is not None and first <= max(2 * np.mean(learn[-10:]), 0.03)


def test_nan_observations_and_an_outlier_track_do_not_update_it_and_the_node_lives(world):
    ros, camera, *_ = world
    for xyz in TARGETS[:2]:       # alone, the first shots learn that the truth is off the map
        shot(ros, camera, LEARN, xyz)
    miss, learned = shot(ros, camera, LEARN, TARGETS[3], nan=True)
    assert miss is not None and status_of(learned)['status'] == 'learned'
    miss, learned = shot(ros, camera, LEARN, TARGETS[4], shift=1.3)
    assert status_of(learned)['status'] == 'not_learned'
    assert 'outlier' in learned.message
    miss, learned = shot(ros, camera, LEARN, TARGETS[5])
    assert miss is not None and miss < 0.05


def test_observations_in_another_frame_are_not_learned_from_and_the_status_says_why(world):
    ros, camera, *_ = world
    miss, learned = shot(ros, camera, LEARN, TARGETS[6], frame='map')
    assert miss is not None and status_of(learned)['status'] == 'not_learned'
    found = re.search(r"0 points over .*; dropped (\d+) in frame 'map' \(expected "
                      r"'base_link'\): shot not used", learned.message)
    assert found and int(found[1]) >= 15, learned.message


@pytest.mark.parametrize('edit', ['edited', 'another_map'])
def test_a_correction_it_cannot_use_is_refused_with_a_warning_and_kept_aside(world, edit):
    """A hand-edited file (4 m/s slower) or one of another map: not loaded, not overwritten."""
    ros, camera, processes, launch, correction = world
    stop_all([processes.pop((LEARN, 'kick_planner'))])
    static_map, _ = load_checked_map(ball_file=PLANNER['ball_file'])
    data = OnlineCorrection.for_map(static_map).to_dict()
    if edit == 'edited':
        vx = data['settings']['components'].index('vx')
        data['theta'][vx] = [-4.0, 0.0, 0.0]
    else:
        data['fingerprint'] = 'another-map'
    correction.write_text(json.dumps(data))
    launch(LEARN, True)
    planner = processes[(LEARN, 'kick_planner')]
    assert 'starting a new correction' in planner.log()
    assert ('checksum' if edit == 'edited' else 'another-map') in planner.log()
    aside = list(correction.parent.glob('correction.unused-*.json'))
    assert aside and any(json.loads(a.read_text()) == data for a in aside)
    ros.handshake(LEARN, sensors=True)
    ros.wait_for_subscribers(LEARN, topics.BALL_OBSERVATIONS)
    miss, decision = shot(ros, camera, LEARN, (6.5, 0.0, 1.51))
    assert miss is not None, decision.message          # the map alone, as fresh
    for path in aside:
        path.unlink()


def test_learning_is_on_by_default_and_keeps_one_correction_per_map_under_ros_home(
        monkeypatch, tmp_path):
    """Check the shipped default (learn on) and where a correction lives when no file is named."""
    from turtle_kick.nodes.shot_learning import default_correction_path, PARAMETERS

    assert {param.name: param.default for param in PARAMETERS}['learn'] is True
    monkeypatch.setenv('ROS_HOME', str(tmp_path))
    one, other = default_correction_path('map-a'), default_correction_path('map-b')
    assert one.parent == tmp_path / 'turtle_kick' and one != other
    assert default_correction_path('map-a') == one
