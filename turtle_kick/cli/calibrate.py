"""``turtle-kick calibrate``: shot logs -> fitted ball entries and a corrected static map."""
from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
import shutil
import sys
import tempfile

import numpy as np
from tqdm import tqdm
from turtle_kick.analysis.calibration_plot import velocity_figure
from turtle_kick.app import calibration
from turtle_kick.cli.camera_flags import add_camera_flags, noise_arguments
from turtle_kick.cli.common import (
    add_config_flags,
    add_json_flag,
    add_robot_flag,
    emit,
    UserError,
    writing,
)
from turtle_kick.files.config import read_yaml, resolve
from turtle_kick.files.jsonable import to_jsonable
from turtle_kick.files.shot_log import find_shots, read_shot, ShotLogError
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.map.correction import correct, CorrectionRefused, rms
from turtle_kick.model.map.static_map import StaticMapError

MAP_OUTPUT = 'static_map_calibrated.json'
BALL_OUTPUT = 'ball_calibrated.yaml'
PLOT_OUTPUT = 'calibration_velocity.png'
REPORT_OUTPUT = 'calibration.json'
#: Every file a run may write, the report last.
OUTPUTS = (MAP_OUTPUT, BALL_OUTPUT, PLOT_OUTPUT, REPORT_OUTPUT)


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        'calibrate', help='fit ball entries and correct the static map from shot logs',
        description='Read shot logs (rosbag2 bags written by kick_planner), estimate each '
                    "shot's initial state from its ball observations, then fit the ball entries "
                    'and/or a residual correction of the static map, rated by k-fold '
                    'cross-validation on held-out shots.')
    parser.add_argument('logs', nargs='+', metavar='LOG',
                        help='a shot bag, its .mcap file, or a directory of bags')
    parser.add_argument('--fit', choices=('ball', 'map', 'both'), default='both')
    parser.add_argument('--output', type=Path, required=True, metavar='DIR',
                        help=f'directory for {MAP_OUTPUT}, {BALL_OUTPUT}, {PLOT_OUTPUT} and '
                             f'{REPORT_OUTPUT}')
    parser.add_argument('--folds', type=int, default=5, help='k of the k-fold cross-validation')
    parser.add_argument('--map-file', default=None, metavar='FILE',
                        help='the model-built map to correct (default: the shipped one)')
    add_robot_flag(parser)
    parser.add_argument('--map-config', default='map.yaml', metavar='FILE')
    add_camera_flags(parser)
    add_config_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=run)


def _records(logs, skipped: dict) -> list:
    """Read the shot bags ``logs`` name; enter each path that gives none in ``skipped``, why."""
    records = []
    for path in tqdm(find_shots(logs, skipped), unit='log', desc='reading', disable=None):
        try:
            record = read_shot(path)
        except ShotLogError as error:
            skipped[str(path)] = error.why
            continue
        non_finite = record.non_finite()
        if non_finite:
            skipped[str(path)] = f'non-finite {", ".join(non_finite)}'
        else:
            records.append(record)
    if not records:
        raise UserError(f'none of the {len(skipped)} shot logs can be read: '
                        + '; '.join(sorted(set(skipped.values()))))
    return records


@contextlib.contextmanager
def _staged(output: Path):
    """
    Yield a new directory in ``output`` for the run's files, then move them into ``output``.

    Made before any work, so that an output that cannot be written is refused first. On success
    each file replaces its namesake (a rename) and a file of an earlier run that this one does
    not write is removed; on an error ``output`` is left as it was (removed if this run made it).
    """
    if output.exists() and not output.is_dir():
        raise UserError(f'--output {output} is not a directory')
    made = [path for path in (output, *output.parents) if not path.exists()]
    stage = None
    try:
        with writing(output):
            output.mkdir(parents=True, exist_ok=True)
            stage = Path(tempfile.mkdtemp(prefix='.calibrate-', dir=output))
        yield stage
        with writing(output):
            for name in OUTPUTS:
                if (stage / name).exists():
                    os.replace(stage / name, output / name)
                else:
                    (output / name).unlink(missing_ok=True)
            stage.rmdir()
    except BaseException:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
        for path in made:
            with contextlib.suppress(OSError):
                path.rmdir()
        raise


def _map_part(base, shots, folds: int, provenance: dict):
    inputs = np.array([shot.inputs for shot in shots]).reshape(-1, 5)
    measured = np.array([shot.measured for shot in shots]).reshape(-1, 9)
    try:
        fitted = correct(base, inputs, measured, k=folds)
    except CorrectionRefused as error:
        raise UserError(f'correction refused: {error}') from None
    data = calibration.corrected_map_dict(base, fitted, provenance)
    summary = {'ridge': fitted.residual.ridge, 'folds': folds,
               'held_out_velocity_rms': {'before': rms(fitted.before),
                                         'after': rms(fitted.after)},
               'held_out_velocity_mean': {'before': float(np.mean(fitted.before)),
                                          'after': float(np.mean(fitted.after))},
               'ridge_validation': {f'{r:g}': v for r, v in fitted.validation.items()},
               'fingerprint': data['fingerprint'], 'base_fingerprint': base.fingerprint}
    return fitted, data, summary


