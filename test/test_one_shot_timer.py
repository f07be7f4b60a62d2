"""
OneShotTimer (turtle_kick/nodes/timers.py): one call, however often the executor runs the timer.

On a loaded machine kicker_sim's executor ran the timer of a kick held for its fire time three
times, after the first call had destroyed it: three kicks for one fire (the second and third
with an empty capacitor, a ball left lying). The fake node's executor here runs a timer's
callback as often as the test says, destroyed or not.
"""
from turtle_kick.nodes.timers import OneShotTimer


class FakeNode:
    """create_timer / destroy_timer of an rclpy node; ``expire(n)`` runs each callback n times."""

    def __init__(self):
        self.timers, self.destroyed = [], []

    def create_timer(self, period, callback):
        self.timers.append((period, callback))
        return len(self.timers) - 1

    def destroy_timer(self, timer):
        self.destroyed.append(timer)

    def expire(self, times: int) -> None:
        for _, callback in self.timers:
            for _ in range(times):
                callback()


def test_three_expiries_call_it_once_and_destroy_the_timer_once():
    node, calls = FakeNode(), []
    timer = OneShotTimer(node, 0.02, lambda: calls.append('kick'))
    assert timer.pending and node.timers[0][0] == 0.02
    node.expire(3)
    assert calls == ['kick'] and node.destroyed == [0] and not timer.pending


def test_a_cancelled_one_is_never_called_and_a_late_cancel_changes_nothing():
    node, calls = FakeNode(), []
    timer = OneShotTimer(node, 0.5, lambda: calls.append('learn'))
    timer.cancel()
    node.expire(2)
    assert calls == [] and node.destroyed == [0] and not timer.pending
    fired = OneShotTimer(node, 0.5, lambda: calls.append('learn'))
    node.expire(1)
    fired.cancel()
    assert calls == ['learn'] and node.destroyed == [0, 1]
