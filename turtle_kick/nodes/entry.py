"""
Console-script entry points of the node executables, safe against an early Ctrl-C.

The node modules import rclpy, numpy and scipy, which takes a while; a stop signal (SIGINT,
SIGTERM, or SIGHUP: the terminal closed) in that time must end the process with one line and exit
code 0, like a stop once the node runs (:mod:`turtle_kick.nodes.runner`), not with an import
traceback. The signal only notes itself (``signalled``): an exception raised into the import would
land in whatever it is doing (an extension module turned it into an ImportError, a class body into
a RuntimeError, an import lock's callback dropped it and left the lock taken). The import finishes,
then the process stops. This module imports only the standard library before it takes over the
signals.
"""
import importlib
import signal
import sys


#: The signals that stop a node cleanly (the open shot log written, exit code 0).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: The stop signals received before the node's runner took them over.
signalled = []


def _note(signum, frame):
    signalled.append(signum)


def _run(name: str) -> int:
    for signum in STOP_SIGNALS:
        signal.signal(signum, _note)
    main = importlib.import_module(f'turtle_kick.nodes.{name}').main
    if signalled:
        sys.stderr.write(f'{name}: stopped while starting\n')
        return 0
    return main()


def kick_planner() -> int:
    """Run the kick_planner node."""
    return _run('kick_planner')


def kicker_sim() -> int:
    """Run the kicker_sim node."""
    return _run('kicker_sim')


def opponents_sim() -> int:
    """Run the opponents_sim node."""
    return _run('opponents_sim')
