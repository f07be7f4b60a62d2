"""
The observation noise flags of the subcommands that estimate flights (estimate, calibrate).

``--noise`` alone: isotropic noise, every coordinate weighted alike. ``--ray-ratio`` adds the
camera model of :mod:`turtle_kick.model.estimation.observations`: that much more noise along
the viewing ray from the camera (``--camera``, default kicker_sim's: 0.75 m above the robot
centre) than across it, ``--noise`` staying the RMS per coordinate; the estimator then weights
each observation by its covariance.
"""
from __future__ import annotations

import argparse

from turtle_kick.cli.common import finite_float, UserError
from turtle_kick.model.estimation.observations import ObservationModel

DEFAULT_NOISE = 0.015


def add_camera_flags(parser: argparse.ArgumentParser) -> None:
    """Add ``--noise``, ``--ray-ratio`` and ``--camera`` to ``parser``."""
    parser.add_argument('--noise', type=finite_float, default=DEFAULT_NOISE, metavar='M',
                        help=f'observation noise, RMS per coordinate [m] (default '
                             f'{DEFAULT_NOISE:g})')
    parser.add_argument('--ray-ratio', type=finite_float, metavar='RATIO',
                        help='weight each observation by the camera noise model: RATIO times '
                             'more noise along the viewing ray than across it (kicker_sim: 2; '
                             'default: none, isotropic noise)')
    parser.add_argument('--camera', type=finite_float, nargs=3, metavar=('X', 'Y', 'Z'),
                        help='camera position [m, base_link] for --ray-ratio (default: '
                             '0 0 0.75, the camera of kicker_sim)')


def noise_arguments(args) -> dict:
    """Return the estimator's noise keywords from the flags: ``noise=`` or ``camera=``."""
    if not args.noise > 0:
        raise UserError('--noise must be > 0')
    if args.ray_ratio is None:
        if args.camera is not None:
            raise UserError('--camera needs --ray-ratio (the camera only shapes the noise)')
        return {'noise': args.noise}
    if not args.ray_ratio > 0:
        raise UserError('--ray-ratio must be > 0')
    position = ObservationModel.camera if args.camera is None else tuple(args.camera)
    return {'camera': ObservationModel(noise=args.noise, ray_ratio=args.ray_ratio,
                                       camera=position)}
