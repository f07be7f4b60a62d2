"""
Capacitor, IGBT and reluctance actuator that drive the plunger (section III-B).

The capacitor C, charged to V_c, is switched onto the coil by an IGBT with PWM duty cycle D; a
free-wheeling diode carries the coil current while the IGBT is off. Averaged over a PWM period
(much shorter than the kick) the coil sees D V_c and the capacitor delivers D i. With the flux
linkage lambda = L(s) i as state, where s is the plunger stroke:

    d lambda / dt = D V_c - R i,        C dV_c/dt = -D i   (while V_c > 0; the diode clamps
                                                              V_c at 0 once it is empty)

The magnetic force follows from the co-energy 1/2 L(s) i^2 at constant current,
F = 1/2 i^2 dL/ds: a reluctance actuator pulls the plunger towards rising inductance. So the
forward stroke needs L rising along it; what falls is dL/ds as the plunger closes the magnetic
gap and the iron saturates. We take L(s) = L_0 + dL (1 - exp(-s / s_L)), whose gradient
dL/ds = dL/s_L exp(-s / s_L) falls off along the stroke. Power balance (checked in the tests):
D V_c i = R i^2 + d/dt(1/2 L i^2) + F ds/dt. D = 0 gives no current and no force.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Solenoid:
    """Capacitor bank and coil of the kicker (SI units: F, V, ohm, H, m)."""

    capacitance: float = 4.7e-3
    nominal_voltage: float = 400.0
    resistance: float = 2.0
    inductance_start: float = 4e-3
    inductance_rise: float = 8e-3
    inductance_length: float = 0.03

    def __post_init__(self):
        for name in ('capacitance', 'nominal_voltage', 'resistance', 'inductance_start',
                     'inductance_rise', 'inductance_length'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')

    def stored_energy(self, voltage):
        """1/2 C V^2 [J]."""
        return 0.5 * self.capacitance * voltage ** 2


def coil(solenoid: Solenoid, flux, voltage, stroke, duty, empty, xp):
    """
    Coil current [A], magnetic force on the plunger [N] and d(flux)/dt, dV_c/dt.

    ``empty`` is 1 once the capacitor has run down to 0 V (the diode then holds it there).
    ``xp`` is ``math`` for one shot or ``numpy`` for a batch.
    """
    decay = xp.exp(-stroke / solenoid.inductance_length)
    inductance = solenoid.inductance_start + solenoid.inductance_rise * (1 - decay)
    gradient = solenoid.inductance_rise / solenoid.inductance_length * decay
    current = flux / inductance
    force = 0.5 * current ** 2 * gradient
    flux_rate = duty * voltage - solenoid.resistance * current
    voltage_rate = -(1 - empty) * duty * current / solenoid.capacitance
    return current, force, flux_rate, voltage_rate
