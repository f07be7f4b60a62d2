"""
The robot-ball interaction (paper section III): handler, solenoid, lever, contact, kicker.

:class:`Robot` and :class:`InputBox` (eq. 23's U) are re-exported here.
"""
from turtle_kick.model.robot.properties import InputBox, Robot

__all__ = ['InputBox', 'Robot']
