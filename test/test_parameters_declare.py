"""declare(): every refusal of a parameter is one NodeConfigError naming it (no ROS needed)."""
from types import SimpleNamespace

import pytest
from rclpy.exceptions import InvalidParameterValueException
from turtle_kick.nodes.parameters import declare, NodeConfigError, Param


class RefusingNode:
    """A node that refuses every declaration with ``reason``: rclpy's range check or a callback."""

    def __init__(self, reason):
        self.reason = reason

    def declare_parameter(self, name, value, descriptor):
        raise InvalidParameterValueException(name, value, self.reason.format(name=name))


COOLDOWN = Param('cooldown', 2.0, 'time after a fire', 's', 0.0, 60.0)
FRAME = Param('frame_id', 'base_link', 'frame of targets')


@pytest.mark.parametrize('param, reason, words', [
    (COOLDOWN, 'Parameter {name} out of range. Min: 0.0, Max: 60.0, value: -1.0',
     "'cooldown' is outside its range [0, 60] s"),
    (COOLDOWN, '{name}: read-only, restart', "'cooldown' was refused: cooldown: read-only"),
    (FRAME, '{name}: read-only, restart', "'frame_id' was refused: frame_id: read-only"),
], ids=['range', 'callback, with a range', 'callback, no range'])
def test_a_refused_parameter_is_one_config_error_naming_it(param, reason, words):
    with pytest.raises(NodeConfigError) as error:
        declare(RefusingNode(reason), (param,))
    assert words in str(error.value), str(error.value)


class AcceptingNode:
    """A node given ``executor:=threaded`` from the command line, the rest left at defaults."""

    def declare_parameter(self, name, value, descriptor):
        return SimpleNamespace(value={'executor': 'threaded'}.get(name, value))


def test_a_string_outside_its_choices_is_refused_with_them():
    choice = Param('executor', 'events', 'what spins the node', choices=('events', 'single'))
    with pytest.raises(NodeConfigError, match="one of events, single, not 'threaded'"):
        declare(AcceptingNode(), (choice,))
    assert declare(AcceptingNode(), (Param('route', 'direct', 'the route'),)) == {
        'route': 'direct'}
