"""
The ``turtle-kick`` command (also ``python -m turtle_kick``): the contract in doc/design.md.

Layer 7, the top, with the benchmark: it may import every other layer.

Each subcommand is a module of this package with ``add_parser(subparsers)`` that registers it
and sets ``func`` to a callable taking the parsed arguments. A user's mistake (a
:class:`UserError` or a :class:`~turtle_kick.files.config.ConfigError`) prints one line on
stderr and exits with code 2.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from turtle_kick.cli.common import NEGATIVE_NUMBER, UserError
from turtle_kick.files.config import ConfigError

COMMANDS = ('predict', 'aim', 'build-map', 'plan', 'kick', 'handler', 'estimate', 'demo', 'plot',
            'bench', 'calibrate', 'shoot')


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), exit code 2; -1e-3 is a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message):
        sys.stderr.write(f'{self.prog}: error: {message}\n')
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog='turtle-kick', description=__doc__.strip().splitlines()[0])
    subparsers = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f'turtle_kick.cli.{name.replace("-", "_")}').add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (UserError, ConfigError) as error:
        sys.stderr.write(f'turtle-kick {args.command}: error: {error}\n')
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # The reader went away (``| head``): no traceback, and none at exit's flush either.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return 0