def _ball_part(shots, ball, ball_config: str, provenance: dict, noise: dict):
    with tqdm(total=len(shots), unit='shot', desc='fitting the ball', disable=None) as bar:
        fitted = calibration.fit_ball(shots, ball, progress=bar.update, **noise)
    not_fitted = {name: why for name, why in calibration.NOT_IDENTIFIABLE.items()
                  if name not in fitted}
    if not fitted:
        return None, {'fitted': {}, 'not_fitted': not_fitted,
                      'reason': 'no track holds a bounce the estimator could fit the ball '
                                'entries over'}
    entries = read_yaml(resolve(ball_config))['ball']
    return (calibration.ball_file_text(entries, fitted, provenance),
            {'fitted': fitted, 'not_fitted': not_fitted})


def run(args) -> None:
    if args.folds < 2:
        raise UserError('--folds must be at least 2')
    noise = noise_arguments(args)
    try:
        base, robot = load_checked_map(args.map_file, args.robot_config, args.ball_config,
                                       args.map_config)
    except StaticMapError as error:
        raise UserError(str(error)) from None
    if base.correction:
        raise UserError('the base map is itself a corrected map: calibrate from the model-built '
                        f'map (its base: {base.correction.get("base_fingerprint")})')
    with _staged(args.output) as stage:
        result = _calibrate(args, base, robot, noise, stage)
    for path, why in result['skipped'].items():
        sys.stderr.write(f'turtle-kick calibrate: skipped {path}: {why}\n')
    emit(result, args.json, _text(result))


def _calibrate(args, base, robot, noise: dict, stage: Path) -> dict:
    """Calibrate from the logs, write the files to ``stage``; return the report."""
    skipped = {}
    records = _records(args.logs, skipped)
    with tqdm(total=len(records), unit='shot', desc='estimating', disable=None) as bar:
        shots, unmeasured = calibration.measure_all(records, base, robot.ball, bar.update,
                                                    **noise)
    if not shots:
        raise UserError(f'none of the {len(records)} logged shots gives an initial state: '
                        + '; '.join(sorted(set(unmeasured.values()))))
    skipped.update(unmeasured)
    provenance = calibration.provenance([shot.record for shot in shots])
    result = {'logs': len(shots) + len(skipped), 'shots': len(shots), 'skipped': skipped}
    files = {}
    corrected = held_out = None
    if args.fit in ('map', 'both'):
        fitted, data, result['map'] = _map_part(base, shots, args.folds, provenance)
        corrected, held_out = fitted.corrected, fitted.after
        files[MAP_OUTPUT] = json.dumps(data, indent=1)
    if args.fit in ('ball', 'both'):
        text, result['ball'] = _ball_part(shots, robot.ball, args.ball_config, provenance,
                                          noise)
        if text is None and args.fit == 'ball':
            raise UserError(result['ball']['reason'])
        if text is not None:
            files[BALL_OUTPUT] = text
    with writing(args.output):
        for name, text in files.items():
            (stage / name).write_text(text)
        table = calibration.velocity_table(base, corrected, shots)
        velocity_figure(table, held_out, stage / PLOT_OUTPUT)
        result['outputs'] = [str(args.output / name)
                             for name in (*files, PLOT_OUTPUT, REPORT_OUTPUT)]
        (stage / REPORT_OUTPUT).write_text(json.dumps(to_jsonable(result), indent=1))
    return result


def _text(result: dict) -> str:
    lines = [f'{result["shots"]} of {result["logs"]} logged shots give an initial state'
             + (f' ({len(result["skipped"])} skipped: on stderr)' if result['skipped'] else '')]
    if 'map' in result:
        held = result['map']['held_out_velocity_rms']
        lines.append(f'map: held-out RMS initial-velocity error {100 * held["before"]:.2f} cm/s '
                     f'-> {100 * held["after"]:.2f} cm/s ({result["map"]["folds"]}-fold, ridge '
                     f'{result["map"]["ridge"]:g})')
    if 'ball' in result:
        fitted = result['ball']['fitted']
        lines += [f'ball: {name} = {f["value"]:.4f} (95 % CI {f["ci95"][0]:.4f} .. '
                  f'{f["ci95"][1]:.4f}, {f["shots"]} tracks)' for name, f in fitted.items()]
        if not fitted:
            lines.append(f'ball: not fitted ({result["ball"]["reason"]})')
        lines += [f'ball: {name} not fitted: {why}'
                  for name, why in result['ball']['not_fitted'].items()]
    lines += [f'wrote {path}' for path in result['outputs']]
    return '\n'.join(lines)
