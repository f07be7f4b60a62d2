"""
Whether a kicker listens to the planner's commands, without a graph query on each target.

The commands are reliable but volatile: one published before the kicker's subscription has
matched the publisher never reaches it. A topic counts as heard when it has a matched
subscription and every subscription the node has discovered on it has matched (one that is
known but not yet matched is still joining). Asking the graph costs ~15 us a topic, and
~0.2 ms on a core that ran something else meanwhile (a target after a pause): more than the
rest of the target's checks. So a topic found heard stays heard until a subscription matches
or leaves its publisher (the publisher's matched event) or the once-a-second re-check finds
otherwise; a topic found deaf is asked again each time, so a kicker that has just come up is
heard at once.
"""
from __future__ import annotations

import functools

from turtle_kick.nodes import topics


def _heard_now(node, publisher) -> bool:
    """Return True if ``publisher`` has a matched subscription and every one discovered matched."""
    matched = publisher.get_subscription_count()
    return matched > 0 and matched >= node.count_subscribers(publisher.topic_name)


class Listeners:
    """The node's publishers on command topics, and which of them a kicker is known to hear."""

    PERIOD = 1.0   # s: the re-check of the topics found heard

    def __init__(self, node, names):
        self.node = node
        self.publishers = {name: topics.publisher(node, name, matched=functools.partial(
            self._changed, name)) for name in names}
        self._heard: set[str] = set()
        self.timer = node.create_timer(self.PERIOD, self.recheck)

    def deaf(self, *names: str, fresh: bool = False) -> list[str]:
        """Return those of ``names`` on which no kicker listens now (``fresh``: ask each)."""
        deaf = []
        for name in names:
            if name in self._heard and not fresh:
                continue
            if _heard_now(self.node, self.publishers[name]):
                self._heard.add(name)
            else:
                self._heard.discard(name)
                deaf.append(name)
        return deaf

    def recheck(self) -> None:
        """Ask the graph again for each topic found heard."""
        self.deaf(*self._heard, fresh=True)

    def _changed(self, name: str, _status) -> None:
        """Forget that ``name`` is heard: a subscription matched or left its publisher."""
        self._heard.discard(name)
