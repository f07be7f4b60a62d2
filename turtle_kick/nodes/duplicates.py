"""
A second kick_planner in one namespace: two duty-cycle commands, two kicks, for one target.

A planner started twice by mistake is a real field failure (the second kick goes off at
whatever the capacitor has left). Every planner therefore looks at the ROS graph before it
fires and refuses while any other node publishes on its ``kicker/duty_cycle_cmd``.
"""
from __future__ import annotations


def other_publishers(node, publisher) -> list[str]:
    """
    Return the full names of the other nodes publishing on ``publisher``'s topic.

    Two nodes of the same name in one namespace are told apart by counting: one publisher of
    the node's own name is the node itself, any more are others.
    """
    own = node.get_fully_qualified_name()
    names = []
    for info in node.get_publishers_info_by_topic(publisher.topic_name):
        names.append(f'{info.node_namespace.rstrip("/")}/{info.node_name}')
    if own in names:
        names.remove(own)
    return sorted(names)


class DuplicateGuard:
    """
    Watch the graph once a second, and on demand, for other publishers on ``publisher``.

    ``current`` is the latest answer. When it changes, the change is logged (an ERROR naming
    the other nodes, or that they are gone) and ``on_change(others)`` is called.
    """

    PERIOD = 1.0   # s

    def __init__(self, node, publisher, on_change):
        self.node, self.publisher, self.on_change = node, publisher, on_change
        self.current: list[str] = []
        self.timer = node.create_timer(self.PERIOD, self.check)

    def check(self) -> list[str]:
        """Return (and remember) the other publishers now, logging a change."""
        others = other_publishers(self.node, self.publisher)
        if others != self.current:
            self.current = others
            if others:
                self.node.get_logger().error(
                    f'will not fire: another node publishes on {self.publisher.topic_name}: '
                    f'{", ".join(others)} (a second kick_planner started by mistake?)')
            else:
                self.node.get_logger().info(f'the only publisher on {self.publisher.topic_name} '
                                            'again')
            self.on_change(others)
        return others
