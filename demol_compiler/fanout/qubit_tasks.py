"""The fan-out's tasks: one qubit's work as a pure module-level function of (spec, qubit, options,
seed) that returns plain data (dicts of numbers, strings and lists), so that a Dask worker
anywhere can run it and send the result back, and the serial path calls the very same function.

    calibrate_task   spec: the device as JSON data (DeviceSpec.model_dump(mode="json")); calibrates
                     the qubit's one-qubit view (DeviceSpec.qubit_view) into a private store and
                     returns the new records (the caller saves them), optionally the stage check
    verify_task      spec: the qubit's two one-qubit schedules (`chip_specs`): the one-qubit verify
                     with its neighbours playing and alone, as a QubitCrosstalk dict
    readout_task     the same with the SME readout only

`options` are plain keyword options of the run (levels, shots, ...); `seed` the SME's seed (the
same for both runs of a qubit: common noise). Units as in the rest of the package (ns, GHz)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

__all__ = ["calibrate_task", "verify_task", "readout_task", "chip_specs"]


def calibrate_task(spec: dict, qubit: str, options: dict, seed: int) -> dict:  # noqa: ARG001 - no randomness
    """Calibrate every stage of `qubit`'s one-qubit view that has no record in options["read_dirs"]
    (store directories, read only; absent ones are skipped) and return {"qubit", "calibration"
    (the provenance's STAGE=KEY line), "records" (the new records' JSON data), "notices", and with
    options["check"] "check" (`stage_truncation_check`'s report)}. options["budget"]: ns (or None);
    options["robust_window"]: a robust calibration's window as `DriftWindow.parse` reads it (or None)."""
    from ..calibration.ensemble import DriftWindow
    from ..calibration.store import CalibrationStore
    from ..model.device import device_from_data
    from ..model.instruction import DemolitionMeasure
    from ..pipeline.compiler import compile_schedule

    view = device_from_data(spec, "the task's device").qubit_view(qubit)
    budget = options.get("budget")
    default_bound = DemolitionMeasure.model_fields["max_duration"].default
    instruction = DemolitionMeasure(qubit=qubit, max_duration=max(default_bound, budget or 0.0))
    with tempfile.TemporaryDirectory(prefix="demol-calibrate-") as tmp:
        store = CalibrationStore([Path(tmp), *(Path(d) for d in options.get("read_dirs", ()))])
        window = options.get("robust_window")
        schedule = compile_schedule(view, instruction, calibrate=True, store=store, progress=False, budget=budget,
                                    drift_window=None if window is None else DriftWindow.parse(window))
        records = [json.loads(p.read_text(encoding="utf-8")) for p in sorted(Path(tmp).glob("*.json"))]
    result = {"qubit": qubit, "calibration": schedule.provenance.calibration, "records": records,
              "notices": [str(n) for n in schedule.notices]}
    if options.get("check"):
        from ..verification.stage_checks import stage_truncation_check

        report = stage_truncation_check(schedule, progress=False)
        result["check"] = {**report, "figures": {k: list(v) for k, v in report["figures"].items()}}
    return result


def chip_specs(chip, qubits) -> dict[str, dict]:
    """The spec of each qubit's verify or readout task: {"neighbours": view with its feedline's
    tones, "alone": view with its own only (None when nobody else plays on its line: the same
    run), "feedline": its name or None, "others": the feedline's other members}."""
    specs = {}
    for q in qubits:
        feed = chip.device.feedline_of(q)
        others = [] if feed is None else [m for m in feed[1].members if m != q and m in chip.qubits]
        specs[q] = {"neighbours": chip.view(q, neighbours=True),
                    "alone": chip.view(q, neighbours=False) if others else None,
                    "feedline": None if feed is None else feed[0], "others": others}
    return specs


def _crosstalk(spec: dict, qubit: str, options: dict, run, kind: str, idle=None) -> dict:
    from ..verification.chip_report import qubit_crosstalk

    with_run = run(spec["neighbours"])
    alone_run = with_run if spec["alone"] is None else run(spec["alone"])
    levels = options.get("levels")
    return qubit_crosstalk(qubit, spec["feedline"], spec["others"], with_run, alone_run, kind,
                           levels=None if levels is None else list(levels),
                           idle=None if idle is None else idle(spec)).to_dict()


def _idle(options: dict):
    """The idle figures of a task's spec (`verification.crosstalk.idle_figures`), or None."""
    from ..verification.crosstalk import idle_figures

    def figures(spec):
        if spec["alone"] is None:
            return None
        fig = idle_figures(spec["neighbours"], spec["alone"], tuple(spec["others"]), levels=options.get("levels"),
                           backend=options.get("backend"))
        return None if fig is None else fig.to_dict()

    return figures


def verify_task(spec: dict, qubit: str, options: dict, seed: int) -> dict:
    """`verify_schedule` of the qubit's view with and without its neighbours (options: levels,
    shots, eta, fast, backend, extra_etas), and its idle figures through its neighbours' tones
    (`verification.crosstalk.idle_figures`); a QubitCrosstalk dict."""
    from ..verification.verify import verify_schedule

    def run(schedule):
        return verify_schedule(schedule, levels=options.get("levels"), shots=options.get("shots", 600),
                               eta=options.get("eta", 1.0), seed=seed, fast=bool(options.get("fast")),
                               progress=False, backend=options.get("backend"),
                               extra_etas=tuple(options.get("extra_etas", ()))).report.to_dict()

    return _crosstalk(spec, qubit, options, run, "verify", idle=_idle(options))


def readout_task(spec: dict, qubit: str, options: dict, seed: int) -> dict:
    """`run_readout` of the qubit's view with and without its neighbours (options: shots, eta,
    scheme, levels); a QubitCrosstalk dict of the readout figures."""
    from ..readout import run_readout
    from ..verification.verify_report import ReadoutFigures

    def run(schedule):
        result = run_readout(schedule, shots=options.get("shots", 600), eta=options.get("eta", 1.0), seed=seed,
                             scheme=options.get("scheme", "heterodyne"), levels=options.get("levels"),
                             progress=False)
        return ReadoutFigures.from_result(result).to_dict()

    return _crosstalk(spec, qubit, options, run, "readout")
