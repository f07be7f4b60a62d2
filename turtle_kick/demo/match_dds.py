"""
A short run of the ``match`` demo over DDS: kick_planner, kicker_sim and opponents_sim.

The same scenarios as :mod:`turtle_kick.demo.match` (``draw_scenario``) and the same world
(the truth robot, air on turf, the capacitor 2 % low +- 2 %), played by the nodes: kick_planner
runs throughout (air model, no learning); per scenario kicker_sim and opponents_sim start with
the scenario's goal, keeper behaviour and defenders (kicker_sim afresh, so that no plate of an
earlier ``kick/target`` cuts the next ball path short). Each scenario is shot ``score`` first
(``kick/goal``), then ``centre`` and ``free-interval`` (``kick/target``; the free interval from
the latest ``kick/keeper`` reading); opponents_sim names each outcome on ``kick/outcome``. Its
keeper draws per shot, so unlike the ROS-free run the strategies do not see the same keeper.
``python -m turtle_kick.demo.match_dds --scenarios 6``.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

from turtle_kick.demo.experiment import isolate_dds

TIMEOUT = 30.0
#: The nodes' demo timing: an instant lever, a quick recharge and cooldown.
PLANNER = {'ball_file': 'ball.yaml', 'learn': False, 'cooldown': 0.05, 'settle_time': 0.02,
           'check_rate': 500.0, 'min_chance': 0.0}
SIM = {'robot_file': 'robot_truth_example.yaml', 'ball_file': 'ball.yaml',
       'lever_time_constant': 0.0, 'recharge_time_constant': 0.002,
       'capacitor_voltage_error': -0.02, 'capacitor_spread': 0.02}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='python -m turtle_kick.demo.match_dds',
                                     description=__doc__.splitlines()[1])
    parser.add_argument('--scenarios', type=int, default=6)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    if args.scenarios < 1:
        sys.stderr.write('--scenarios must be at least 1\n')
        return 2
    isolate_dds()
    from diagnostic_msgs.msg import DiagnosticStatus
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import Header
    from turtle_kick.demo.client import DemoClient, RETRY_PAUSE
    from turtle_kick.demo.match import (
        BASELINE_HEIGHT, draw_scenario, free_interval_target, Match, Scenario, STRATEGIES)
    from turtle_kick.files.config import config_dir
    from turtle_kick.nodes import messages, topics
    from turtle_kick.nodes.processes import start_node

    namespace = '/match_demo'
    model = Match(learn=False)
    planner = start_node('kick_planner', namespace, [config_dir() / 'kick_planner.yaml'],
                         PLANNER)
    client = DemoClient(namespace, 'match_demo')
    records = client.records
    for topic in (topics.OUTCOME, topics.KEEPER, topics.GOAL_MARKERS):
        records[topic] = []
        topics.subscription(client.node, topic, lambda m, t=topic: client._store(t, m))
    goal_publisher = topics.publisher(client.node, topics.GOAL)

    def goal_message(x, y, yaw):
        message = PoseStamped(header=Header(frame_id='base_link'))
        message.pose.position.x, message.pose.position.y = float(x), float(y)
        message.pose.orientation.z, message.pose.orientation.w = (math.sin(yaw / 2),
                                                                  math.cos(yaw / 2))
        return message
    table = {name: {} for name in STRATEGIES}
    try:
        planner.wait_ready()
        for index in range(args.scenarios):
            scenario, world_seed = draw_scenario(args.seed, index, model.spread)
            pose = scenario.pose
            opponents = {'goal_x': float(pose.x), 'goal_y': float(pose.y),
                         'goal_yaw': math.atan2(math.sin(pose.yaw), math.cos(pose.yaw)),
                         'keeper_behaviour': scenario.behaviour,
                         'keeper_advance': float(scenario.advance),
                         'seed': world_seed}
            if scenario.defenders:      # (an empty string cannot be given with -p)
                opponents['defenders'] = ';'.join(f'{x:.3f},{y:.3f}'
                                                  for x, y in scenario.defenders)
            world = [start_node('kicker_sim', namespace, [config_dir() / 'kicker_sim.yaml'],
                                {**SIM, 'seed': world_seed}),
                     start_node('opponents_sim', namespace,
                                [config_dir() / 'opponents_sim.yaml'], opponents)]
            try:
                for process in world:
                    process.wait_ready()
                world[0].wait_commanded()       # kicker_sim hears the planner's commands
                client.connect()
                world[0].wait_commanded(commands=(topics.TARGET,))     # the client's targets
                client._wait(topics.KEEPER, len(records[topics.KEEPER]), 'keeper', count=5)
                # The planner holds a keeper when the markers of a refused request (a goal
                # behind the robot, never fired) show one: DDS discovers each pair on its own.
                behind = goal_message(-5.0, 0.0, 0.0)
                while True:
                    start = len(records[topics.GOAL_MARKERS])
                    goal_publisher.publish(behind)
                    shown = client._wait(topics.GOAL_MARKERS, start, 'goal markers')
                    if any(m.ns == 'keeper_reach' for m in shown.markers):
                        break
                for name in ('score', 'centre', 'free-interval'):
                    outcomes = len(records[topics.OUTCOME])
                    marks = client._marks()
                    if name == 'score':
                        message = goal_message(pose.x, pose.y, pose.yaw)
                        deadline = time.monotonic() + TIMEOUT
                        while True:       # re-sent while not ready (WARN), as DemoClient.shoot
                            marks = client._marks()
                            goal_publisher.publish(message)
                            decision = client._wait(
                                topics.STATUS, marks[topics.STATUS], 'decision',
                                lambda m: messages.status_values(m).get('phase') in (
                                    'fired', 'rejected', 'aborted'))
                            fired = messages.status_values(decision)['phase'] == 'fired'
                            if (fired or decision.level != DiagnosticStatus.WARN
                                    or time.monotonic() > deadline):
                                break
                            with client.condition:
                                client.condition.wait(RETRY_PAUSE)
                        if not fired:
                            print(f'  score not fired: {decision.message}', flush=True)
                    else:
                        keeper = records[topics.KEEPER][-1].point
                        seen = Scenario(pose, scenario.behaviour, (keeper.x, keeper.y),
                                        scenario.defenders, scenario.distance, scenario.bearing,
                                        scenario.advance)
                        target = (tuple(pose.to_base(0.0, BASELINE_HEIGHT)) if name == 'centre'
                                  else free_interval_target(seen, model.goal, model.keeper,
                                                            model.player,
                                                            model.robot.ball.radius))
                        fired = client.shoot(target).fired
                    outcome = 'no_shot'
                    if fired:
                        outcome = client._wait(topics.OUTCOME, outcomes, 'outcome').data
                        # the keeper's run lasts the ball path (3 s), then the next keeper
                        # stands: 3.2 s of its 50 Hz readings
                        client._wait(topics.KEEPER, len(records[topics.KEEPER]),
                                     'the next keeper', count=160)
                    table[name][outcome] = table[name].get(outcome, 0) + 1
                    print(f'scenario {index} ({scenario.distance:.1f} m, '
                          f'{scenario.bearing:+.0f} deg, {scenario.behaviour}, '
                          f'{len(scenario.defenders)} defender(s)) {name}: {outcome}', flush=True)
            finally:
                for process in world:
                    process.stop()
    finally:
        client.close()
        planner.stop()
    for name, row in table.items():
        print(f'{name:<14} ' + ', '.join(f'{k} {v}' for k, v in sorted(row.items())))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
