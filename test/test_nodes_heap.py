"""
Every node keeps what its start left alive out of the garbage collector's scans.

``run_node`` freezes the heap before it spins (:mod:`turtle_kick.nodes.heap`): a full collection
of a kick_planner's heap after its start took 27-29 ms on this machine, 0.01 ms frozen. A small
node run by ``run_node`` in a process of its own (its rclpy context and signals) reads the count
from its first timer.
"""
import subprocess
import sys
import textwrap

PROBE = textwrap.dedent('''
    import gc
    import os
    import signal
    import sys

    from rclpy.node import Node
    from turtle_kick.nodes.runner import run_node


    class Probe(Node):
        """Print the frozen objects' count once spinning, then stop as Ctrl-C does."""

        def __init__(self):
            super().__init__('heap_probe')
            self.declare_parameter('executor', 'single')
            self.timer = self.create_timer(0.05, self.once)

        def once(self):
            self.timer.cancel()
            print('frozen', gc.get_freeze_count(), flush=True)
            os.kill(os.getpid(), signal.SIGINT)


    sys.exit(run_node(Probe, 'heap_probe', ()))
''')


def test_a_node_spins_with_the_heap_of_its_start_frozen():
    done = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    count = int(done.stdout.split('frozen', 1)[1].split()[0])
    assert count > 10_000                              # rclpy, numpy and the package's modules
