"""
The ball as a mass-spring-damper with Coulomb friction at its surface (eq. 20-22, app. C-D).

Normal force (eq. 20). With the indentation delta = R_b - |n_b|, n_b = r_b - r_t (tip -> ball
centre), and its rate delta_dot = -(dn_b/dt . n_hat), eq. (20) is
``F_b = (k_b delta + d_b delta_dot) n_hat``. The spring and damper are not glued to the tip:
contact ends when this force would pull (the kicker clips it at zero).

COR and damping (eq. 22, appendix D). For m z'' + d z' + k z = 0, z(0) = 0, z'(0) = v and
d^2 < 4 m k, z = v/w_d e^{-a t} sin(w_d t) with a = d / 2m, w_d = sqrt(4 m k - d^2) / 2m.
Appendix D ends the contact when the indentation is zero again, t+ = pi / w_d, so
eps = exp(-a pi / w_d) = exp(-pi d / sqrt(4 m k - d^2)). Squaring ln(eps) and solving for d:

    d_b = 2 sqrt(m k) (-ln eps) / sqrt(pi^2 + ln^2 eps),

which is below the critical 2 sqrt(m k) for every 0 < eps < 1. Releasing at zero *force*
instead (as the kicker does) skips the last, pulling part of that half period, so the ball
leaves slightly faster: by about 2 zeta^2 relative, zeta = d / (2 sqrt(m k)), i.e. 0.6 % at
eps = 0.84. This module keeps eq. (22) as the paper states it.

Spring constant (Fig. 8, app. C): linear in the ball's overpressure, lower for a small pin than
for a plate, ``k_b = offset + slope * pressure``.

Friction (eq. 21). Eq. (21) fixes the magnitude mu |F_b|; its direction n_f = (v_t x F_b) x F_b
is only the tangential part of the tip velocity. The friction on the ball opposes the *slip* of
the ball's surface over the tip instead: with v_c = v_b + w x (-R_b n_hat) the velocity of the
ball's surface point under the tip (at radius R_b, the lever arm eq. 21's torque uses) and v_t
the tip's, the slip is the tangential part of v_c - v_t. While it slips, F_f = -mu |F_b| slip /
|slip|; once the slip has stopped, the friction is the force that keeps it stopped (sticking),
as long as that needs no more than mu |F_b|. The paper writes the torque as R_b n x F_f; with
n_b pointing from the tip to the centre the contact point is at -R_b n_hat, so the torque on
the ball is (-R_b n_hat) x F_f, with I_G = alpha m R_b^2.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

#: Slip speed [m/s] below which a contact counts as stuck: a numerical tolerance, far below the
#: metres per second a kick slips at.
STICK_SLIP_SPEED = 1e-3


class OverdampedError(ValueError):
    """The spring-damper has d^2 >= 4 m k: it does not bounce, so eq. (22) has no solution."""


@dataclass(frozen=True)
class BallContact:
    """
    Contact properties of the ball against the lever tip (a pin) and a plate or the floor.

    ``pressure`` is the ball's overpressure [Pa]; the spring constants are linear in it
    (Fig. 8) with ``*_slope`` [N/m/Pa] and ``*_offset`` [N/m]. ``pin_restitution`` is the COR
    that sets the pin damping through eq. (22); ``friction`` is mu of eq. (21).
    """

    pressure: float = 58839.9
    pin_stiffness_slope: float = 0.3
    pin_stiffness_offset: float = 12000.0
    plate_stiffness_slope: float = 0.6
    plate_stiffness_offset: float = 25000.0
    pin_restitution: float = 0.84
    friction: float = 0.6

    def __post_init__(self):
        if not self.pin_stiffness < self.plate_stiffness:
            raise ValueError('the pin spring constant must be below the plate one (Fig. 8)')
        if not 0 < self.pin_restitution < 1:
            raise ValueError(f'pin_restitution must be in (0, 1), got {self.pin_restitution!r}')
        if not self.friction >= 0:
            raise ValueError(f'friction must be >= 0, got {self.friction!r}')

    @property
    def pin_stiffness(self) -> float:
        """k_b for the lever tip [N/m] at this pressure (Fig. 8)."""
        return spring_constant(self.pressure, self.pin_stiffness_slope, self.pin_stiffness_offset)

    @property
    def plate_stiffness(self) -> float:
        """k_b for a plate or the floor [N/m] at this pressure (Fig. 8)."""
        return spring_constant(self.pressure, self.plate_stiffness_slope,
                               self.plate_stiffness_offset)

    def pin_damping(self, mass: float) -> float:
        """d_b for the lever tip [N s/m]: eq. (22) solved with the pin k_b and COR."""
        return damping_from_restitution(mass, self.pin_stiffness, self.pin_restitution)


def spring_constant(pressure: float, slope: float, offset: float) -> float:
    """k_b [N/m] linear in the ball's overpressure [Pa] (Fig. 8)."""
    stiffness = offset + slope * pressure
    if not stiffness > 0:
        raise ValueError(f'spring constant {stiffness:g} N/m at {pressure:g} Pa is not positive')
    return stiffness


