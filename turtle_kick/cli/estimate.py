"""``turtle-kick estimate``: the ball state at a track's first observation (doc/estimation.md)."""
from __future__ import annotations

import csv
import io
import math

import numpy as np
from turtle_kick.cli.camera_flags import add_camera_flags, noise_arguments
from turtle_kick.cli.common import (
    add_config_flags,
    add_json_flag,
    emit,
    finite_float,
    fmt,
    UserError,
)
from turtle_kick.files.config import load_section
from turtle_kick.model.ball import Ball
from turtle_kick.model.estimation import estimate_flight, EstimationError

COLUMNS = ('t', 'x', 'y', 'z')
#: Most bytes of a track file read (a track of the estimator's most points is ~0.1 MB): a larger
#: or an endless file (/dev/zero) is refused after reading this much.
MAX_TRACK_BYTES = 1 << 20


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        'estimate', help='estimate a ball state from a seen track',
        description='Ball state at the first (inlier) observation of a track of ball-centre '
                    'positions (robust least squares on the free-ball model, across bounces).')
    parser.add_argument('--track', required=True, metavar='FILE',
                        help='CSV file with the header t,x,y,z (s, m, base_link)')
    add_camera_flags(parser)
    parser.add_argument('--fit-ball', nargs='+', default=(), metavar='FIELD',
                        choices=('restitution', 'alpha'),
                        help='ball fields to fit as well (restitution, alpha: need a bounce)')
    parser.add_argument('--spin', type=finite_float, nargs=3, metavar=('WX', 'WY', 'WZ'),
                        help='hold the launch spin [rad/s] instead of fitting what the track '
                             'shows of it (needed for --fit-ball alpha, and for a ball on the '
                             'floor)')
    parser.add_argument('--spin-sd', type=finite_float, metavar='RAD_S',
                        help='fit the spin with a Gaussian prior of this standard deviation '
                             '[rad/s] around --spin (default 0) instead of holding it')
    add_config_flags(parser)
    add_json_flag(parser)
    parser.set_defaults(func=run)


def read_track(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Read times (M,) and positions (M, 3) from a CSV file with the columns t, x, y, z."""
    try:
        with open(path, 'rb') as file:
            raw = file.read(MAX_TRACK_BYTES + 1)
    except OSError as error:
        raise UserError(f'cannot read track {path}: {error.strerror or error}') from None
    if len(raw) > MAX_TRACK_BYTES:
        raise UserError(f'{path}: larger than {MAX_TRACK_BYTES} bytes: not a track')
    if b'\0' in raw:
        raise UserError(f'{path}: a binary file (NUL bytes), not a CSV track')
    try:
        rows = list(csv.reader(io.StringIO(raw.decode('utf-8-sig'), newline='')))
    except (UnicodeDecodeError, csv.Error) as error:
        raise UserError(f'{path}: not a UTF-8 CSV text file ({error})') from None
    if not rows:
        raise UserError(f'{path}: empty file (expected the header t,x,y,z)')
    header = [name.strip() for name in rows[0]]
    missing = [name for name in COLUMNS if name not in header]
    if missing:
        raise UserError(f'{path}: the header must hold t,x,y,z (missing {",".join(missing)})')
    index = [header.index(name) for name in COLUMNS]
    data = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        try:
            values = [float(row[i]) for i in index]
        except (IndexError, ValueError):
            raise UserError(f'{path}, line {line}: expected numbers in t,x,y,z, got '
                            f'{",".join(row)!r}') from None
        if not all(math.isfinite(v) for v in values):
            raise UserError(f'{path}, line {line}: non-finite value')
        data.append(values)
    if not data:
        raise UserError(f'{path}: no observations below the header')
    data = np.array(data)
    return data[:, 0], data[:, 1:4]


def run(args) -> None:
    ball = load_section(Ball, 'ball', args.ball_config)
    noise = noise_arguments(args)
    if args.spin_sd is not None and not args.spin_sd > 0:
        raise UserError('--spin-sd must be > 0')
    times, positions = read_track(args.track)
    try:
        estimate = estimate_flight(times, positions, ball, fit_ball=tuple(args.fit_ball),
                                   spin=args.spin, spin_sd=args.spin_sd, **noise)
    except EstimationError as error:
        raise UserError(f'{args.track}: {error}') from None
    result = {'ball_state': estimate.state, 'time': estimate.time,
              'covariance': estimate.covariance, 'residual_rms': estimate.residual_rms,
              'outliers': list(estimate.outliers), 'bounces': list(estimate.bounces),
              'standard_deviation': estimate.standard_deviation, 'used': estimate.used,
              'parameters': {name: {'value': v, 'standard_deviation': s}
                             for name, (v, s) in estimate.parameters.items()}}
    lines = [f'state at t = {estimate.time:.4f} s: {fmt(estimate.state)}',
             f'standard deviation: {fmt(estimate.standard_deviation)} (inf: not seen)',
             f'residual rms {estimate.residual_rms * 1000:.1f} mm over {estimate.used} points; '
             f'outliers: {list(estimate.outliers) or "none"}']
    lines += [f'bounce at t = {b["time"]:.4f} s, x y = {fmt(b["position"][:2])}'
              for b in estimate.bounces]
    lines += [f'{name} = {v:.4f} +- {s:.4f}' for name, (v, s) in estimate.parameters.items()]
    emit(result, args.json, '\n'.join(lines))
