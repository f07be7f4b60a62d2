"""
Declared node parameters: a description with the unit, a range, and whether it is read-only.

Every parameter is declared with a ParameterDescriptor whose FloatingPointRange or IntegerRange
makes rclpy refuse an out-of-range value from ``--params-file`` or ``-p`` at declaration, and
at runtime. Those a node names as tunable can change at runtime through the parameter services
(validated by :mod:`turtle_kick.nodes.runtime_parameters`); the others (files, frames, rates)
are read-only and their description says that a change needs a restart.
"""
from __future__ import annotations

from dataclasses import dataclass

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException


class NodeConfigError(ValueError):
    """A parameter (or a file it names) that keeps the node from starting."""


@dataclass(frozen=True)
class Param:
    """
    One parameter and its limits.

    ``unit`` is appended to the description; ``low``/``high`` bound numbers; ``choices`` (if
    any) are the only values a string may take.
    """

    name: str
    default: bool | float | int | str
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()

    def descriptor(self, tunable: bool = False) -> ParameterDescriptor:
        """Return the descriptor: description with unit, range, read-only unless ``tunable``."""
        unit = f' [{self.unit}]' if self.unit else ''
        access = ' (tunable at runtime)' if tunable else ' (read-only: restart to change)'
        descriptor = ParameterDescriptor(name=self.name,
                                         description=self.description + unit + access,
                                         read_only=not tunable)
        if self.choices:
            descriptor.additional_constraints = f'one of: {", ".join(self.choices)}'
        if self.low is None:
            return descriptor
        if isinstance(self.default, int) and not isinstance(self.default, bool):
            descriptor.integer_range = [IntegerRange(from_value=int(self.low),
                                                     to_value=int(self.high), step=1)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                                  to_value=float(self.high))]
        return descriptor


def declare(node, params: tuple[Param, ...], tunable=()) -> dict:
    """
    Declare ``params`` on ``node`` and return their values by name.

    The parameters named in ``tunable`` are writable at runtime, the others read-only.

    Raises :class:`NodeConfigError` naming the parameter, its range and unit for a value of the
    wrong type or out of range, or its choices for a string that is none of them.
    """
    values = {}
    for param in params:
        try:
            values[param.name] = node.declare_parameter(
                param.name, param.default, param.descriptor(param.name in tunable)).value
        except InvalidParameterTypeException:
            kind = {float: 'a float (with a decimal point)', int: 'an integer',
                    str: 'a string', bool: 'true or false'}[type(param.default)]
            raise NodeConfigError(f'parameter {param.name!r} must be {kind}') from None
        except InvalidParameterValueException as error:
            reason = str(error).split('Reason: ', 1)[-1]
            if param.low is None or 'range' not in reason:     # refused by a callback
                raise NodeConfigError(f'parameter {param.name!r} was refused: {reason}') from None
            bounds = f'[{param.low:g}, {param.high:g}] {param.unit}'.rstrip()
            raise NodeConfigError(
                f'parameter {param.name!r} is outside its range {bounds}') from None
        if param.choices and values[param.name] not in param.choices:
            raise NodeConfigError(f'parameter {param.name!r} must be one of '
                                  f'{", ".join(param.choices)}, not {values[param.name]!r}')
    return values
