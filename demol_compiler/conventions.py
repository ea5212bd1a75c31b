"""Physics conventions in one place (see docs/physics-conventions.md).

Units: time in ns, frequency f in GHz, angular quantities (rates, drive amplitudes,
Hamiltonian entries) in rad/ns. Specs and files store frequencies as f (GHz) and rates as
kappa/2pi (GHz); `angular` is the single place where the code multiplies by 2 pi.
"""

import math

__all__ = [
    "TWO_PI",
    "angular",
    "PLANCK_H",
    "BOLTZMANN_K",
    "thermal_occupation",
]

TWO_PI = 2.0 * math.pi

#: Planck constant h in J s (CODATA 2018, exact).
PLANCK_H = 6.62607015e-34
#: Boltzmann constant k_B in J/K (CODATA 2018, exact).
BOLTZMANN_K = 1.380649e-23


def angular(frequency_ghz: float) -> float:
    """Convert a frequency f in GHz (or a rate kappa/2pi in GHz) to rad/ns."""
    return TWO_PI * frequency_ghz


def thermal_occupation(frequency_ghz: float, temperature_k: float) -> float:
    """Bose-Einstein occupation n_th = 1 / (exp(h f / k_B T) - 1) of a mode at f (GHz)."""
    if temperature_k <= 0.0:
        return 0.0
    x = PLANCK_H * frequency_ghz * 1e9 / (BOLTZMANN_K * temperature_k)
    if x > 700.0:
        return 0.0
    return 1.0 / math.expm1(x)
