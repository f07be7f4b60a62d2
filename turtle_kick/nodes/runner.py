"""
``main`` of a node executable: ``--help``, spin, and a clean exit on SIGINT.

Exit codes: 0 after SIGINT/SIGTERM (rclpy's signal handler shuts the context down and the spin
ends with ExternalShutdownException, or KeyboardInterrupt if the signal came first), 2 for a
parameter or file that keeps the node from starting (one line on the log, no traceback).
"""
from __future__ import annotations

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args
from turtle_kick.config import ConfigError
from turtle_kick.model.map.static_map import StaticMapError
from turtle_kick.nodes.parameters import NodeConfigError

EPILOG = ('ROS arguments follow --ros-args: -p NAME:=VALUE, --params-file FILE (e.g. '
          'config/{name}.yaml), -r __ns:=/robot2 (one namespace per robot).')


def run_node(node_class, name: str, params, args: list[str] | None = None) -> int:
    """
    Create ``node_class()`` and spin it until shutdown; returns the exit code.

    ``params`` (the node's :class:`~turtle_kick.nodes.parameters.Param` tuple) is listed by
    ``--help``.
    """
    args = sys.argv if args is None else args
    listing = '\n'.join(f'  {p.name} (default {p.default!r}): {p.descriptor().description}'
                        for p in params)
    parser = argparse.ArgumentParser(prog=name,
                                     description=node_class.__doc__.strip().splitlines()[0],
                                     epilog=f'{EPILOG.format(name=name)}\n\n'
                                            f'parameters:\n{listing}',
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.parse_args(remove_ros_args(args)[1:])
    rclpy.init(args=args)
    node = None
    try:
        node = node_class()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (NodeConfigError, ConfigError, StaticMapError) as error:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {error}')
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
