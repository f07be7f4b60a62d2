"""``turtle-kick plot``: one figure as a PNG, Fig. 10 style (a trajectory) or Fig. 9 (the map)."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from turtle_kick.analysis import plots
from turtle_kick.analysis.goal_view import goal_view
from turtle_kick.cli.common import (
    add_config_flags,
    add_json_flag,
    add_robot_flag,
    emit,
    finite_float,
    sensor_inputs,
    UserError,
    writing,
)
from turtle_kick.cli.shoot import add_shot_flags, decide
from turtle_kick.files.robot_config import load_robot
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.map.static_map import OUTPUTS, StaticMapError
from turtle_kick.model.robot.kicker import kick

SAMPLES = 200
MAP_GRID = 40
UNITS = {'x': 'm', 'y': 'm', 'z': 'm', 'vx': 'm/s', 'vy': 'm/s', 'vz': 'm/s',
         'wx': 'rad/s', 'wy': 'rad/s', 'wz': 'rad/s'}
MAX_DURATION = 30.0   # s


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser('plot', help='draw a trajectory (Fig. 10) or the map (Fig. 9)',
                                   description='Write one figure as a PNG and print its path.')
    figures = parser.add_subparsers(dest='figure', required=True)

    trajectory = figures.add_parser(
        'trajectory', help='side view of a ball path and its bounces (Fig. 10)',
        description='Side view of the free ball from a state; with --compare-kick also the path '
                    'the interaction model gives for a duty cycle and lever angle, and the '
                    'absolute error between the two (Fig. 10).')
    trajectory.add_argument('--state', type=finite_float, nargs=9, required=True,
                            metavar=('X', 'Y', 'Z', 'VX', 'VY', 'VZ', 'WX', 'WY', 'WZ'),
                            help='initial state: position [m], velocity [m/s], spin [rad/s]')
    trajectory.add_argument('--duration', type=finite_float, default=2.0, metavar='T',
                            help='seconds after the kick to draw (default 2)')
    trajectory.add_argument('--compare-kick', type=finite_float, nargs=2, metavar=('D', 'A'),
                            help='also the shot of duty cycle D and lever angle A [rad] '
                                 '(centred ball, nominal voltage)')
    _common(trajectory, 'trajectory.png')
    add_robot_flag(trajectory)
    trajectory.set_defaults(func=run_trajectory)

    surface = figures.add_parser(
        'map', help='one initial-state component over duty cycle and lever angle (Fig. 9)',
        description='The static map reduced to duty cycle and lever angle (eq. 25) for one '
                    'ball offset and capacitor voltage, with the interaction model as dots.')
    surface.add_argument('--component', choices=OUTPUTS, default='vz',
                         help='initial-state component to draw (default vz)')
    surface.add_argument('--ball-offset', type=finite_float, nargs=2, default=(0.0, 0.0),
                         metavar=('X', 'Y'),
                         help='ball offset from the centred, retracted position [m] (default 0 0)')
    surface.add_argument('--capacitor-voltage', type=finite_float, metavar='V',
                         help='capacitor voltage [V] (default: nominal)')
    surface.add_argument('--model-points', type=int, default=6, metavar='N',
                         help='N x N shots of the interaction model drawn as dots '
                              '(default 6, 0: none)')
    surface.add_argument('--map', default=None, metavar='FILE', help='static map file')
    _common(surface, None)
    add_robot_flag(surface)
    surface.set_defaults(func=run_map)

    shot = figures.add_parser(
        'shot', help='the goal seen from the ball: mouth, keeper reach, spread, chosen point',
        description='Choose a shot as `turtle-kick shoot` does and draw the goal seen from the '
                    "ball: the mouth, the keeper's reach at the ball's arrival, the other "
                    "robots, the draws' crossings of the goal plane and the chosen point.")
    add_shot_flags(shot)
    shot.add_argument('--output', type=Path, default=Path('shot.png'), metavar='FILE',
                      help='PNG file to write (default: shot.png)')
    add_json_flag(shot)
    shot.set_defaults(func=run_shot)


def _common(parser, default_output) -> None:
    parser.add_argument('--output', type=Path, default=default_output, metavar='FILE',
                        help='PNG file to write (default: '
                             + (default_output or 'map_<component>.png') + ')')
    add_config_flags(parser)
    add_json_flag(parser)


def _written(path: Path, kind: str, as_json: bool) -> None:
    width, height = plots.pixel_size(kind)
    emit({'output': str(path), 'width': width, 'height': height}, as_json, str(path))


def _checked_output(path: Path) -> Path:
    if path.suffix.lower() != '.png':
        raise UserError(f'--output {path}: the file name must end in .png')
    if not path.parent.is_dir():
        raise UserError(f'--output {path}: directory {path.parent} does not exist')
    return path


def _sampled(q0, ball: Ball, duration: float):
    """Positions (SAMPLES, 3) over [0, duration] and the bounce points (B, 3) in that time."""
    trajectory = ball_path(q0, ball)
    positions = trajectory.states_at(np.linspace(0.0, duration, SAMPLES))[:, :3]
    times = trajectory.bounce_time(np.arange(1, int(trajectory.landing) + 1))
    times = times[times <= duration]
    return positions, trajectory.states_at(times)[:, :3].reshape(-1, 3)


def run_trajectory(args) -> None:
    output = _checked_output(args.output)
    robot = load_robot(args.robot_config, args.ball_config)
    q0 = np.array(args.state)
    if q0[2] < robot.ball.radius:
        raise UserError(f'Z = {q0[2]:g} m puts the ball centre below the floor '
                        f'(its radius is {robot.ball.radius:g} m)')
    if not 0.0 < args.duration <= MAX_DURATION:
        raise UserError(f'--duration must be in (0, {MAX_DURATION:g}] s')
    given, given_bounces = _sampled(q0, robot.ball, args.duration)
    actual = actual_bounces = None
    labels = ('given state (free-ball model)', '')
    if args.compare_kick:
        duty, lever = args.compare_kick
        try:
            shot = kick(robot, duty, lever)
        except ValueError as error:
            raise UserError(f'--compare-kick: {error}') from None
        if not math.isfinite(float(shot.release_time)):
            raise UserError(f'--compare-kick: duty cycle {duty:g} does not move the ball')
        actual, actual_bounces = _sampled(shot.ball_state, robot.ball, args.duration)
        labels = (labels[0], f'interaction model: duty {duty:g}, lever {lever:g} rad')
    speed = float(np.linalg.norm(q0[3:6]))
    # With air on, the same kick without air (the paper's free flight) for comparison.
    airless = (_sampled(q0, dataclasses.replace(robot.ball, air_density=0.0), args.duration)[0]
               if robot.ball.in_air else None)
    with writing(output):
        plots.trajectory_figure(output, given, actual, given_bounces, actual_bounces, labels,
                                title=f'kick at {speed:.1f} m/s (Fig. 10 style)', airless=airless)
    _written(output, 'trajectory', args.json)


def run_map(args) -> None:
    output = _checked_output(args.output or Path(f'map_{args.component}.png'))
    try:
        static_map, robot = load_checked_map(args.map, args.robot_config, args.ball_config)
    except StaticMapError as error:
        raise UserError(str(error)) from None
    voltage = sensor_inputs(static_map, robot, args.ball_offset, args.capacitor_voltage)
    if not 0 <= args.model_points <= 20:
        raise UserError('--model-points must be in [0, 20]')
    component = OUTPUTS.index(args.component)
    duty = np.linspace(static_map.lower[0], static_map.upper[0], MAP_GRID)
    lever = np.linspace(static_map.lower[1], static_map.upper[1], MAP_GRID)
    grid = np.stack(np.meshgrid(duty, lever, indexing='ij'), axis=-1)
    values = static_map.reduce(*args.ball_offset, voltage).predict(grid)[..., component]
    points = None
    if args.model_points:
        n = args.model_points
        d, a = np.meshgrid(np.linspace(duty[0], duty[-1], n), np.linspace(lever[0], lever[-1], n),
                           indexing='ij')
        state = kick(robot, d, a, *args.ball_offset, voltage).ball_state[..., component]
        points = np.stack([d.ravel(), a.ravel(), state.ravel()], axis=-1)
    with writing(output):
        plots.map_figure(output, duty, lever, values,
                         f'{args.component} [{UNITS[args.component]}]', points,
                         title=f'static map: {args.component} at ball offset '
                               f'({args.ball_offset[0]:g}, {args.ball_offset[1]:g}) m, '
                               f'{voltage:g} V (Fig. 9 style)')
    _written(output, 'map', args.json)


def run_shot(args) -> None:
    output = _checked_output(args.output)
    decision, chooser, pose, opponents, _, _ = decide(args)
    shot = decision.chosen or (decision.alternatives[0] if decision.alternatives else None)
    if shot is None:
        raise UserError(f'{decision.status}: {decision.reason}')
    with writing(output):
        goal_view(output, chooser, pose, opponents, shot, decision.shoot)
    _written(output, 'shot', args.json)
