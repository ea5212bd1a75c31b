"""Calibrated designs of the sideband stages (II and III): effective-model optimisation of
the couplings, Floquet calibration of the drive amplitudes and resonance frequencies.

Stage III (qubit reset) is the Lambda chain |e,0> -(ef tone, coupling c1 = E_ef/sqrt2)-
|f,0> -(swap tone, g~)- |g,1> -(kappa_r)-> |g,0>. The couplings (c1, g~) are chosen to
minimise the population left in the chain after the flat top, in a four-level Lindblad
model of the chain: |g,1> decays at kappa_r into |g,0> and dephases at gamma_r/2 (the
resonator's (gamma/2) D[n], which damps the f0-g1 coherence as strongly as kappa does).
The swap amplitude that gives g~ and its resonance frequency come from the Floquet analysis of the full
drift Hamiltonian (`physics.floquet`, no RWA: Stark and Bloch-Siegert shifts included); the
ef tone sits at the ef transition as Stark-shifted by the swap tone (centre of the f0/g1
doublet).

Stage II (leakage removal) drives |f,0> -> |g,1> with one strong tone ('swap'); residual
photons with the qubit in f (|f,n>) decay to |f,0> at n kappa_r well within the window, and
the strong tone also drives |f,n> -> |g,n+1> off-resonantly (its coupling sqrt(n+1) g~ is
comparable to the photon-number shift of the resonance). The coupling minimises the |f,0>
population left after the flat top in the one-link chain model (g,1 decays at kappa and
dephases at gamma/2); amplitude and resonance from Floquet. A second tone at f1-g2, as the
paper uses, measured worse here: at these amplitudes the two nearby strong tones beat and
drive f -> e (5 x 10 lab-frame check: P_g + P_e = 0.85 from |f> with photons).

The chain models live in `chain_model`. A robust calibration (`ensemble.DriftWindow`, `demol
calibrate --robust`) picks the couplings that minimise the chain residual averaged over the
window's member chips (`_robust_chain`), then places the tones by Floquet as above.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.device import DeviceSpec
from ..physics.floquet import sideband_resonance, stark_shifted_transition
from ..physics.linewidths import resonator_linewidth
from ..physics.sideband import sideband_amplitude
from ..pulses.builders import EDGE_RISES, flat_top_tone
from .chain_model import ChainMember, lambda_couplings, member_residuals, robust_couplings, swap_coupling

__all__ = [
    "FLOQUET_LEVELS", "G_MAX_FRACTION",
    "sideband_tone_amplitude", "converged_sideband", "floquet_levels", "E_MAX_CONVERGED", "RESONANCE_SHIFT_TOLERANCE",
    "design_qubit_reset", "design_leakage_removal", "effective_length", "chain_member", "sideband_stark",
]

FLOQUET_LEVELS = (5, 8)  # (transmon, resonator); the transmon's are the spec's when it has more
#: Strongest sideband tone (rad/ns) whose Floquet resonance stays truncation-converged on the paper
#: device (docs/calibration.md); a stronger one is capped here and the coupling lowered with it.
E_MAX_CONVERGED = 5.0
#: A resonance that moves by more than this fraction of the sideband coupling g~/2pi with one more
#: transmon level is reported as not converged.
RESONANCE_SHIFT_TOLERANCE = 0.1
#: Sideband couplings are capped at this fraction of kappa_r: stronger ones need drives
#: (E > ~5 rad/ns) whose Floquet resonances stop being truncation-converged and isolated.
G_MAX_FRACTION = 0.6  # resonances converged to ~0.1 MHz against (6, 8) at E ~ 4.6 rad/ns


def floquet_levels(device: DeviceSpec, qubit: str) -> tuple[int, int]:
    """Levels of the Floquet searches: FLOQUET_LEVELS, with the spec's transmon levels if more."""
    return max(FLOQUET_LEVELS[0], device.qubit(qubit).transmon.levels), FLOQUET_LEVELS[1]


def sideband_tone_amplitude(device: DeviceSpec, qubit: str, upper, lower, coupling: float, levels=None):
    """Envelope E (rad/ns) and Floquet resonance of the tone that gives sideband coupling
    `coupling` (rad/ns) on upper <-> lower. Starts from the Schrieffer-Wolff estimate and
    corrects it once by the Floquet-measured coupling (g~ is linear in E to first order).
    levels: default `floquet_levels`."""
    q = device.qubit(qubit)
    levels = levels or floquet_levels(device, qubit)
    e0 = sideband_amplitude(q.g, q.transmon.delta, q.transmon.omega - q.resonator.omega, coupling)
    first = sideband_resonance(device, qubit, upper, lower, e0, levels=levels)
    amp = e0 * coupling / first.coupling
    return amp, sideband_resonance(device, qubit, upper, lower, amp, levels=levels)


