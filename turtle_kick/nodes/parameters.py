"""
Declared node parameters: a description with the unit, a range, read once at start-up.

Every parameter is declared with a ParameterDescriptor whose FloatingPointRange or IntegerRange
makes rclpy refuse an out-of-range value from ``--params-file`` or ``-p`` at declaration. The
nodes read their parameters when they start and mark them read-only: a kicker does not change
its tuning mid-shot; restart the node to change one.
"""
from __future__ import annotations

from dataclasses import dataclass

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException


class NodeConfigError(ValueError):
    """A parameter (or a file it names) that keeps the node from starting."""


@dataclass(frozen=True)
class Param:
    """One parameter: ``unit`` is appended to the description; ``low``/``high`` bound numbers."""

    name: str
    default: bool | float | int | str
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None

    def descriptor(self) -> ParameterDescriptor:
        unit = f' [{self.unit}]' if self.unit else ''
        descriptor = ParameterDescriptor(name=self.name, description=self.description + unit,
                                         read_only=True)
        if self.low is None:
            return descriptor
        if isinstance(self.default, int) and not isinstance(self.default, bool):
            descriptor.integer_range = [IntegerRange(from_value=int(self.low),
                                                     to_value=int(self.high), step=1)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                                  to_value=float(self.high))]
        return descriptor


def declare(node, params: tuple[Param, ...]) -> dict:
    """
    Declare ``params`` on ``node`` and return their values by name.

    Raises :class:`NodeConfigError` naming the parameter, its range and unit for a value of the
    wrong type or out of range.
    """
    values = {}
    for param in params:
        try:
            values[param.name] = node.declare_parameter(
                param.name, param.default, param.descriptor()).value
        except InvalidParameterTypeException:
            kind = {float: 'a float (with a decimal point)', int: 'an integer',
                    str: 'a string', bool: 'true or false'}[type(param.default)]
            raise NodeConfigError(f'parameter {param.name!r} must be {kind}') from None
        except InvalidParameterValueException:
            bounds = f'[{param.low:g}, {param.high:g}] {param.unit}'.rstrip()
            raise NodeConfigError(
                f'parameter {param.name!r} is outside its range {bounds}') from None
    return values
