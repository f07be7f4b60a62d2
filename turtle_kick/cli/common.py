"""Shared pieces of the ``turtle-kick`` subcommands: argument types, errors, output."""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np
from turtle_kick.jsonable import to_jsonable


class UserError(Exception):
    """A mistake in the user's input: reported as one line on stderr, exit code 2."""


def finite_float(text: str) -> float:
    """argparse type: a finite real number (rejects nan, inf and words)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'{text!r} is not a finite number')
    return value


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


def fmt(values, digits: int = 4) -> str:
    return '[' + ', '.join(f'{v:.{digits}f}' for v in np.ravel(values)) + ']'
