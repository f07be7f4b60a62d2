"""
``turtle-kick demo``: the paper's shooting experiment (section V-B) in simulation over DDS.

``--settings match`` runs the other experiment instead: three strategies shooting at a defended
goal (:mod:`turtle_kick.demo.match`, ROS-free, doc/shooting.md).
"""
from __future__ import annotations

from pathlib import Path
import sys
import time

from turtle_kick.cli.common import add_json_flag, emit, UserError
from turtle_kick.demo import experiment as demo

MAX_SHOTS = 1000
MAX_SCENARIOS = 10000
MATCH = 'match'


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        'demo', help="the paper's shooting experiment in simulation (the main job)",
        description="Start kicker_sim and kick_planner on localhost DDS, shoot at the paper's "
                    'targets under each noise setting, print a Table-I-style table and write '
                    'Fig. 10/12-style PNGs and summary.json.')
    parser.add_argument('--shots', type=int, default=20, metavar='N',
                        help='shots per target (default 20, as the paper); for the '
                             'learning settings: shots in all, at the targets in turn')
    parser.add_argument('--bounces', type=int, choices=sorted(demo.TARGETS), default=0,
                        help="bounces before the targets (default 0: the paper's 12 targets)")
    parser.add_argument('--settings', nargs='+',
                        choices=list(demo.SETTINGS) + list(demo.GROUPS) + [MATCH],
                        default=list(demo.DEFAULT_SETTINGS), metavar='SETTING',
                        help=f'noise settings, from {", ".join(demo.SETTINGS)}, or '
                             f'{", ".join(demo.GROUPS)} for all of its kind '
                             f'(default: {" ".join(demo.DEFAULT_SETTINGS)}); or {MATCH} alone: '
                             'centre, free-interval and score shots at a defended goal '
                             '(ROS-free)')
    parser.add_argument('--scenarios', type=int, default=200, metavar='N',
                        help=f'with --settings {MATCH}: scenarios drawn (default 200)')
    parser.add_argument('--no-learning', dest='learn', action='store_false',
                        help=f'with --settings {MATCH}: the robots do not learn from their '
                             "shots (default: each learns, as kick_planner's learn: true)")
    parser.add_argument('--seed', type=int, default=0,
                        help="seed of kicker_sim's errors: the same seed repeats a run "
                             '(default 0)')
    parser.add_argument('--output-dir', type=Path, default=demo.DEFAULT_OUTPUT, metavar='DIR',
                        help='where the PNGs and summary.json go '
                             f'(default: ./{demo.DEFAULT_OUTPUT})')
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args) -> None:
    if not 1 <= args.shots <= MAX_SHOTS:
        raise UserError(f'--shots must be in [1, {MAX_SHOTS}]')
    if not 0 <= args.seed < 2 ** 31:
        raise UserError('--seed must be in [0, 2^31 - 1]')
    if args.output_dir.exists() and not args.output_dir.is_dir():
        raise UserError(f'--output-dir {args.output_dir} is not a directory')
    if MATCH in args.settings:
        if args.settings != [MATCH]:
            raise UserError(f'--settings {MATCH} runs alone: it is another experiment')
        run_match(args)
        return
    args.settings = [setting for name in args.settings
                     for setting in demo.GROUPS.get(name, (name,))]
    if len(set(args.settings)) != len(args.settings):
        raise UserError('--settings names a setting twice')
    options = demo.Options(tuple(args.settings), args.shots, args.bounces, args.seed,
                           args.output_dir)
    try:
        summary = demo.run(options)
    except demo.DemoSetupError as error:
        raise UserError(str(error)) from None
    except OSError as error:
        raise UserError(f'--output-dir {args.output_dir}: {error.strerror or error}') from None
    except demo.DemoError as error:
        sys.stderr.write(f'turtle-kick demo: the nodes failed: {error}\n')
        raise SystemExit(1) from None
    emit(summary, args.json, summary_text(summary))


def run_match(args) -> None:
    """Play the match demo, print its table, write its figures and match_summary.json."""
    if not 1 <= args.scenarios <= MAX_SCENARIOS:
        raise UserError(f'--scenarios must be in [1, {MAX_SCENARIOS}]')
    from tqdm import tqdm
    from turtle_kick.demo import match
    started = time.monotonic()
    with tqdm(total=args.scenarios, unit='scenario', disable=None, leave=False) as bar:
        try:
            out = match.run(args.scenarios, args.seed, lambda _: bar.update(1),
                            output_dir=args.output_dir, learn=args.learn)
        except OSError as error:
            raise UserError(f'--output-dir {args.output_dir}: {error.strerror or error}') \
                from None
    result = {'scenarios': args.scenarios, 'seed': args.seed, 'learn': args.learn,
              **out['summary'], 'files': out['files'], 'seconds': time.monotonic() - started}
    learning = 'the robots learn from their shots' if args.learn else 'no learning'
    text = '\n'.join([f'{args.scenarios} scenarios, seed {args.seed}: three strategies at a '
                      f'defended goal, {learning} (doc/shooting.md)', '',
                      match.report(out['summary']), '',
                      'wrote:', *(f'  {path}' for path in out['files'].values()),
                      f"in {result['seconds']:.1f} s"])
    emit(result, args.json, text)


def summary_text(summary: dict) -> str:
    """
    Return the human-readable report of a demo summary.

    The table, a line per setting, the files.
    """
    experiment = summary['experiment']
    lines = [f"{len(experiment['targets'])} targets after {experiment['bounces']} bounce(s), "
             f"{experiment['shots']} shots each, seed {experiment['seed']}; x sideways (right), "
             f"z height, impact - target; a hit is within {experiment['hit_radius_m']:.3f} m", '',
             summary['table'], '']
    for name, result in summary['settings'].items():
        miss = result['mean_miss_cm']
        lines.append(f"{name}: {result['description']}\n  mean miss "
                     + (f'{miss:.1f} cm' if miss is not None else '-')
                     + f", {100 * result['hit_rate']:.0f} % hits"
                     + (f", {len(result['not_fired'])} not fired" if result['not_fired'] else '')
                     + (f", {len(result['wrong_arc'])} on another arc" if result['wrong_arc']
                        else ''))
    lines += ['', 'wrote:'] + [f'  {path}' for path in summary['files'].values()]
    lines.append(f"in {summary['seconds']:.1f} s")
    return '\n'.join(lines)
