"""Helpers the built-in stage passes share; public so third-party plugins can use them.
Units: ns, GHz, rad/ns."""

from ..calibration.budget import DEFAULT_T_RISE
from ..model.ir import StageBlock
from ..physics.linewidths import resonator_linewidth
from ..physics.sideband import effective_sideband_coupling, sideband_amplitude
from ..physics.spectrum import ac_stark_transitions
from ..pipeline.hookspecs import BUILTIN_PRIORITY, PassRegistration
from ..pipeline.stage_options import Number, OptionalNumber, StageOptions
from ..pulses.builders import EDGE_RISES, flat_top_tone

__all__ = ["EDGE_RISES", "flat_top_tone", "effective_sideband_coupling", "sideband_amplitude", "tau_r_window",
           "calibrated_block", "quick_sideband_coupling", "stark_shifted_tones", "SidebandOptions", "sideband_stage",
           "builtin_stage"]


class SidebandOptions(StageOptions):
    """Options of Stages II and III: `duration` (ns; default: the window plan's), the erf ramp
    `t_rise` (ns) and, for the uncalibrated design only, `coupling_fraction` (of kappa_r / 4)."""

    duration: OptionalNumber = None
    t_rise: Number = DEFAULT_T_RISE
    coupling_fraction: Number = 1.0


def builtin_stage(name: str, build, *, after: str, description: str, options: type[StageOptions],
                  group: str | None = None) -> PassRegistration:
    """The registration of a built-in stage pass: anchored `after` a slot at BUILTIN_PRIORITY."""
    return PassRegistration(name=name, kind="stage", build=build, after=after, priority=BUILTIN_PRIORITY,
                            group=group, description=description, options=options)


def tau_r_window(ctx, multiple: float) -> float:
    """`multiple` x tau_r = 2 pi / kappa_r of the device (ns): the default stage windows, the
    paper's lengths in units of its tau_r = 100 ns, so that a slower or faster resonator gets
    windows of its own time scale (the sideband couplings are capped at a fraction of kappa_r)."""
    import math

    return round(multiple * 2.0 * math.pi / resonator_linewidth(ctx.qubit), 9)


def calibrated_block(ctx, name: str, design, window: float, t_rise: float) -> StageBlock | None:
    """The stage's block from its stored (or, with --calibrate, newly computed) calibration of
    `design(device, qubit, duration=window, t_rise=t_rise)` (and drift_window=..., for a robust
    calibration, `ctx.drift_window`); None when there is none (the stage then builds its quick design)."""
    robust = {} if ctx.drift_window is None else {"drift_window": ctx.drift_window}
    pulses = ctx.calibrated(lambda: design(ctx.device, ctx.qubit_name, duration=window, t_rise=t_rise, **robust),
                            window, {"t_rise": t_rise})
    return None if pulses is None else StageBlock(name=name, duration=window, pulses=pulses)


def quick_sideband_coupling(ctx, fraction: float) -> tuple[float, float]:
    """(coupling g~ = `fraction` x kappa_r / 4 (rad/ns), the f0 -> g1 sideband tone amplitude
    (rad/ns) that gives it): critical damping (fraction 1) of the swap into the decaying
    resonator, the quick (uncalibrated) designs' choice."""
    q = ctx.qubit
    coupling = fraction * 0.25 * resonator_linewidth(q)
    detuning = q.transmon.omega - q.resonator.omega
    return coupling, sideband_amplitude(q.g, q.transmon.delta, detuning, coupling)


def stark_shifted_tones(ctx, window: float, t_rise: float, tones: list[tuple[str, float, str]]) -> tuple:
    """Flat-top transmon-line tones (label, amplitude rad/ns, transition name of `Transitions`)
    held over the window together, each at its transition shifted by the AC Stark effect of all
    of them (`physics.spectrum.ac_stark_transitions`)."""
    bare = ctx.transitions
    shifted = ac_stark_transitions(ctx.device, ctx.qubit_name,
                                   [("transmon", amp, getattr(bare, name)) for _, amp, name in tones])
    line = ctx.line_name("transmon")
    return tuple(flat_top_tone(line, label, amp, window, getattr(shifted, name), t_rise) for label, amp, name in tones)


def sideband_stage(ctx, design, quick_tones) -> StageBlock:
    """A sideband stage (II or III) in its planned window: the calibrated `design` (stored, or
    computed with --calibrate); without one, the quick design's Stark-shifted tones
    `quick_tones(coupling, amplitude)` -> [(label, amplitude rad/ns, transition name)] from
    `quick_sideband_coupling` with the option coupling_fraction."""
    opts = ctx.stage_options
    window = ctx.window(ctx.current_pass)  # calibration.budget
    block = calibrated_block(ctx, ctx.current_pass, design, window, opts.t_rise)
    if block is not None:
        return block
    coupling, amplitude = quick_sideband_coupling(ctx, opts.coupling_fraction)
    pulses = stark_shifted_tones(ctx, window, opts.t_rise, quick_tones(coupling, amplitude))
    return StageBlock(name=ctx.current_pass, duration=window, pulses=pulses)
