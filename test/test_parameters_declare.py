"""declare(): every refusal of a parameter is one NodeConfigError naming it (no ROS needed)."""
from types import SimpleNamespace

import pytest
from rclpy.exceptions import InvalidParameterValueException
from turtle_kick.nodes.parameters import declare, NodeConfigError, Param


class RefusingNode:
    """A node whose parameter callback refuses every declaration, as a runtime check can."""

    def declare_parameter(self, name, value, descriptor):
        raise InvalidParameterValueException(name, value, f'{name}: read-only, restart')


@pytest.mark.parametrize('param, words', [
    (Param('cooldown', 2.0, 'time after a fire', 's', 0.0, 60.0), 'outside its range [0, 60] s'),
    (Param('frame_id', 'base_link', 'frame of targets'), 'was refused: frame_id: read-only'),
])
def test_a_refused_parameter_is_one_config_error_naming_it(param, words):
    with pytest.raises(NodeConfigError) as error:
        declare(RefusingNode(), (param,))
    assert param.name in str(error.value) and words in str(error.value), str(error.value)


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
