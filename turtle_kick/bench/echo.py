"""
A bare rclpy node that answers each ``bench/ping`` with a ``bench/pong`` (std_msgs/Float64).

The reference for the node benchmark: the round trip bench -> echo -> bench across two
processes is what rclpy and DDS cost on this machine without any work in the callback, spun as
the nodes are (:func:`rclpy.spin`), with the QoS of the commands. Run as
``python -m turtle_kick.bench.echo --ros-args -r __ns:=/bench``.
"""
from __future__ import annotations

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Float64
from turtle_kick.nodes.topics import COMMAND

PING, PONG = 'bench/ping', 'bench/pong'


class Echo(Node):
    """Publish every Float64 received on ``bench/ping`` on ``bench/pong``."""

    def __init__(self):
        super().__init__('bench_echo')
        publisher = self.create_publisher(Float64, PONG, COMMAND)
        self.create_subscription(Float64, PING, publisher.publish, COMMAND)
        self.get_logger().info('ready: echo')


def main(args=None) -> int:
    rclpy.init(args=sys.argv if args is None else args)
    node = Echo()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
