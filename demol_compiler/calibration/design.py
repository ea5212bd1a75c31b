"""Calibrated designs of the sideband stages (II and III): effective-model optimisation of
the couplings, Floquet calibration of the drive amplitudes and resonance frequencies.

Stage III (qubit reset) is the Lambda chain |e,0> -(ef tone, coupling c1 = E_ef/sqrt2)-
|f,0> -(swap tone, g~)- |g,1> -(kappa_r)-> |g,0>. The couplings (c1, g~) are chosen to
minimise the population left in the chain after the flat top, in the non-Hermitian
three-level model H = [[0, c1, 0], [c1, 0, g~], [0, g~, -i kappa/2]]. The swap amplitude
that gives g~ and its resonance frequency come from the Floquet analysis of the full
drift Hamiltonian (`physics.floquet`, no RWA: Stark and Bloch-Siegert shifts included); the
ef tone sits at the ef transition as Stark-shifted by the swap tone (centre of the f0/g1
doublet).

Stage II (leakage removal) drives |f,0> -> |g,1> (tone 'swap') and |f,1> -> |g,2> (tone
'leak'); each coupling is set to critical damping of its two-level swap into the decaying
resonator state (g~ = kappa/4 for g,1 decaying at kappa; sqrt2 g~ = 2 kappa/4 for g,2),
amplitudes and resonances from Floquet, and each resonance corrected by the other tone's
second-order Stark shift.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm
from scipy.optimize import minimize

from ..model.device import DeviceSpec
from ..model.schedule import PulseEvent
from ..physics.floquet import sideband_resonance, stark_shifted_transition
from ..physics.spectrum import ac_stark_transitions, transitions
from ..physics.sideband import sideband_amplitude
from ..pulses.builders import EDGE_RISES, flat_top_tone

__all__ = ["FLOQUET_LEVELS", "lambda_couplings", "sideband_tone_amplitude", "design_qubit_reset", "design_leakage_removal"]

FLOQUET_LEVELS = (4, 8)


def lambda_couplings(kappa: float, duration: float, g_max: float) -> tuple[float, float, float]:
    """(c1, g~, residual) minimising the population left in the Lambda chain after
    `duration` ns from |e,0>, with g~ <= g_max (rad/ns)."""
    def residual(p):
        c1, g = np.abs(p)
        g = min(g, g_max)
        h = np.array([[0, c1, 0], [c1, 0, g], [0, g, -0.5j * kappa]])
        psi = expm(-1j * h * duration) @ np.array([1.0, 0.0, 0.0])
        return float(np.log(np.sum(np.abs(psi) ** 2) + 1e-300))

    starts = [(0.3 * kappa, 0.4 * kappa), (0.15 * kappa, 0.3 * kappa), (0.5 * kappa, 0.6 * kappa)]
    best = min((minimize(residual, s, method="Nelder-Mead", options={"xatol": 1e-7, "fatol": 1e-9}) for s in starts),
               key=lambda r: r.fun)
    c1, g = np.abs(best.x)
    return float(c1), float(min(g, g_max)), float(math.exp(best.fun))


def sideband_tone_amplitude(device: DeviceSpec, qubit: str, upper, lower, coupling: float, levels=FLOQUET_LEVELS):
    """Envelope E (rad/ns) and Floquet resonance of the tone that gives sideband coupling
    `coupling` (rad/ns) on upper <-> lower. Starts from the Schrieffer-Wolff estimate and
    corrects it once by the Floquet-measured coupling (g~ is linear in E to first order)."""
    q = device.qubit(qubit)
    e0 = sideband_amplitude(q.g, q.transmon.delta, q.transmon.omega - q.resonator.omega, coupling)
    first = sideband_resonance(device, qubit, upper, lower, e0, levels=levels)
    amp = e0 * coupling / first.coupling
    return amp, sideband_resonance(device, qubit, upper, lower, amp, levels=levels)


def design_qubit_reset(device: DeviceSpec, qubit: str, *, duration: float, t_rise: float, g_max_fraction: float = 0.5):
    """Calibrated 'ef' and 'swap' tones of Stage III and a dict of what was found."""
    q = device.qubit(qubit)
    kappa = q.resonator.kappa
    flat = duration - 2 * EDGE_RISES * t_rise + math.sqrt(math.pi) * t_rise  # erf ramps count ~sqrt(pi) t_rise
    c1, g, residual = lambda_couplings(kappa, flat, g_max_fraction * kappa)
    amp_swap, swap = sideband_tone_amplitude(device, qubit, (2, 0), (0, 1), g)
    f_ef = stark_shifted_transition(device, qubit, (2, 0), (1, 0), amp_swap, swap.frequency,
                                    partners=((0, 1),), levels=FLOQUET_LEVELS)
    amp_ef = math.sqrt(2.0) * c1
    line = q.line_for("transmon")[0]
    pulses = (
        flat_top_tone(line, "ef", amp_ef, duration, f_ef, t_rise),
        flat_top_tone(line, "swap", amp_swap, duration, swap.frequency, t_rise),
    )
    info = {"c1": c1, "g_swap": swap.coupling, "model_residual": residual, "swap_frequency": swap.frequency,
            "ef_frequency": f_ef, "amp_swap": amp_swap, "amp_ef": amp_ef}
    return pulses, info


def design_leakage_removal(device: DeviceSpec, qubit: str, *, duration: float, t_rise: float):
    """Calibrated 'swap' (f0-g1) and 'leak' (f1-g2) tones of Stage II and what was found."""
    q = device.qubit(qubit)
    kappa = q.resonator.kappa
    amp_a, res_a = sideband_tone_amplitude(device, qubit, (2, 0), (0, 1), 0.25 * kappa)
    amp_b, res_b = sideband_tone_amplitude(device, qubit, (2, 1), (0, 2), 0.5 * kappa / math.sqrt(2.0))
    base = transitions(device, qubit)
    cross_a = ac_stark_transitions(device, qubit, [("transmon", amp_b, res_b.frequency)]).f0_g1 - base.f0_g1
    cross_b = ac_stark_transitions(device, qubit, [("transmon", amp_a, res_a.frequency)]).f1_g2 - base.f1_g2
    line = q.line_for("transmon")[0]
    pulses = (
        flat_top_tone(line, "swap", amp_a, duration, res_a.frequency + cross_a, t_rise),
        flat_top_tone(line, "leak", amp_b, duration, res_b.frequency + cross_b, t_rise),
    )
    info = {"g_swap": res_a.coupling, "g_leak": res_b.coupling, "swap_frequency": pulses[0].frequency,
            "leak_frequency": pulses[1].frequency, "amp_swap": amp_a, "amp_leak": amp_b,
            "cross_shift_swap": cross_a, "cross_shift_leak": cross_b}
    return pulses, info
