"""Load the goal (``field.yaml``), the opponents (``keeper.yaml``) and the spread of a kick."""
from __future__ import annotations

from dataclasses import dataclass
import os

from turtle_kick.files.config import load_section
from turtle_kick.model.shooting.goal import Goal
from turtle_kick.model.shooting.opponents import FieldPlayer, Keeper


@dataclass(frozen=True)
class SpreadDefaults:
    """The configured spread of a kick (config/shooting.yaml ``spread``)."""

    lever_angle_sd: float
    capacitor_voltage_sd: float
    launch_velocity_sd: float
    minimum_shots: float


def load_goal(file: str | os.PathLike = 'field.yaml') -> Goal:
    return load_section(Goal, 'goal', file)


def load_opponents(file: str | os.PathLike = 'keeper.yaml') -> tuple[Keeper, FieldPlayer]:
    return load_section(Keeper, 'keeper', file), load_section(FieldPlayer, 'field_player', file)


def load_spread(file: str | os.PathLike = 'shooting.yaml') -> SpreadDefaults:
    return load_section(SpreadDefaults, 'spread', file)
