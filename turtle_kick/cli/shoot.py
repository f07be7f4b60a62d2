"""``turtle-kick shoot``: the shot with the best chance of a goal, past a keeper and obstacles."""
from __future__ import annotations

import math

from turtle_kick.app.shooting import (
    BRANCHES,
    INVALID_INPUT,
    KickSpread,
    LOB,
    METHODS,
    Opponents,
    ShootSettings,
    ShotChooser,
)
from turtle_kick.cli.common import (
    add_config_flags,
    add_json_flag,
    add_robot_flag,
    emit,
    finite_float,
    fmt,
    sensor_inputs,
    UserError,
)
from turtle_kick.files.field_config import load_goal, load_opponents, load_spread
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.map.static_map import StaticMapError
from turtle_kick.model.shooting.goal import GoalPose

ALTERNATIVES = 5


def add_shot_flags(parser) -> None:
    """Add the flags of a shot request (shared with ``turtle-kick plot shot``)."""
    parser.add_argument('--goal', type=finite_float, nargs=2, required=True, metavar=('X', 'Y'),
                        help="the goal mouth's centre on the floor in base_link [m]")
    parser.add_argument('--goal-yaw', type=finite_float, metavar='A',
                        help='the direction the goal faces [rad] (default: towards the robot)')
    parser.add_argument('--keeper', type=finite_float, nargs=2, metavar=('X', 'Y'),
                        help="the keeper's position [m] (default: no keeper)")
    parser.add_argument('--obstacle', type=finite_float, nargs=2, action='append', default=[],
                        metavar=('X', 'Y'), help='another robot [m]; repeat for more')
    parser.add_argument('--ball-offset', type=finite_float, nargs=2, default=(0.0, 0.0),
                        metavar=('X', 'Y'),
                        help='ball offset from the centred, retracted position [m] (default 0 0)')
    parser.add_argument('--capacitor-voltage', type=finite_float, metavar='V',
                        help='capacitor voltage [V] (default: nominal)')
    parser.add_argument('--min-chance', type=finite_float, default=ShootSettings.min_chance,
                        metavar='P', help='below this chance do not shoot (default '
                                          f'{ShootSettings.min_chance:g})')
    parser.add_argument('--samples', type=int, default=ShootSettings.samples, metavar='N',
                        help=f'Monte-Carlo draws per candidate (default {ShootSettings.samples})')
    parser.add_argument('--method', choices=METHODS, default=ShootSettings.method,
                        help="'linear' (paths to first order in the spread, from the grid's "
                             "paths), 'flown' (the same around three paths flown per "
                             "candidate) or 'sampled' (every draw flown)")
    parser.add_argument('--map', default=None, metavar='FILE', help='static map file')
    parser.add_argument('--field-config', default='field.yaml', metavar='FILE',
                        help='goal parameter file (default: field.yaml)')
    parser.add_argument('--keeper-config', default='keeper.yaml', metavar='FILE',
                        help='opponent parameter file (default: keeper.yaml)')
    parser.add_argument('--shooting-config', default='shooting.yaml', metavar='FILE',
                        help='kick spread file (default: shooting.yaml)')
    add_robot_flag(parser)
    add_config_flags(parser)


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        'shoot', help='choose the shot with the best chance of a goal',
        description='Search target points in the goal mouth, 0-3 bounces and the flat and lob '
                    "branches for the highest chance of a goal under the kick's spread, past "
                    'the keeper and the obstacles.')
    add_shot_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=run)


def decide(args):
    """Return (decision, chooser, pose, opponents, offset, voltage) for the parsed flags."""
    if not 2 <= args.samples <= 100000:
        raise UserError('--samples must be in [2, 100000]')
    if not 0.0 <= args.min_chance <= 1.0:
        raise UserError('--min-chance must be in [0, 1]')
    try:
        static_map, robot = load_checked_map(args.map, args.robot_config, args.ball_config)
    except StaticMapError as error:
        raise UserError(str(error)) from None
    keeper, player = load_opponents(args.keeper_config)
    settings = ShootSettings(min_chance=args.min_chance, samples=args.samples,
                             method=args.method)
    chooser = ShotChooser(static_map, robot, load_goal(args.field_config), keeper, player,
                          KickSpread.configured(load_spread(args.shooting_config)), settings)
    x, y = args.goal
    yaw = math.atan2(-y, -x) if args.goal_yaw is None else args.goal_yaw
    pose = GoalPose(x, y, yaw)
    voltage = sensor_inputs(static_map, robot, args.ball_offset, args.capacitor_voltage)
    opponents = Opponents(keeper=tuple(args.keeper) if args.keeper else None,
                          obstacles=tuple(tuple(o) for o in args.obstacle))
    decision = chooser.choose(pose, args.ball_offset, voltage, opponents)
    if decision.status == INVALID_INPUT:
        raise UserError(decision.reason)
    return decision, chooser, pose, opponents, tuple(args.ball_offset), voltage


def _shot(candidate) -> dict:
    return {'target': list(candidate.target), 'bounces': candidate.bounces,
            'branch': candidate.branch, 'chance': candidate.chance,
            'chance_error': candidate.chance_error, 'time_of_arrival': candidate.time_of_arrival,
            'outcomes': candidate.outcomes}


def run(args) -> None:
    decision, chooser, pose, opponents, offset, voltage = decide(args)
    chosen = decision.chosen
    ranked = ([chosen] if chosen else []) + list(decision.alternatives)
    result = {'status': decision.status, 'reason': decision.reason, 'shoot': decision.shoot,
              'chance': decision.best_chance, 'spread': decision.spread_source,
              'method': chooser.settings.method, 'samples': chooser.settings.samples,
              'branches': BRANCHES,
              'goal': {'x': pose.x, 'y': pose.y, 'yaw': pose.yaw},
              'keeper': list(opponents.keeper) if opponents.keeper else None,
              'obstacles': [list(o) for o in opponents.obstacles],
              'alternatives': [_shot(c) for c in ranked[1 if chosen else 0:][:ALTERNATIVES]]}
    if chosen is not None:
        result.update(_shot(chosen))
        result.update({'ball_state': chosen.ball_state,
                       'inputs': {'duty_cycle': chosen.duty_cycle,
                                  'lever_angle': chosen.lever_angle,
                                  'aim_yaw': chosen.aim_yaw, 'ball_offset': list(offset),
                                  'capacitor_voltage': voltage}})
    lines = []
    if chosen is not None:
        lines += [f'shoot at {fmt(chosen.target, 3)} after {chosen.bounces} bounce(s), '
                  f'{chosen.branch} (apex {"above" if chosen.branch == LOB else "below"} '
                  f'the bar): chance {chosen.chance:.2f} +- {chosen.chance_error:.2f}, '
                  f'arrives after {chosen.time_of_arrival:.2f} s',
                  f'inputs: duty cycle {chosen.duty_cycle:.4f}, lever angle '
                  f'{chosen.lever_angle:.4f} rad, aim yaw {chosen.aim_yaw:.4f} rad',
                  f'ball state {fmt(chosen.ball_state)}']
    else:
        lines.append(f'{decision.status}: {decision.reason}')
    for c in result['alternatives']:
        lines.append(f'  alternative {fmt(c["target"], 3)} k={c["bounces"]} {c["branch"]}: '
                     f'chance {c["chance"]:.2f}')
    emit(result, args.json, '\n'.join(lines))
