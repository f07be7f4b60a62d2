"""Parameters of the free ball: mass, size, bounce and the world it flies in (paper Table II)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Ball:
    """
    Ball and floor parameters of the free-ball model (section II).

    ``restitution`` is eps_z of eq. (2); ``alpha`` sets I_G = alpha m R_b^2 (eq. 4);
    ``spin_z_restitution`` is the factor eq. (9) applies to the spin about z at a bounce (the
    paper's T matrix uses eps_z itself); below ``rolling_speed`` of rebound the ball stops
    bouncing and rolls (the Zeno limit of the hybrid automaton, Fig. 3).
    """

    mass: float = 0.4336
    radius: float = 0.1155
    restitution: float = 0.84
    alpha: float = 0.83
    spin_z_restitution: float = 0.84
    gravity: float = 9.81
    rolling_speed: float = 0.05

    def __post_init__(self):
        positive = ('mass', 'radius', 'alpha', 'gravity', 'rolling_speed')
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')
        if not 0 < self.restitution < 1:
            raise ValueError(f'restitution must be in (0, 1), got {self.restitution!r}')
        if not 0 <= self.spin_z_restitution <= 1:
            raise ValueError(f'spin_z_restitution must be in [0, 1], got {self.spin_z_restitution!r}')

    @property
    def inertia(self) -> float:
        """I_G = alpha m R_b^2 in kg m^2 (section II-B)."""
        return self.alpha * self.mass * self.radius ** 2