def converged_sideband(device: DeviceSpec, qubit: str, upper, lower, coupling: float):
    """(E, resonance, convergence info) of the sideband tone for `coupling`, kept inside the
    converged range: a tone above E_MAX_CONVERGED is replaced by the E_MAX_CONVERGED one (a weaker
    coupling, said in info['notice']); the resonance is recomputed with one more transmon level,
    and a shift above RESONANCE_SHIFT_TOLERANCE x g~/2pi is said in info['warning']."""
    levels = floquet_levels(device, qubit)
    amp, res = sideband_tone_amplitude(device, qubit, upper, lower, coupling, levels)
    info: dict = {"floquet_levels": list(levels), "requested_coupling": coupling}
    if amp > E_MAX_CONVERGED:
        info["notice"] = (f"the sideband coupling {coupling:.4g} rad/ns needs a {amp:.2f} rad/ns tone, above the "
                          f"{E_MAX_CONVERGED:g} rad/ns whose resonances stay truncation-converged: using "
                          f"{E_MAX_CONVERGED:g} rad/ns (a weaker coupling, a slower reset)")
        amp = E_MAX_CONVERGED
        res = sideband_resonance(device, qubit, upper, lower, amp, levels=levels)
    check_levels = (levels[0] + 1, levels[1])
    check = sideband_resonance(device, qubit, upper, lower, amp, levels=check_levels)
    shift = abs(check.frequency - res.frequency)
    tolerance = RESONANCE_SHIFT_TOLERANCE * res.coupling / (2 * math.pi)
    info.update(check_levels=list(check_levels), resonance_shift_ghz=shift, shift_tolerance_ghz=tolerance,
                converged=bool(shift <= tolerance))
    if shift > tolerance:
        info["warning"] = (f"the f{upper[0]}-g{lower[1]}-type sideband resonance at {amp:.2f} rad/ns moves by "
                           f"{1e3 * shift:.2f} MHz with one more transmon level ({check_levels[0]}), more than "
                           f"{1e3 * tolerance:.2f} MHz (a tenth of its coupling): not truncation-converged; raise "
                           "transmon.levels in the spec")
    return amp, res, info


def effective_length(duration: float, t_rise: float) -> float:
    """Flat-top length plus ~sqrt(pi) t_rise for the two erf ramps (ns)."""
    return duration - 2 * EDGE_RISES * t_rise + math.sqrt(math.pi) * t_rise


def _sideband_inputs(device: DeviceSpec, qubit: str, duration: float, t_rise: float):
    """What both sideband designs start from: (transmon line, kappa_r and gamma_r (1/ns), the
    effective flat-top length (ns) of a `duration`-ns tone with erf ramps `t_rise`)."""
    q = device.qubit(qubit)
    return q.line_for("transmon")[0], resonator_linewidth(q), q.resonator.gamma, effective_length(duration, t_rise)


def chain_member(device: DeviceSpec, qubit: str, member, line: str, nominal=None) -> ChainMember:
    """An ensemble member (`ensemble.Member`) as the sideband chain sees it (`chain_model.ChainMember`):
    the member chip's e-f and f0-g1 shifts from the nominal dressed spectrum (`nominal`, default
    computed), its kappa_r and the amplitude factor on the transmon line `line`."""
    from ..physics.spectrum import transitions

    nominal = nominal or transitions(device, qubit)
    chip = member.device(device, qubit)
    t = transitions(chip, qubit) if member.drifts else nominal
    return ChainMember(member.label, member.gain(line), t.ef - nominal.ef, t.f0_g1 - nominal.f0_g1,
                       resonator_linewidth(chip.qubit(qubit)))


def sideband_stark(device: DeviceSpec, qubit: str, info: dict, nominal=None) -> tuple[float, ...]:
    """The AC Stark shifts of a sideband design (its record's figures `info`) per swap coupling
    squared (GHz per (rad/ns)^2): (ef, swap) for Stage III, (swap,) for Stage II; the Floquet
    resonances less the dressed transitions (`nominal`, default computed), which grow with the
    tone amplitude squared."""
    from ..physics.spectrum import transitions

    nominal = nominal or transitions(device, qubit)
    per_g2 = 1.0 / info["g_swap"] ** 2
    ef = ((info["ef_frequency"] - nominal.ef) * per_g2,) if "ef_frequency" in info else ()
    return ef + ((info["swap_frequency"] - nominal.f0_g1) * per_g2,)


