"""
What spins a node: the parameter ``executor`` of every node run by :func:`~.runner.run_node`.

``events`` (default): rclpy's EventsExecutor (``rclpy.experimental``, Jazzy 7.1 on). It queues
the middleware's events and dispatches them in C++, where the SingleThreadedExecutor rebuilds a
wait set of every subscription, timer, service and event handler in Python for each message:
with kick_planner's ~25 entities ~0.3 ms a message here (``turtle-kick bench``). Its limits in
rclpy 7.1.6, which the nodes keep to: no guard conditions; a subscription callback that takes
the MessageInfo raises SystemError; its ``spin()`` kept a core busy without taking messages, so
it is spun, as the runner always did, by ``spin_once`` slices. ``single``: the
SingleThreadedExecutor, the fallback where the EventsExecutor is missing or misbehaves.
"""
from __future__ import annotations

from rclpy.executors import SingleThreadedExecutor
from turtle_kick.nodes.parameters import Param

try:        # imported with the node, not after it: no import once a node stands
    from rclpy.experimental import EventsExecutor
except ImportError:
    EventsExecutor = None

PARAMETER = Param('executor', 'events', "what spins the node: 'events' (rclpy's "
                  "EventsExecutor, the fastest), or 'single' (its SingleThreadedExecutor)",
                  choices=('events', 'single'))


def make_executor(kind: str, logger):
    """Return an executor of ``kind`` (one of ``PARAMETER.choices``) for the global context."""
    if kind == 'events':
        if EventsExecutor is not None:
            return EventsExecutor()
        logger.warn('this rclpy has no EventsExecutor: spinning with the SingleThreadedExecutor')
    return SingleThreadedExecutor()
