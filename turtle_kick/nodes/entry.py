"""
Console-script entry points of the node executables, safe against an early Ctrl-C.

The node modules import rclpy, numpy and scipy, which takes a while; a SIGINT or SIGTERM in
that time must end the process with one line and exit code 0, like a stop once the node runs
(:mod:`turtle_kick.nodes.runner`), not with an import traceback (an extension module may turn
the KeyboardInterrupt into an ImportError, a class body being made into a RuntimeError: after a
signal, any error of the import is a stop). This module imports only the standard library
before it takes over both signals.
"""
import importlib
import signal
import sys


_signalled = []


def _interrupt(signum, frame):
    _signalled.append(signum)
    raise KeyboardInterrupt


def _run(name: str) -> int:
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        main = importlib.import_module(f'turtle_kick.nodes.{name}').main
    except (KeyboardInterrupt, Exception):
        if not _signalled:          # a real error of the import, not one a stop signal caused
            raise
        sys.stderr.write(f'{name}: stopped while starting\n')
        return 0
    return main()


def kick_planner() -> int:
    """Run the kick_planner node."""
    return _run('kick_planner')


def kicker_sim() -> int:
    """Run the kicker_sim node."""
    return _run('kicker_sim')
