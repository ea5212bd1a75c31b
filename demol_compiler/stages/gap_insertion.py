"""Gap insertion: idle windows t_gap1 (after Stage I) and t_gap2 (after Stage II) in which
residual resonator photons decay before the next sideband stage.

Each gap is `duration` ns if given, else, if `residual_photons` and `target_photons` are
given, the decay time ln(n_residual / n_target) / kappa_r, else `tau_r_multiple` x tau_r with
tau_r = 2 pi/kappa_r. Default multiples: 0.5 tau_r for gap1 (the paper's 50 ns) and 1 tau_r for
gap2 (the paper uses 2 tau_r = 200 ns). One tau_r is 2 pi photon lifetimes (residual photon
number x e^{-2 pi} = 0.2 %), and Stage III keeps emptying the resonator, so the other 100 ns
of the 1 us budget go to Stage III (500 ns instead of the paper's 400 ns), where the reset
from |e> is still improving (docs/calibration.md, measured).
"""

from __future__ import annotations

import math

from ..conventions import TWO_PI
from ..errors import PipelineError
from ..model.schedule import StageBlock
from ..pipeline.hookspecs import BUILTIN_PRIORITY, PassRegistration, hookimpl
from ..physics.linewidths import resonator_linewidth

OPTIONS = ("duration", "tau_r_multiple", "residual_photons", "target_photons")
DEFAULT_MULTIPLES = {"gap1": 0.5, "gap2": 1.0}  # x tau_r; the paper: 0.5 and 2.0


def gap_duration(ctx, slot: str) -> float:
    """Length (ns) of gap `slot` from the options and the resonator decay."""
    kappa = resonator_linewidth(ctx.qubit)
    opts = ctx.options.get(slot, {})
    if "duration" in opts:
        value = ctx.option("duration", 0.0)
    elif "residual_photons" in opts or "target_photons" in opts:
        n0, n1 = ctx.option("residual_photons", 0.0), ctx.option("target_photons", 0.0)
        if not (n0 > 0.0 and n1 > 0.0):
            raise PipelineError(f"option {slot}: residual_photons and target_photons must both be > 0")
        value = max(0.0, math.log(n0 / n1) / kappa)
    else:
        value = ctx.option("tau_r_multiple", DEFAULT_MULTIPLES[slot]) * TWO_PI / kappa
    if value < 0.0:
        raise PipelineError(f"option {slot}.duration must be >= 0 ns, got {value}")
    return round(value, 9)  # drop float noise of 2 pi / kappa (e.g. 49.99999999999999)


def _builder(slot: str):
    def build(ctx) -> StageBlock:
        return StageBlock(name=slot, kind="gap", plugin="", start=0.0, duration=gap_duration(ctx, slot))

    return build


@hookimpl
def demol_register_passes():
    return [
        PassRegistration(
            name="gap1", kind="stage", build=_builder("gap1"), after="readout_reset", group="gap_insertion",
            priority=BUILTIN_PRIORITY,
            description="t_gap1: resonator ring-down before leakage removal", option_names=OPTIONS,
        ),
        PassRegistration(
            name="gap2", kind="stage", build=_builder("gap2"), after="leakage_removal", group="gap_insertion",
            priority=BUILTIN_PRIORITY,
            description="t_gap2: resonator ring-down before qubit reset", option_names=OPTIONS,
        ),
    ]
