"""Second-order sideband couplings of a driven transmon-resonator pair (paper Sec. II D)."""

from __future__ import annotations

import math

__all__ = ["effective_sideband_coupling", "sideband_amplitude"]


def effective_sideband_coupling(g: float, delta: float, detuning: float, amplitude: float) -> float:
    """Driven |f,0> <-> |g,1> coupling g~ = g delta E / (sqrt 2 D (D + delta)) (rad/ns) for a
    transmon drive of envelope E (rad/ns); D = w_q - w_r (paper, Sec. II D)."""
    return g * delta * amplitude / (math.sqrt(2.0) * detuning * (detuning + delta))


def sideband_amplitude(g: float, delta: float, detuning: float, coupling: float) -> float:
    """Transmon envelope E (rad/ns) that gives sideband coupling `coupling` (rad/ns)."""
    return abs(coupling / effective_sideband_coupling(g, delta, detuning, 1.0))
