"""Stage II: leakage removal through |f,n> -> |g,n+1> sidebands (paper Sec. III B).

Calibrated design (`calibration.design.design_leakage_removal`, from the store or computed
with --calibrate): Floquet-calibrated amplitudes and resonances at critical damping of each
sideband. Without a calibration, the quick design: two multiplexed transmon-line tones, 'swap' at the Stark-
shifted f0->g1 frequency and 'leak' at f1->g2, each with the envelope that makes the driven
sideband coupling g~ equal `coupling_fraction` x kappa_r / 4 (critical damping of the swap
into the decaying resonator), so leaked population drains with or without residual photons.
"""

from __future__ import annotations

from ..calibration.design import design_leakage_removal
from ..model.schedule import StageBlock
from ..physics.spectrum import ac_stark_transitions
from ..pipeline.hookspecs import BUILTIN_PRIORITY, PassRegistration, hookimpl
from .common import flat_top_tone, sideband_amplitude, tau_r_window

OPTIONS = ("duration", "t_rise", "coupling_fraction")  # coupling_fraction: uncalibrated design only


def build(ctx) -> StageBlock:
    window = ctx.option("duration", tau_r_window(ctx, 2.0))  # 200 ns on the paper device
    t_rise = ctx.option("t_rise", 4.0)
    calibrated = ctx.calibrated(
        lambda: design_leakage_removal(ctx.device, ctx.qubit_name, duration=window, t_rise=t_rise), window, {"t_rise": t_rise}
    )
    if calibrated is not None:
        return StageBlock(name="leakage_removal", duration=window, pulses=calibrated)
    fraction = ctx.option("coupling_fraction", 1.0)
    q = ctx.qubit
    detuning = q.transmon.omega - q.resonator.omega
    target = fraction * 0.25 * q.resonator.kappa
    amp = sideband_amplitude(q.g, q.transmon.delta, detuning, target)
    bare = ctx.transitions
    shifted = ac_stark_transitions(
        ctx.device, ctx.qubit_name, [("transmon", amp, bare.f0_g1), ("transmon", amp, bare.f1_g2)]
    )
    line = ctx.line_name("transmon")
    pulses = (
        flat_top_tone(line, "swap", amp, window, shifted.f0_g1, t_rise),
        flat_top_tone(line, "leak", amp, window, shifted.f1_g2, t_rise),
    )
    return StageBlock(name="leakage_removal", plugin="", start=0.0, duration=window, pulses=pulses)


@hookimpl
def demol_register_passes():
    return [
        PassRegistration(
            name="leakage_removal",
            kind="stage",
            build=build,
            after="gap1",
            priority=BUILTIN_PRIORITY,
            description="Stage II: multiplexed f,n -> g,n+1 sidebands",
            option_names=OPTIONS,
        )
    ]
