"""The one-qubit compile: a one-qubit instruction + device -> SampledSchedule through the planned passes."""

from __future__ import annotations

import dataclasses
import datetime as _dt
import warnings
from collections.abc import Callable
from types import ModuleType

from .. import __version__
from ..calibration.ensemble import DriftWindow
from ..calibration.store import CalibrationStore
from ..errors import DemolWarning, PipelineError
from ..model.device import DeviceSpec
from ..model.instruction import DemolitionMeasure
from ..model.ir import CompileNotice, Provenance, SampledSchedule, TimedSchedule
from ..pulses.reconstruction import RULES
from .context import CompileContext
from .manager import plan_pipeline, plan_stage_windows, run_lowering, run_stage, validate_options
from .plugin_loader import discover_plugins

__all__ = ["compile_qubit"]


def compile_qubit(
    device: DeviceSpec,
    instruction: DemolitionMeasure,
    *,
    disable: tuple[str, ...] = (),
    replace: dict[str, str] | None = None,
    allow_clipping: bool = False,
    extra_plugins: dict[str, ModuleType] | None = None,
    created: str | None = None,
    calibrate: bool = False,
    store: CalibrationStore | None = None,
    progress: bool = False,
    options: dict[str, dict] | None = None,
    budget: float | None = None,
    on_notice: Callable[[CompileNotice], None] | None = None,
    plugins: list | None = None,
    drift_window: DriftWindow | None = None,
) -> SampledSchedule:
    """Compile `instruction` for `device`. `disable`/`replace` add to the spec's own
    pipeline config; `created` fixes the provenance time stamp (default: now, UTC).
    `options` ({stage: {key: value}}) override the spec's pipeline.options (`--option`).
    Stages use calibrations found in `store` (default: user store, then the shipped one);
    with `calibrate`, missing ones are computed and saved to the store's first directory
    (`progress`: calibrations that optimise show a progress bar on stderr). `budget` (ns) bounds
    the planned stage windows (default: the spec's pipeline.budget, else
    `calibration.budget.DEFAULT_BUDGET`; never above the instruction's max_duration). What the
    compile has to say (e.g. that a stage is being calibrated) is in the result's `notices` and goes
    to `on_notice` as it happens (the CLI prints it on stderr). `plugins`: the loaded plugins
    (`plugin_loader.discover_plugins`) when the caller has them (a chip compiles many qubits).
    `drift_window`: use (and with `calibrate` make) the calibrations robust over that window
    (`calibration.ensemble`, `demol calibrate --robust`)."""
    device.qubit(instruction.qubit)  # clear error for an unknown qubit
    config = device.pipeline
    plugins = discover_plugins(extra_plugins) if plugins is None else plugins
    stages, lowering = plan_pipeline(
        plugins,
        disable=tuple(config.disable) + tuple(disable),
        replace={**config.replace, **(replace or {})},
    )
    ctx = CompileContext(
        device=device,
        instruction=instruction,
        schedule=TimedSchedule(instruction=instruction, qubit=instruction.qubit),
        options={k: {**dict(config.options.get(k, {})), **dict((options or {}).get(k, {}))}
                 for k in {*config.options, *(options or {})}},
        allow_clipping=allow_clipping,
        calibrate=calibrate,
        progress=progress,
        store=store or CalibrationStore(),
        active_stages=tuple(p.name for p in stages),
        budget=budget if budget is not None else config.budget,
        on_notice=on_notice,
        drift_window=drift_window,
    )
    _drop_options_of_absent_stages(ctx, {p.name for p in stages} | {lowering.name}, plugins)
    validate_options(stages, ctx)
    if plan_stage_windows(stages, ctx).replanned:  # said before any stage is designed or calibrated
        warnings.warn(ctx.window_plan.summary(), DemolWarning, stacklevel=3)
    ctx, lines = _run_calibrating_last(stages, lowering, ctx)
    provenance = Provenance(
        package_version=__version__,
        device_name=device.name,
        device_spec_hash=device.spec_hash(),
        passes=tuple(p.record() for p in stages) + (lowering.record(),),
        created=created or _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        # the stages that found a record, then those that used their uncalibrated design
        calibrations=tuple(sorted(ctx.calibration_uses, key=lambda use: use.source == "uncalibrated")),
    )
    return SampledSchedule(device=device, timed=ctx.schedule, lines=lines, provenance=provenance,
                           reconstruction=RULES[0], notices=tuple(ctx.notices))


def _run_passes(stages, lowering, ctx: CompileContext):
    """Run the stage passes into `ctx.schedule`, then the lowering pass; its sampled lines."""
    for planned in stages:
        ctx.schedule = ctx.schedule.append(run_stage(planned, ctx))
    return run_lowering(lowering, ctx)


def _run_calibrating_last(stages, lowering, ctx: CompileContext):
    """(context, sampled lines) of the compile. With `calibrate`, the passes first run without
    calibrating (stored records or the uncalibrated designs, seconds), so that an error of the tones
    or the lines (a band no LO covers, a clipped line, a grid that overruns max_duration) shows
    before minutes of calibration rather than after. When every stage found its record, that run is
    the compile (its warnings are given then); otherwise it is discarded and the passes run again,
    calibrating what has no record. A run without calibration makes no notice."""
    if not ctx.calibrate:
        return ctx, _run_passes(stages, lowering, ctx)
    dry = dataclasses.replace(ctx, calibrate=False, progress=False, calibration_uses=[], notices=[],
                              schedule=TimedSchedule(instruction=ctx.instruction, qubit=ctx.qubit_name))
    dry.__dict__.update({k: v for k, v in vars(ctx).items() if k not in vars(dry)})  # cached plan, spectrum
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        lines = _run_passes(stages, lowering, dry)
    if all(use.source != "uncalibrated" for use in dry.calibration_uses):
        for w in {(str(w.message), w.category, w.filename, w.lineno): w for w in caught}.values():  # once each
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return dry, lines
    return ctx, _run_passes(stages, lowering, ctx)


def _drop_options_of_absent_stages(ctx: CompileContext, known: set[str], plugins) -> None:
    """Options of a disabled stage are dropped with a DemolWarning (attributed to the caller of
    `compile_schedule`); options of a stage no plugin provides are a PipelineError."""
    installed = {reg.name for plugin in plugins for reg in plugin.passes}
    for stage in list(ctx.options):
        if stage in known:
            continue
        if stage in installed:  # a disabled stage: its options have nothing to act on
            warnings.warn(f"options of the disabled stage '{stage}' are ignored "
                          f"({', '.join(sorted(ctx.options[stage]))})", DemolWarning, stacklevel=4)
            del ctx.options[stage]
            continue
        raise PipelineError(f"pipeline.options names stage '{stage}', which is not in the pipeline "
                            f"({', '.join(sorted(known))})")
