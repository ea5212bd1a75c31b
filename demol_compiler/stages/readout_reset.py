"""Stage I: combined qubit readout and resonator reset (paper Sec. III A), a thin pass over its
designs in the calibration layer: by default the conditional-displacement readout
(`calibration.conditional`, with optimal control, `calibration.readout_control`), or with option
conditional_drive 0 the dispersive readout with active resonator reset
(`calibration.readout_design`); both start with an ef shelving pulse unless `shelve` is 0. With
`min_snr`, the best measured design in the calibration store that reaches that SNR. The window is
planned by `calibration.budget` (2 tau_r, 1 tau_r for the dispersive readout). Units: ns, rad/ns.
"""

from __future__ import annotations

from ..calibration.budget import DEFAULT_T_RISE
from ..calibration.readout_design import (
    CONTROL_VERSION,
    DEFAULT_PHOTONS,
    DEFAULT_READOUT_FRACTION,
    DEFAULT_SHELVE_DURATION,
    design_conditional_stage,
    design_dispersive_readout,
    select_measured,
)
from ..model.ir import StageBlock
from ..pipeline.hookspecs import BUILTIN_PRIORITY, PassRegistration, hookimpl
from ..pipeline.stage_options import Flag, Number, OptionalNumber, StageOptions


class ReadoutResetOptions(StageOptions):
    """Stage I options (`calibration.readout_design`, `calibration.conditional`). `w_g` None:
    0.7 for the dispersive design, 0.5 for the conditional one; `conditional_drive` None: the
    device's default drive (rad/ns), <= 0: the dispersive design."""

    duration: OptionalNumber = None
    photons: Number = DEFAULT_PHOTONS
    t_rise: Number = DEFAULT_T_RISE
    readout_fraction: Number = DEFAULT_READOUT_FRACTION
    w_g: OptionalNumber = None
    shelve: Flag = True
    shelve_duration: Number = DEFAULT_SHELVE_DURATION
    min_snr: OptionalNumber = None
    conditional_drive: OptionalNumber = None
    conditional_frequency: OptionalNumber = None
    optimise: Flag = True
    reset_weight: Number = 1.0


def build(ctx) -> StageBlock:
    opts = ctx.stage_options
    window = ctx.window("readout_reset")
    if opts.min_snr is not None:
        record = select_measured(ctx.store, ctx.device.qubit_physics_hash(ctx.qubit_name), ctx.qubit_name,
                                 opts.min_snr, opts.duration)
        ctx.record_calibration(record.key, "measured")
        return StageBlock(name="readout_reset", duration=record.duration, pulses=record.pulses)
    if opts.conditional_drive is None or opts.conditional_drive > 0.0:
        return StageBlock(name="readout_reset", duration=window, pulses=_conditional(ctx, opts, window))
    pulses = design_dispersive_readout(
        ctx.qubit, ctx.transitions, window=window, photons=opts.photons, t_rise=opts.t_rise,
        split=opts.readout_fraction, w_g=0.7 if opts.w_g is None else opts.w_g, shelve=opts.shelve,
        shelve_duration=opts.shelve_duration,
    )
    return StageBlock(name="readout_reset", duration=window, pulses=pulses)


def _conditional(ctx, opts: ReadoutResetOptions, window: float):
    """The conditional-displacement tones: stored or calibrated (`demol calibrate`, or compile
    --calibrate; about 1 min on 2 cores, with `optimise` a few more), else the quick design."""
    params = {"t_rise": opts.t_rise}
    if opts.optimise:
        params["control"] = CONTROL_VERSION
    # an interrupted optimisation resumes from its checkpoint (removed once the record is saved)
    checkpoint = ctx.store.directories[0] / f"readout_reset-{ctx.calibration_key(window, params)[:16]}.checkpoint"

    def make(calibrate: bool = True):
        return design_conditional_stage(
            ctx.device, ctx.qubit_name, ctx.transitions, window=window, amplitude=opts.conditional_drive,
            frequency=opts.conditional_frequency, t_rise=opts.t_rise, shelve=opts.shelve,
            shelve_duration=opts.shelve_duration, optimise=opts.optimise, w_g=0.5 if opts.w_g is None else opts.w_g,
            reset_weight=opts.reset_weight, checkpoint=checkpoint, progress=ctx.progress, calibrate=calibrate,
            drift_window=ctx.drift_window)

    stored = ctx.calibrated(make, window, params)
    return stored if stored is not None else make(calibrate=False)[0]


@hookimpl
def demol_register_passes():
    return [
        PassRegistration(
            name="readout_reset",
            kind="stage",
            build=build,
            after=None,
            priority=BUILTIN_PRIORITY,
            description="Stage I: ef shelving, readout tone + active resonator reset (about 1 tau_r)",
            options=ReadoutResetOptions,
        )
    ]
