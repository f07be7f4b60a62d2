"""
An executor spun on a thread of its own, for a node that is not the process's main one.

The demo's client and the tests' recording node spin so. ``executor.shutdown()`` from another
thread while the spinning thread waits can touch the executor's guard conditions after they are
gone (ros2/rclpy#968: a traceback at the end of a run), so the thread spins in short
``spin_once`` slices and :meth:`BackgroundSpin.close` ends that loop first, then shuts the
executor down.
"""
from __future__ import annotations

import threading

from rclpy.executors import ExternalShutdownException

#: The longest a spin slice waits for work [s]: how long close() may wait for the loop.
SLICE = 0.05


class BackgroundSpin:
    """Spin ``executor`` on a daemon thread until :meth:`close`."""

    def __init__(self, executor):
        self.executor = executor
        self._closing = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        try:
            while not self._closing.is_set():
                self.executor.spin_once(timeout_sec=SLICE)
        except ExternalShutdownException:
            pass

    def close(self, timeout: float = 10.0) -> None:
        """End the spin loop, then shut the executor down."""
        self._closing.set()
        self.thread.join(timeout=timeout)
        self.executor.shutdown()
