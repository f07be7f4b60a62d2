"""Listeners (turtle_kick/nodes/listeners.py): a heard topic is not asked again per target."""
from turtle_kick.nodes import topics
from turtle_kick.nodes.listeners import Listeners

LEVER, DUTY = topics.LEVER_ANGLE_CMD, topics.DUTY_CYCLE_CMD


class FakePublisher:
    def __init__(self, node, name, matched):
        self.node, self.topic_name, self.matched = node, name, matched

    def get_subscription_count(self):
        self.node.queries += 1
        return self.node.matched[self.topic_name]


class FakeNode:
    """The graph of a node: matched and discovered subscriptions per topic, queries counted."""

    def __init__(self):
        self.matched = {LEVER: 0, DUTY: 0}
        self.discovered = {LEVER: 0, DUTY: 0}
        self.queries, self.publishers, self.timers = 0, {}, []

    def create_publisher(self, message_type, name, qos, event_callbacks):
        self.publishers[name] = FakePublisher(self, name, event_callbacks.matched)
        return self.publishers[name]

    def count_subscribers(self, name):
        self.queries += 1
        return self.discovered[name]

    def create_timer(self, period, callback):
        self.timers.append((period, callback))

    def join(self, name, matched=True):
        """Let a subscription on ``name`` be discovered and, if ``matched``, match (its event)."""
        self.discovered[name] += 1
        if matched:
            self.matched[name] += 1
            self.publishers[name].matched(None)

    def leave(self, name, event=True):
        self.discovered[name] -= 1
        self.matched[name] -= 1
        if event:
            self.publishers[name].matched(None)


def test_a_deaf_topic_is_asked_each_time_and_a_heard_one_only_after_a_match_changes():
    node = FakeNode()
    listeners = Listeners(node, (LEVER, DUTY))
    assert set(listeners.publishers) == {LEVER, DUTY}
    assert listeners.deaf(LEVER, DUTY) == [LEVER, DUTY]
    asked = node.queries
    assert listeners.deaf(LEVER, DUTY) == [LEVER, DUTY] and node.queries > asked
    node.join(LEVER)
    node.join(DUTY)
    assert listeners.deaf(LEVER, DUTY) == []             # a kicker that just came: heard at once
    asked = node.queries
    for _ in range(5):
        assert listeners.deaf(LEVER, DUTY) == []
    assert node.queries == asked                         # no graph query while nothing changed
    node.leave(DUTY)                                     # the kicker's fire subscription goes
    assert listeners.deaf(LEVER, DUTY) == [DUTY] and node.queries > asked
    node.join(DUTY)
    assert listeners.deaf(DUTY) == []
    node.leave(DUTY, event=False)                        # its event not delivered yet
    assert listeners.deaf(DUTY) == []                    # known as heard, as a target finds it
    assert listeners.deaf(DUTY, fresh=True) == [DUTY]    # the fire asks afresh
    assert listeners.deaf(DUTY) == [DUTY]                # and the next target knows it


def test_a_subscription_still_joining_leaves_the_topic_deaf_and_the_recheck_finds_a_silent_loss():
    node = FakeNode()
    listeners = Listeners(node, (LEVER,))
    node.join(LEVER)
    node.join(LEVER, matched=False)                      # discovered, not matched yet
    assert listeners.deaf(LEVER) == [LEVER]
    node.matched[LEVER] += 1
    node.publishers[LEVER].matched(None)
    assert listeners.deaf(LEVER) == []
    (period, recheck), = node.timers
    assert period == Listeners.PERIOD
    node.leave(LEVER, event=False)
    node.leave(LEVER, event=False)                       # gone without an event reaching us
    assert listeners.deaf(LEVER) == []                   # still known as heard ...
    recheck()
    assert listeners.deaf(LEVER) == [LEVER]              # ... until the re-check asks
