"""BackgroundSpin (turtle_kick/nodes/background_spin.py): a node spun on a thread, closed so."""
import threading

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from turtle_kick.nodes.background_spin import BackgroundSpin


def test_it_runs_the_nodes_callbacks_and_ends_its_thread_before_the_executor():
    context = Context()
    rclpy.init(context=context)
    try:
        node = Node('background_spin_test', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        ticked = threading.Event()
        node.create_timer(0.01, ticked.set)
        spin = BackgroundSpin(executor)
        assert ticked.wait(10.0)
        spin.close()
        assert not spin.thread.is_alive()
        ticked.clear()
        assert not ticked.wait(0.1)                  # ten timer periods: nothing spins it now
        node.destroy_node()
    finally:
        context.try_shutdown()