def _robust_chain(device, qubit, drift_window, line, couplings, g_max, dephasing, flat, design: dict):
    """(robust couplings, the record's 'robust' entry): the couplings minimising the ensemble-mean
    chain residual (`chain_model.robust_couplings`) from the nominal design's `couplings` and its
    Floquet figures `design` (g_swap, swap_frequency and for Stage III ef_frequency: its Stark
    shifts, `sideband_stark`), one dressed spectrum of the nominal chip for all of them."""
    from ..physics.spectrum import transitions

    nominal = transitions(device, qubit)
    stark = sideband_stark(device, qubit, design, nominal)
    members = [chain_member(device, qubit, m, line, nominal) for m in drift_window.members((line,))]
    before = member_residuals(members, couplings, stark, dephasing, flat)
    robust, _ = robust_couplings(members, list(couplings), g_max, stark, dephasing, flat)
    after = member_residuals(members, robust, stark, dephasing, flat)
    info = {"window": drift_window.key(), "window_text": drift_window.describe(),
            "members": [m.label for m in members], "stark_ghz_per_coupling2": list(stark),
            "nominal_design": {"couplings": list(couplings), "member_residuals": before},
            "couplings": robust, "member_residuals": after,
            # the trade this design makes (docs/calibration.md "Robust calibration"): chain residual on
            # the nominal chip and averaged over the window, of the robust design and of the nominal one
            "front_point": {"nominal_residual": after[0], "ensemble_residual": float(np.mean(after)),
                            "nominal_design_nominal_residual": before[0],
                            "nominal_design_ensemble_residual": float(np.mean(before))}}
    return robust, info


def design_qubit_reset(device: DeviceSpec, qubit: str, *, duration: float, t_rise: float,
                       g_max_fraction: float = G_MAX_FRACTION, drift_window=None):
    """Calibrated 'ef' and 'swap' tones of Stage III and a dict of what was found; with a
    `drift_window` (`ensemble.DriftWindow`) the couplings are the ensemble's (`_robust_chain`)."""
    line, kappa, gamma, flat = _sideband_inputs(device, qubit, duration, t_rise)
    c1, g, residual = lambda_couplings(kappa, flat, g_max_fraction * kappa, gamma)
    amp_swap, swap, convergence = converged_sideband(device, qubit, (2, 0), (0, 1), g)
    f_ef = stark_shifted_transition(device, qubit, (2, 0), (1, 0), amp_swap, swap.frequency,
                                    partners=((0, 1),), levels=floquet_levels(device, qubit))
    robust = None
    if drift_window is not None:
        design = {"g_swap": swap.coupling, "swap_frequency": swap.frequency, "ef_frequency": f_ef}
        (c1, g_robust), robust = _robust_chain(device, qubit, drift_window, line, [c1, g], g_max_fraction * kappa,
                                               0.5 * gamma, flat, design)
        residual = robust["member_residuals"][0]
        if g_robust != g:  # the swap tone and the ef frequency depend on g~ alone (often capped: unchanged)
            g = g_robust
            amp_swap, swap, convergence = converged_sideband(device, qubit, (2, 0), (0, 1), g)
            f_ef = stark_shifted_transition(device, qubit, (2, 0), (1, 0), amp_swap, swap.frequency,
                                            partners=((0, 1),), levels=floquet_levels(device, qubit))
    amp_ef = math.sqrt(2.0) * c1
    pulses = (
        flat_top_tone(line, "ef", amp_ef, duration, f_ef, t_rise),
        flat_top_tone(line, "swap", amp_swap, duration, swap.frequency, t_rise),
    )
    info = {"c1": c1, "g_swap": swap.coupling, "model_residual": residual, "swap_frequency": swap.frequency,
            "ef_frequency": f_ef, "amp_swap": amp_swap, "amp_ef": amp_ef, **convergence}
    if robust is not None:
        info["robust"] = robust
    return pulses, info


def design_leakage_removal(device: DeviceSpec, qubit: str, *, duration: float, t_rise: float,
                           g_max_fraction: float = G_MAX_FRACTION, drift_window=None):
    """Calibrated Stage II tone ('swap', f0-g1) and a dict of what was found; with a
    `drift_window` the coupling is the ensemble's (`_robust_chain`)."""
    line, kappa, gamma, flat = _sideband_inputs(device, qubit, duration, t_rise)
    g, residual = swap_coupling(kappa, flat, g_max_fraction * kappa, gamma, photons=1)
    amp, res, convergence = converged_sideband(device, qubit, (2, 0), (0, 1), g)
    robust = None
    if drift_window is not None:
        design = {"g_swap": res.coupling, "swap_frequency": res.frequency}
        (g_robust,), robust = _robust_chain(device, qubit, drift_window, line, [g], g_max_fraction * kappa,
                                            0.5 * gamma, flat, design)
        residual = robust["member_residuals"][0]
        if g_robust != g:  # the tone depends on g~ alone (at the cap it is unchanged)
            g = g_robust
            amp, res, convergence = converged_sideband(device, qubit, (2, 0), (0, 1), g)
    pulses = (flat_top_tone(line, "swap", amp, duration, res.frequency, t_rise),)
    info = {"g_swap": res.coupling, "model_residual": residual, "swap_frequency": res.frequency, "amp_swap": amp,
            **convergence}
    if robust is not None:
        info["robust"] = robust
    return pulses, info
