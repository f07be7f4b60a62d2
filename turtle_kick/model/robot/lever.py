"""
Shooting lever driven by the plunger: kinematics and equation of motion (eq. 19, Fig. 6).

Geometry, in the robot's x-z symmetry plane (the lever moves only there). Hinge 1 is fixed to
the robot at H1. The height arm H1 -> H2 of length l_1 makes the *lever angle* theta_1 with the
forward horizontal, positive upwards: H2 = H1 + l_1 (cos theta_1, sin theta_1). It is set
before the kick and locked during it. A larger lever angle lifts hinge 2 and with it the tip:
the lowest setting (the smallest angle) meets the ball well below its centre (a lob with
backspin), the highest close to the centre (a flat shot).

The lever turns about hinge 2. Its face is the straight line from H2 through the plunger's tip
P(s) = P_0 + s d, d = (cos theta_3, sin theta_3), where the plunger's bearing touches it
(assumption (3): the bearing transmits only a force normal to the face). So, with
r = P - H2, rho = |r| and the unit vector e = r / rho = (sin psi, -cos psi) (psi the lever's
swing from hanging straight down, positive when the tip moves forward), the stroke s is the
single coordinate of plunger and lever (assumption (2): planar motion, plunger along s). The tip
sits at distance l_t from H2, at the fixed angle theta_t from the face (a bent lever):
T = H2 + l_t u, u = (sin(psi + theta_t), -cos(psi + theta_t)). With the face normal
n_f = (cos psi, sin psi):

    dpsi/ds = g = (d . n_f) / rho,      dg/ds = -2 (d . e)(d . n_f) / rho^2
    dT/dpsi = j = l_t (cos(psi + theta_t), sin(psi + theta_t))

(from the constraint (P - H2) . n_f = 0 and d rho/ds = d . e). Force and moment balance
(assumptions (1) rigid parts, (3) no friction in hinges, bearing or plunger guide): the
plunger, m_p s'' = F_coil - N (d . n_f); the lever about hinge 2, J psi'' = N rho + j . F_tip,
with J = I_l + m_l l_l^2 (the point mass m_l at l_l from hinge 2, inertia I_l about itself).
Eliminating the bearing force N with psi'' = g s'' + g' s'^2 gives the equation of motion

    M(s) s'' = F_coil - J g g' s'^2 + g (j . F_tip),      M(s) = m_p + J g^2,

and the tip acceleration of eq. (19), T'' = j (g s'' + g' s'^2) - l_t u (g s')^2. A force F on
the tip changes T'' by (g^2 / M) j (j . F): the lever's mobility. Gravity on the lever and
plunger (a few newtons against kilonewtons of coil force) is neglected.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
import math
from typing import NamedTuple

import numpy as np


@dataclass(frozen=True)
class ShootingLever:
    """
    Dimensions [m, rad] and masses [kg, kg m^2] of plunger and lever (Fig. 6).

    ``angle_offset`` [rad] is how far the height arm really sits above the lever angle the
    robot measures and commands (a potentiometer zero or mounting error); 0 = no error.
    """

    hinge: tuple[float, float] = (0.086, 0.32)
    arm_length: float = 0.05
    plunger_tip: tuple[float, float] = (0.145, 0.086)
    plunger_angle: float = 0.0
    stroke: float = 0.12
    tip_distance: float = 0.265
    tip_angle: float = 0.11
    plunger_mass: float = 0.3
    lever_mass: float = 0.25
    lever_mass_distance: float = 0.12
    lever_inertia: float = 5e-4
    angle_offset: float = 0.0

    def __post_init__(self):
        for name in ('arm_length', 'stroke', 'tip_distance', 'plunger_mass', 'lever_mass',
                     'lever_mass_distance', 'lever_inertia'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')

    @cached_property
    def inertia(self) -> float:
        """J = I_l + m_l l_l^2, the lever's moment of inertia about hinge 2 [kg m^2]."""
        return self.lever_inertia + self.lever_mass * self.lever_mass_distance ** 2

    @cached_property
    def plunger_direction(self) -> tuple[float, float]:
        """d = (cos theta_3, sin theta_3)."""
        return math.cos(self.plunger_angle), math.sin(self.plunger_angle)

    @cached_property
    def tip_rotation(self) -> tuple[float, float]:
        """(cos theta_t, sin theta_t)."""
        return math.cos(self.tip_angle), math.sin(self.tip_angle)


class LeverKinematics(NamedTuple):
    """Tip position (x, z), dT/dpsi (x, z), tip unit vector u (x, z), g, dg/ds, psi rate."""

    tip_x: object
    tip_z: object
    jac_x: object
    jac_z: object
    unit_x: object
    unit_z: object
    g: object
    dg: object
    swing_rate: object


def hinge_position(lever: ShootingLever, lever_angle) -> tuple[np.ndarray, np.ndarray]:
    """Hinge 2 (x, z) [m] for the measured lever angle theta_1 [rad] (plus ``angle_offset``)."""
    angle = np.asarray(lever_angle, dtype=float) + lever.angle_offset
    return (lever.hinge[0] + lever.arm_length * np.cos(angle),
            lever.hinge[1] + lever.arm_length * np.sin(angle))


def kinematics(lever: ShootingLever, stroke, rate, hinge_x, hinge_z) -> LeverKinematics:
    """Lever geometry at plunger stroke ``stroke`` [m] moving at ``rate`` [m/s] (see module)."""
    cos3, sin3 = lever.plunger_direction
    rx = lever.plunger_tip[0] + stroke * cos3 - hinge_x
    rz = lever.plunger_tip[1] + stroke * sin3 - hinge_z
    rho = (rx * rx + rz * rz) ** 0.5
    ex, ez = rx / rho, rz / rho
    along_normal = sin3 * ex - cos3 * ez            # d . n_f, n_f = (-e_z, e_x)
    along_face = cos3 * ex + sin3 * ez               # d . e
    g = along_normal / rho
    dg = -2 * along_face * along_normal / (rho * rho)
    cos_t, sin_t = lever.tip_rotation
    ux, uz = ex * cos_t - ez * sin_t, ez * cos_t + ex * sin_t
    length = lever.tip_distance
    return LeverKinematics(hinge_x + length * ux, hinge_z + length * uz,
                           -length * uz, length * ux, ux, uz, g, dg, g * rate)


def generalized_mass(lever: ShootingLever, kin: LeverKinematics):
    """M(s) = m_p + J g^2 [kg], the plunger-referred mass of plunger and lever."""
    return lever.plunger_mass + lever.inertia * kin.g * kin.g


def stroke_acceleration(lever: ShootingLever, kin: LeverKinematics, rate, coil_force,
                        tip_force_x, tip_force_z, mass):
    """s'' from M s'' = F_coil - J g g' s'^2 + g (j . F_tip)."""
    return (coil_force - lever.inertia * kin.g * kin.dg * rate * rate
            + kin.g * (kin.jac_x * tip_force_x + kin.jac_z * tip_force_z)) / mass


def tip_acceleration(lever: ShootingLever, kin: LeverKinematics, rate, stroke_accel):
    """Eq. (19): T'' = j (g s'' + g' s'^2) - l_t u (g s')^2, components (x, z)."""
    swing_accel = kin.g * stroke_accel + kin.dg * rate * rate
    centripetal = lever.tip_distance * kin.swing_rate * kin.swing_rate
    return (kin.jac_x * swing_accel - centripetal * kin.unit_x,
            kin.jac_z * swing_accel - centripetal * kin.unit_z)
