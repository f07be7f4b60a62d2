"""
Parameters a team tunes on the field, changed at runtime through the parameter services.

rclpy itself refuses a value of the wrong type, one outside the descriptor's range and any
change to a read-only parameter (the files, frames and rates a node reads once: those need a
restart, and their descriptions say so). :class:`RuntimeParameters` adds what rclpy cannot
know: the consistency of the set (``settle_time`` within ``settle_timeout``, a known route),
checked in an on-set-parameters callback that refuses a change with the reason; an accepted
change is applied by a post-set callback, so a shot planned after it uses the new values.
The same check runs at start-up, where a failure keeps the node from starting.
"""
from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from turtle_kick.model.map.inversion import ROUTES

#: kick_planner parameters that can change while it runs.
PLANNER_TUNABLE = frozenset({
    'bounces', 'route', 'compensate', 'max_sensor_age', 'max_target_age', 'lever_tolerance',
    'settle_tolerance', 'settle_time', 'settle_timeout', 'cooldown'})


def check_planner(values: dict) -> str | None:
    """Why the kick_planner parameters ``values`` do not fit together, or None."""
    if values['route'] not in ROUTES:
        return f"parameter 'route' must be one of {', '.join(ROUTES)}, not {values['route']!r}"
    if values['settle_time'] > values['settle_timeout']:
        return (f"parameter 'settle_time' ({values['settle_time']:g} s) must not exceed "
                f"'settle_timeout' ({values['settle_timeout']:g} s): the lever could never "
                'settle in time')
    if values.get('use_odometry') and values.get('learn'):
        return ("parameter 'learn' must be false with 'use_odometry': the online correction "
                "learns from flights seen from a standing robot, and a moving robot's are in the "
                'world frame (doc/moving.md)')
    return None


class RuntimeParameters:
    """
    Validate (``check(values) -> reason or None``) and apply (``apply(names)``) changes.

    ``values`` is the node's dict of parameter values; it is updated in place once a change
    is accepted, before ``apply`` is called with the names that changed.
    """

    def __init__(self, node, values: dict, tunable, check, apply):
        self.values, self.tunable = values, frozenset(tunable)
        self.check, self.apply = check, apply
        self.logger = node.get_logger()
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._accepted)

    def _validate(self, parameters) -> SetParametersResult:
        changes = {parameter.name: parameter.value for parameter in parameters}
        fixed = sorted(set(changes) - self.tunable)
        if fixed:
            return SetParametersResult(successful=False, reason=(
                f'{", ".join(fixed)}: read-only, restart the node to change'))
        reason = self.check({**self.values, **changes})
        if reason is not None:
            self.logger.warn(f'parameter change refused: {reason}')
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def _accepted(self, parameters) -> None:
        changes = {parameter.name: parameter.value for parameter in parameters}
        self.values.update(changes)
        self.logger.info('parameters changed: ' + ', '.join(
            f'{name} = {value!r}' for name, value in changes.items()))
        self.apply(set(changes))