def damping_from_restitution(mass: float, stiffness: float, restitution: float) -> float:
    """d_b [N s/m] that gives the COR ``restitution`` (eq. 22 solved for d_b, see module doc)."""
    if not 0 < restitution < 1:
        raise ValueError(f'the COR must be in (0, 1) for an under-damped bounce, got '
                         f'{restitution!r}')
    if not (mass > 0 and stiffness > 0):
        raise ValueError('mass and spring constant must be > 0')
    log = math.log(restitution)
    return 2 * math.sqrt(mass * stiffness) * -log / math.sqrt(math.pi ** 2 + log ** 2)


def restitution_from_damping(mass: float, stiffness: float, damping: float) -> float:
    """Return the COR of eq. (22); raise :class:`OverdampedError` when d^2 >= 4 m k (no bounce)."""
    if not (mass > 0 and stiffness > 0 and damping >= 0):
        raise ValueError('need mass > 0, spring constant > 0 and damping >= 0')
    discriminant = 4 * mass * stiffness - damping ** 2
    if discriminant <= 0:
        raise OverdampedError(f'over-damped ball: d^2 = {damping ** 2:g} >= 4 m k = '
                              f'{4 * mass * stiffness:g}; it would not bounce (eq. 22 needs '
                              f'd^2 < 4 m k)')
    return math.exp(-math.pi * damping / math.sqrt(discriminant))


def normal_force(indentation, rate, stiffness: float, damping: float):
    """Magnitude of eq. (20), k_b delta + d_b delta_dot (positive pushes the ball off)."""
    return stiffness * indentation + damping * rate


def coulomb_friction(slip, stick_force, capacity, sticking):
    """
    Friction on the ball (3 components) by eq. (21) with stick and slip.

    ``slip`` is the tangential slip velocity of the ball's surface over the tip, ``stick_force``
    the tangential force that would keep it from changing, ``capacity`` = mu |F_b| and
    ``sticking`` 1 while stuck, 0 while slipping (numbers or arrays, components as tuples).
    A stuck contact (or one slipping slower than :data:`STICK_SLIP_SPEED`) gets the stick force,
    saturated at the capacity; a slipping one gets the capacity against the slip.
    """
    (sx, sy, sz), (fx, fy, fz) = slip, stick_force
    speed = (sx * sx + sy * sy + sz * sz) ** 0.5
    needed = (fx * fx + fy * fy + fz * fz) ** 0.5
    holds = sticking + (1 - sticking) * (speed < STICK_SLIP_SPEED)
    limit = 0.5 * (capacity + needed + abs(capacity - needed))  # max(capacity, needed)
    stuck = holds * capacity / (limit + 1e-300)
    sliding = (1 - holds) * capacity / (speed + 1e-300)
    return stuck * fx - sliding * sx, stuck * fy - sliding * sy, stuck * fz - sliding * sz
