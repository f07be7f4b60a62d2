"""
A bare node that answers each ``bench/ping`` with a ``bench/pong`` (std_msgs/Float64).

The reference for the node benchmark: the round trip bench -> echo -> bench across two
processes is what rclpy and DDS cost on this machine without any work in the callback, spun as
the nodes are (:func:`turtle_kick.nodes.runner.run_node`, parameter ``executor``), with the QoS
of the commands. Run as ``python -m turtle_kick.bench.echo --ros-args -r __ns:=/bench``.
"""
from __future__ import annotations

from rclpy.node import Node
from std_msgs.msg import Float64
from turtle_kick.nodes.executors import PARAMETER as EXECUTOR
from turtle_kick.nodes.parameters import declare
from turtle_kick.nodes.runner import run_node
from turtle_kick.nodes.topics import COMMAND

PING, PONG = 'bench/ping', 'bench/pong'


class Echo(Node):
    """Publish every Float64 received on bench/ping on bench/pong."""

    def __init__(self):
        super().__init__('bench_echo')
        declare(self, (EXECUTOR,))
        publisher = self.create_publisher(Float64, PONG, COMMAND)
        self.create_subscription(Float64, PING, publisher.publish, COMMAND)
        self.get_logger().info('ready: echo')


def main(args=None) -> int:
    return run_node(Echo, 'bench_echo', (EXECUTOR,), args)


if __name__ == '__main__':
    raise SystemExit(main())
