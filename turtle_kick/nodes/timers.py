"""
A callback run once after a delay, on an rclpy timer.

rclpy's timers are periodic. A node that wants one call (kicker_sim's kick held for its fire
time, the end of a learning window) destroys the timer in its callback, but an executor that
falls behind, on a loaded machine, runs the callback once for each period that passed, even
after the timer was destroyed: kicker_sim then kicked three times for one fire (the second and
third with an empty capacitor). :class:`OneShotTimer` runs it once, and never after
:meth:`~OneShotTimer.cancel`.
"""
from __future__ import annotations


class OneShotTimer:
    """Call ``callback()`` once, ``delay`` seconds from now, unless cancelled before."""

    def __init__(self, node, delay: float, callback):
        self._node, self._callback = node, callback
        self._timer = node.create_timer(delay, self._fire)

    @property
    def pending(self) -> bool:
        """Whether the call is still to come."""
        return self._timer is not None

    def cancel(self) -> None:
        """Drop the call (nothing if it came already)."""
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None

    def _fire(self) -> None:
        if self._timer is None:          # a late expiry after the call or the cancel
            return
        self.cancel()
        self._callback()
