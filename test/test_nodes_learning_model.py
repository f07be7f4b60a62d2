"""
Learning never makes a right model worse: world = model over real DDS, learning on and off.

kicker_sim and kick_planner run with their shipped files (the ball in air on turf in both, the
simulated robot = the planner's robot.yaml: the world is the planner's model, so this measures
consistency, and what learning does to it), kicker_sim's own camera on (50 Hz, 1.5 cm), each
seed a fresh correction file. The paper's 12 targets in turn, three seeds (three pairs of
robots side by side): with learning the mean miss at most 1.1 times and the worst at most 1.2
times that without.
"""
import numpy as np
import pytest
from ros_harness import (
    decision_after, LOAD_TOLERANT, phase_is, RosTestNode, start, status_of, stop_all, target,
    wait_ready,
)
from turtle_kick.nodes import topics

LEARN, PLAIN = '/model_learn', '/model_plain'     # one pair of robots per seed, side by side
TARGETS = [(x, 0.0, z) for x in (3.5, 4.5, 5.5, 6.5) for z in (0.551, 1.008, 1.510)]
SEEDS = (0, 1, 2)
#: A fast recharge (0.1 s) and an instant lever: the lever angle at the fire, and so the shot,
#: does not depend on when the fire comes, so that both planners meet the same world shot for
#: shot and the difference is learning's alone. The planner's cooldown (2 s) leaves the
#: learning window (1.2 s) time to apply each shot before the next, as on a robot.
SIM = {'recharge_time_constant': 0.1, 'lever_time_constant': 0.0}
RECORDED = (topics.STATUS, topics.IMPACT)


def volley(ros, namespaces):
    """Fire at every target in turn in all namespaces at once; return their misses [m]."""
    misses = {n: [] for n in namespaces}
    for xyz in TARGETS:
        marks = {n: (ros.count(n, topics.STATUS), ros.count(n, topics.IMPACT))
                 for n in namespaces}
        for n in namespaces:
            ros.publish(n, topics.TARGET, target(xyz))
        for n in namespaces:
            statuses, impacts = marks[n]
            decision = decision_after(ros, n, statuses)
            assert status_of(decision)['phase'] == 'fired', decision.message
            point = ros.wait_for(n, topics.IMPACT, start=impacts)[0].point
            misses[n].append(float(np.linalg.norm(np.array([point.x, point.y, point.z])
                                                  - xyz)))
        for n in namespaces:
            ros.wait_for(n, topics.STATUS, phase_is('ready'), start=marks[n][0], timeout=30)
    return misses


def pair(seed):
    """Return the namespaces of the learning and the plain robot of one seed."""
    return f'{LEARN}_{seed}', f'{PLAIN}_{seed}'


@pytest.fixture(scope='module')
def ros():
    node = RosTestNode('learning_model_test')
    for seed in SEEDS:
        for namespace in pair(seed):
            node.record(namespace, *RECORDED)
    yield node
    node.close()


def test_learning_on_a_right_model_is_not_worse_than_without(ros, tmp_path):
    processes = []
    try:
        for seed in SEEDS:
            for namespace in pair(seed):
                processes.append(start('kicker_sim', namespace, **SIM, seed=seed))
                processes.append(start(
                    'kick_planner', namespace, **LOAD_TOLERANT, learn=namespace.startswith(LEARN),
                    correction_file=str(tmp_path / f'correction_{seed}.json')))
        wait_ready(processes, ros)
        for seed in SEEDS:
            for namespace in pair(seed):
                ros.handshake(namespace, sensors=True)
                ros.wait_for_publishers(namespace, topics.IMPACT)
            ros.wait_for_subscribers(pair(seed)[0], topics.BALL_OBSERVATIONS)
        shot = volley(ros, [n for seed in SEEDS for n in pair(seed)])
    finally:
        codes = stop_all(processes)
    assert set(codes.values()) == {0}, codes
    misses = {kind: [m for seed in SEEDS for m in shot[pair(seed)[i]]]
              for i, kind in enumerate((LEARN, PLAIN))}
    learned = [status_of(m)['status'] for seed in SEEDS
               for m in ros.received(pair(seed)[0], topics.STATUS)
               if status_of(m).get('phase') == 'learned']
    applied = learned.count('learned')
    learn, plain = (np.array(misses[n]) for n in (LEARN, PLAIN))
    print('misses [mm], learning:', np.round(1000 * learn, 1).tolist())
    print('misses [mm], without:', np.round(1000 * plain, 1).tolist())
    print(f'world = model, {len(learn)} shots: learning mean {100 * learn.mean():.2f} cm, worst '
          f'{100 * learn.max():.2f} cm; without mean {100 * plain.mean():.2f} cm, worst '
          f'{100 * plain.max():.2f} cm; {applied} shots learned')
    assert applied >= len(SEEDS) * len(TARGETS) // 2          # it did learn from the shots
    assert learn.mean() <= 1.1 * plain.mean()
    assert learn.max() <= 1.2 * plain.max()
