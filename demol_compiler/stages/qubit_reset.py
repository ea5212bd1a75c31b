"""Stage III: unconditional qubit reset through |e,0> -> |f,0> -> |g,1> (paper Sec. III C).

Calibrated design (`calibration.design.design_qubit_reset`, from the store or computed with
--calibrate): Lambda-chain couplings from an effective model, Floquet-calibrated amplitudes
and resonances. Without a calibration, the quick design: two transmon-line tones held together, 'ef' at the Stark-
shifted e->f frequency with Rabi coupling sqrt(2) E/2 and 'swap' at the shifted f0->g1
frequency with sideband coupling g~, both set to `coupling_fraction` x kappa_r / 4; the
resonator then carries the excitation away.
"""

from __future__ import annotations

import math

from ..calibration.design import design_qubit_reset
from ..model.schedule import StageBlock
from ..pipeline.hookspecs import BUILTIN_PRIORITY, PassRegistration, hookimpl
from .common import calibrated_block, quick_sideband_coupling, stark_shifted_tones, tau_r_window

OPTIONS = ("duration", "t_rise", "coupling_fraction")  # coupling_fraction: uncalibrated design only
#: ns; the paper uses 400 ns. 500 ns measured better from |e> (98.8 -> 99.1 %, 5 x 10) at equal
#: length of the whole protocol (gap2 is 100 ns instead of 200 ns, see gap_insertion); 450 ns
#: since Stage I grew to 200 ns for its conditional-displacement readout, so that the
#: protocol stays 1.0 us (5 x 25 verify: P(g) from e 98.68 % with that Stage I).
DEFAULT_DURATION_TAU_R = 4.5  # x tau_r = 2 pi / kappa_r: 450 ns on the paper device


def build(ctx) -> StageBlock:
    window = ctx.option("duration", tau_r_window(ctx, DEFAULT_DURATION_TAU_R))
    t_rise = ctx.option("t_rise", 4.0)
    block = calibrated_block(ctx, "qubit_reset", design_qubit_reset, window, t_rise)
    if block is not None:
        return block
    coupling, amp_swap = quick_sideband_coupling(ctx)
    amp_ef = math.sqrt(2.0) * coupling  # <f|a^dag|e> = sqrt 2, RWA coupling sqrt(2) E / 2
    pulses = stark_shifted_tones(ctx, window, t_rise, [("ef", amp_ef, "ef"), ("swap", amp_swap, "f0_g1")])
    return StageBlock(name="qubit_reset", plugin="", start=0.0, duration=window, pulses=pulses)


@hookimpl
def demol_register_passes():
    return [
        PassRegistration(
            name="qubit_reset",
            kind="stage",
            build=build,
            after="gap2",
            priority=BUILTIN_PRIORITY,
            description="Stage III: e,0 -> f,0 -> g,1 Lambda reset",
            option_names=OPTIONS,
        )
    ]
