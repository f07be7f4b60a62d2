"""Parameters of the free ball: mass, size, bounce, the air it flies in, the field it lands on."""
from __future__ import annotations

from dataclasses import dataclass, replace
import math


@dataclass(frozen=True)
class Ball:
    """
    Ball, air and field parameters of the free-ball model (section II, Table II, and doc/air.md).

    ``restitution`` is eps_z of eq. (2); ``alpha`` sets I_G = alpha m R_b^2 (eq. 4);
    ``spin_z_restitution`` is the factor eq. (9) applies to the spin about z at a bounce (the
    paper's T matrix uses eps_z itself); below ``rolling_speed`` of rebound the ball stops
    bouncing and rolls (the Zeno limit of the hybrid automaton, Fig. 3).

    Air (:mod:`turtle_kick.model.air.forces`): ``air_density`` 0 is the paper's vacuum; the drag
    coefficient falls from ``drag_coefficient_subcritical`` to ``drag_coefficient_supercritical``
    through the drag crisis at ``drag_crisis_speed`` (a logistic step ``drag_crisis_width``
    wide); the lift coefficient rises with the spin ratio S = R |w| / |v| towards
    ``lift_coefficient_max`` as ``1 - exp(-S / lift_spin_ratio_scale)``; in air the spin decays
    with time constant ``spin_decay_time``.

    Field: ``bounce_friction`` mu of the grip-slip bounce (:mod:`turtle_kick.model.ball.bounce`;
    the default inf is the paper's grip bounce), ``rolling_deceleration`` of the rolling ball
    (0: the paper's ball rolls forever).

    The defaults are the paper's model (vacuum, concrete); ``config/ball.yaml`` ships real air
    on FIFA turf.
    """

    mass: float = 0.4336
    radius: float = 0.1155
    restitution: float = 0.84
    alpha: float = 0.83
    spin_z_restitution: float = 0.84
    gravity: float = 9.81
    rolling_speed: float = 0.05
    air_density: float = 0.0
    drag_coefficient_subcritical: float = 0.48
    drag_coefficient_supercritical: float = 0.15
    drag_crisis_speed: float = 17.0
    drag_crisis_width: float = 1.5
    lift_coefficient_max: float = 0.3
    lift_spin_ratio_scale: float = 0.1
    spin_decay_time: float = 20.0
    bounce_friction: float = math.inf
    rolling_deceleration: float = 0.0

    def __post_init__(self):
        positive = ('mass', 'radius', 'alpha', 'gravity', 'rolling_speed', 'drag_crisis_speed',
                    'drag_crisis_width', 'lift_spin_ratio_scale', 'spin_decay_time')
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')
        if not 0 < self.restitution < 1:
            raise ValueError(f'restitution must be in (0, 1), got {self.restitution!r}')
        if not 0 <= self.spin_z_restitution <= 1:
            raise ValueError('spin_z_restitution must be in [0, 1], got '
                             f'{self.spin_z_restitution!r}')
        non_negative = ('air_density', 'drag_coefficient_subcritical',
                        'drag_coefficient_supercritical', 'lift_coefficient_max',
                        'bounce_friction', 'rolling_deceleration')
        for name in non_negative:
            if not getattr(self, name) >= 0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)!r}')

    @property
    def inertia(self) -> float:
        """I_G = alpha m R_b^2 in kg m^2 (section II-B)."""
        return self.alpha * self.mass * self.radius ** 2

    @property
    def in_air(self) -> bool:
        """Whether the ball feels the air (drag, lift, spin decay) at all."""
        return self.air_density > 0

    @property
    def air_constant(self) -> float:
        """Return k = rho A / (2 m) in 1/m: drag and lift accelerations are k C |v|^2."""
        return self.air_density * math.pi * self.radius ** 2 / (2 * self.mass)

    def airless(self) -> Ball:
        """Return the same ball and field without air (the paper's free flight)."""
        return replace(self, air_density=0.0)
