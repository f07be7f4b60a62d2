"""
``main`` of a node executable: ``--help``, spin, and a clean exit, whatever stops it.

Exit codes: 0 after SIGINT, SIGTERM or SIGHUP, at any moment (while importing, constructing or
spinning); 2 for bad ROS arguments (a missing or broken ``--params-file``, ``-p name:=``) or a
parameter or file that keeps the node from starting. Either way one line, no traceback.

rclpy's own signal handler is not installed: it shuts the context down at once, so a node could
neither say that a pending shot is cancelled nor finish constructing without an RCLError. Instead
the stop signals (``entry.STOP_SIGNALS``) only set a flag, at any moment: an exception raised from
a signal handler can land anywhere, in rclpy's C++ code (which can abort the process) or in the
import machinery's lock callbacks (where Python drops it, and an import lock can stay taken: the
process hung). The start looks at the flag after rclpy's init and after constructing the node (a
stop then comes within the ~1 s a start takes), the executor loop, spinning in slices of 0.1 s, on
each slice; then the node's ``on_stop()`` (if it has one) runs while the context is still up. A
signal while the node's modules were imported counts too (:mod:`turtle_kick.nodes.entry`).
Unknown parameters and misspelled node selectors are warned about once the node is up
(:mod:`turtle_kick.nodes.params_files`). Before it spins, what the start left alive is kept out of
the garbage collector's scans (:func:`~turtle_kick.nodes.heap.freeze_heap`).
"""
from __future__ import annotations

import argparse
import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from turtle_kick.files.config import ConfigError
from turtle_kick.model.map.static_map import StaticMapError
from turtle_kick.nodes import entry
from turtle_kick.nodes.executors import make_executor, PARAMETER as EXECUTOR
from turtle_kick.nodes.heap import freeze_heap
from turtle_kick.nodes.parameters import NodeConfigError
from turtle_kick.nodes.params_files import startup_warnings

EPILOG = ('ROS arguments follow --ros-args: -p NAME:=VALUE, --params-file FILE (e.g. '
          'config/{name}.yaml), -r __ns:=/robot2 (one namespace per robot).')
SPIN_SLICE = 0.1   # s: the longest a stop signal waits to be seen


class _StopSignal:
    """The handler of the stop signals: it sets ``requested``."""

    def __init__(self):
        self.requested = bool(entry.signalled)
        for signum in entry.STOP_SIGNALS:
            signal.signal(signum, self)

    def __call__(self, signum, frame):
        self.requested = True


def _ros_error(error: Exception) -> str:
    """Return the first line of an rcl error, without rcl's source locations."""
    text = str(error).splitlines()[0].split(', at /')[0]
    return text.removeprefix('Failed to parse ROS arguments: ')


def run_node(node_class, name: str, params, args: list[str] | None = None, tunable=()) -> int:
    """
    Create ``node_class()`` and spin it until a stop signal; return the exit code.

    ``params`` (the node's :class:`~turtle_kick.nodes.parameters.Param` tuple) is listed by
    ``--help`` (those named in ``tunable`` as changeable at runtime, the others read-only) and
    names the parameters that unknown ones are checked against; the node must have declared
    ``executor`` (:mod:`turtle_kick.nodes.executors`), which picks what spins it.
    """
    args = sys.argv if args is None else args
    logger = rclpy.logging.get_logger(name)
    stop = _StopSignal()
    node = executor = None
    try:
        try:
            _parser(node_class, name, params, tunable).parse_args(remove_ros_args(args)[1:])
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except rclpy_implementation.RCLError as error:
            sys.stderr.write(f'{name}: cannot start: {_ros_error(error)}\n')
            return 2
        if stop.requested:
            logger.info('stopped while starting')
            return 0
        node = node_class()
        for line in startup_warnings(args, name, [param.name for param in params]):
            node.get_logger().warn(line)
        executor = make_executor(node.get_parameter(EXECUTOR.name).value, node.get_logger())
        executor.add_node(node)
        freeze_heap()
        while rclpy.ok() and not stop.requested:
            executor.spin_once(timeout_sec=SPIN_SLICE)
        if stop.requested and hasattr(node, 'on_stop'):
            node.on_stop()
    except ExternalShutdownException:
        if hasattr(node, 'on_stop'):
            node.on_stop()
    except (NodeConfigError, ConfigError, StaticMapError) as error:
        logger.fatal(f'cannot start: {error}')
        return 2
    finally:
        for signum in entry.STOP_SIGNALS:       # a second Ctrl-C must not interrupt the clean-up
            signal.signal(signum, signal.SIG_IGN)
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _parser(node_class, name: str, params, tunable) -> argparse.ArgumentParser:
    listing = '\n'.join(f'  {p.name} (default {p.default!r}): '
                        f'{p.descriptor(p.name in tunable).description}' for p in params)
    return argparse.ArgumentParser(
        prog=name, description=node_class.__doc__.strip().splitlines()[0],
        epilog=f'{EPILOG.format(name=name)}\n\nparameters:\n{listing}',
        formatter_class=argparse.RawDescriptionHelpFormatter)
