"""
Test a match over real DDS: kick_planner, kicker_sim and opponents_sim shoot at a defended goal.

opponents_sim publishes the keeper and a defender; a goal request fires once and opponents_sim
names the shot's outcome on kick/outcome from kicker_sim's true flight. The world is the
planner's own model (the paper's ball, no air: FAST_PLANNER, FAST_SIM), the keeper a truth keeper
that differs from the chooser's envelope (it runs for the ball): the test is the wiring, and
that a shot the chooser gives a high chance scores.
"""
import math
import time

import pytest
from ros_harness import (
    FAST_PLANNER, FAST_SIM, LOAD_TOLERANT, phase_is, RosTestNode, start, status_of, stop_all,
    TIMEOUT, wait_ready, WARN,
)
from test_nodes_goal import goal_request, wait_until_the_planner_sees_the_keeper
from turtle_kick.model.shooting.goal import OUTCOMES
from turtle_kick.nodes import topics

NS = '/match'
GOAL = (5.5, 0.0)
OPPONENTS = {'goal_x': GOAL[0], 'goal_y': GOAL[1], 'goal_yaw': math.pi,
             'keeper_behaviour': 'following', 'defenders': '3.0,0.8',
             'ball_file': 'ball_paper.yaml'}


@pytest.fixture(scope='module')
def match():
    processes, ros = [], RosTestNode('match_test')
    try:
        # Started inside the try: one that cannot start must not leave the others running.
        for node, parameters in (('kick_planner', {**FAST_PLANNER, **LOAD_TOLERANT}),
                                 ('kicker_sim', FAST_SIM), ('opponents_sim', OPPONENTS)):
            processes.append(start(node, NS, **parameters))
        wait_ready(processes, ros)
        ros.record(NS, topics.STATUS, topics.DUTY_CYCLE_CMD, topics.OUTCOME, topics.KEEPER,
                   topics.GOAL_MARKERS)
        ros.handshake(NS, sensors=True)
        ros.wait_for_subscribers(NS, topics.GOAL)
        ros.wait_for(NS, topics.KEEPER, count=5)
        ros.wait_for_publishers(NS, topics.OUTCOME)
        wait_until_the_planner_sees_the_keeper(ros, NS)
        yield ros
    finally:
        ros.close()
        codes = stop_all(processes)
    assert set(codes.values()) == {0}, codes


def test_a_goal_request_fires_once_and_opponents_sim_names_the_outcome(match):
    ros = match
    duty = ros.count(NS, topics.DUTY_CYCLE_CMD)
    statuses, outcomes = ros.count(NS, topics.STATUS), ros.count(NS, topics.OUTCOME)
    deadline = time.monotonic() + TIMEOUT
    while True:     # not ready (WARN: the planner has not seen the keeper yet): send again
        start = ros.count(NS, topics.STATUS)
        ros.publish(NS, topics.GOAL, goal_request(*GOAL))
        decision = ros.wait_for(NS, topics.STATUS, phase_is('fired', 'rejected', 'aborted'),
                                start)[0]
        if decision.level != WARN or time.monotonic() > deadline:
            break
    values = status_of(decision)
    assert values['phase'] == 'fired', decision.message
    outcome = ros.wait_for(NS, topics.OUTCOME, start=outcomes)[0].data
    print(f'goal request: chance {values["chance"]}, {values["branch"]}, outcome {outcome}')
    assert outcome in OUTCOMES
    if float(values['chance']) >= 0.9:
        assert outcome == 'goal', (outcome, values)
    ros.wait_for(NS, topics.STATUS, phase_is('ready'), statuses)
    assert ros.count(NS, topics.DUTY_CYCLE_CMD) == duty + 1
    assert ros.count(NS, topics.OUTCOME) == outcomes + 1
