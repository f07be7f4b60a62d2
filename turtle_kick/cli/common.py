"""Shared pieces of the ``turtle-kick`` subcommands: argument types, errors, output."""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
import sys

import numpy as np
from turtle_kick.files.jsonable import to_jsonable


#: An argument that is a negative number in any notation (-1, -.5, -1e-3, -inf): a value.
NEGATIVE_NUMBER = re.compile(r'^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$',
                             re.IGNORECASE)
#: No input of turtle-kick is physical beyond this magnitude (m, m/s, rad/s, V, s).
PHYSICAL_BOUND = 1e4


class UserError(Exception):
    """A mistake in the user's input: reported as one line on stderr, exit code 2."""


def finite_float(text: str) -> float:
    """Parse an argparse value: a finite real number of physical magnitude."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'{text!r} is not a finite number')
    if abs(value) > PHYSICAL_BOUND:
        raise argparse.ArgumentTypeError(f'{text!r} is beyond any physical magnitude here '
                                         f'(|value| <= {PHYSICAL_BOUND:g} in SI units)')
    return value


@contextlib.contextmanager
def writing(path):
    """Turn an OSError while writing ``path`` into a one-line :class:`UserError`."""
    try:
        yield
    except OSError as error:
        raise UserError(f'cannot write {path}: {error.strerror or error}') from None


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--json', action='store_true', help='print a JSON object on stdout')


def add_config_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--ball-config', default='ball.yaml', metavar='FILE',
                        help='ball parameter file (default: ball.yaml in the config directory)')


def add_robot_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--robot-config', default='robot.yaml', metavar='FILE',
                        help='robot parameter file (default: robot.yaml in the config directory)')


def emit(result: dict, as_json: bool, text: str) -> None:
    """Print ``result`` as JSON, or the human-readable ``text``."""
    if as_json:
        json.dump(to_jsonable(result), sys.stdout, indent=None)
        sys.stdout.write('\n')
    else:
        print(text)


def sensor_inputs(static_map, robot, ball_offset, capacitor_voltage) -> float:
    """Check the ball offset and voltage flags against the map; return the voltage [V]."""
    voltage = robot.solenoid.nominal_voltage if capacitor_voltage is None else capacitor_voltage
    for index, value, name in ((2, ball_offset[0], '--ball-offset X'),
                               (3, ball_offset[1], '--ball-offset Y'),
                               (4, voltage, '--capacitor-voltage')):
        low, high = static_map.lower[index], static_map.upper[index]
        if not low <= value <= high:
            raise UserError(f'{name} {value:g} is outside the map [{low:g}, {high:g}]')
    return voltage


def fmt(values, digits: int = 4) -> str:
    return '[' + ', '.join(f'{v:.{digits}f}' for v in np.ravel(values)) + ']'
