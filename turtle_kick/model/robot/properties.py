"""All parameters of one robot and its ball, and the input box U of eq. (23)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from turtle_kick.model.ball import Ball
from turtle_kick.model.robot.contact import BallContact
from turtle_kick.model.robot.handling import BallHandler
from turtle_kick.model.robot.lever import ShootingLever
from turtle_kick.model.robot.solenoid import Solenoid


@dataclass(frozen=True)
class InputBox:
    """
    The reachable robot inputs U (eq. 23): inclusive (min, max) of each input.

    Duty cycle [1], lever angle theta_1 [rad] (see :mod:`turtle_kick.model.robot.lever`), ball
    offset x and y [m] from the nominal centred, fully retracted ball, capacitor voltage [V].
    """

    duty_cycle: tuple[float, float] = (0.0, 1.0)
    lever_angle: tuple[float, float] = (-0.6, 1.1)
    ball_offset_x: tuple[float, float] = (0.0, 0.03)
    ball_offset_y: tuple[float, float] = (-0.02, 0.02)
    capacitor_voltage: tuple[float, float] = (0.0, 450.0)

    def __post_init__(self):
        for name in self.names():
            low, high = getattr(self, name)
            if not low <= high:
                raise ValueError(f'{name}: range must be [min, max], got {[low, high]}')
        if not (0 <= self.duty_cycle[0] and self.duty_cycle[1] <= 1):
            raise ValueError('duty_cycle must lie within [0, 1]')
        if self.capacitor_voltage[0] < 0:
            raise ValueError('capacitor_voltage must be >= 0')

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return ('duty_cycle', 'lever_angle', 'ball_offset_x', 'ball_offset_y',
                'capacitor_voltage')

    def check(self, **inputs) -> None:
        """Raise ValueError naming the first input (scalar or array) that leaves the box."""
        for name, value in inputs.items():
            low, high = getattr(self, name)
            value = np.asarray(value, dtype=float)
            outside = ~((value >= low) & (value <= high))
            if outside.any():
                raise ValueError(f'{name.replace("_", " ")} {value[outside].ravel()[0]:g} is '
                                 f'outside the input range [{low:g}, {high:g}]')


@dataclass(frozen=True)
class Robot:
    """The ball (Table II) and the robot's handler, kicker and contact parameters."""

    ball: Ball = field(default_factory=Ball)
    handler: BallHandler = field(default_factory=BallHandler)
    solenoid: Solenoid = field(default_factory=Solenoid)
    lever: ShootingLever = field(default_factory=ShootingLever)
    contact: BallContact = field(default_factory=BallContact)
    inputs: InputBox = field(default_factory=InputBox)
