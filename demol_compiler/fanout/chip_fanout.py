"""The fan-out's API: a chip's verify or readout, and the calibration of several qubits, one task
per qubit (`qubit_tasks`) on a Dask cluster or in this process (`run_per_qubit`).

    from demol_compiler.fanout import verify_chip
    report, run = verify_chip(chip, ["q0", "q1"], {"levels": (3, 6), "shots": 16}, seed=0, workers=2)
    report.member("q0").difference["reset_fidelity.e"]     # P(g) from e: neighbours - alone

`report` is None when a qubit failed (`run.failed` says which and why): a chip report holds
every qubit or none."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..verification.chip_report import CHIP_DEFINITIONS, P_G_TOLERANCE, SNR_TOLERANCE, ChipReport, QubitCrosstalk
from .fanout_runner import FanoutRun, Job, run_per_qubit
from .qubit_tasks import calibrate_task, chip_specs, readout_task, verify_task

__all__ = ["verify_chip", "readout_chip", "calibrate_qubits", "save_calibrations"]


def _chip_run(kind: str, chip, qubits: Sequence[str], options: dict, seed: int, **where) -> tuple[ChipReport | None,
                                                                                                   FanoutRun]:
    task = verify_task if kind == "verify" else readout_task
    specs = chip_specs(chip, qubits)
    jobs = [Job(q, specs[q], dict(options), seed) for q in qubits]
    run = run_per_qubit(task, jobs, what=kind, **where)
    if run.failed:
        return None, run
    report = ChipReport(
        kind=kind, device=chip.device.name, device_spec_hash=chip.provenance.device_spec_hash, qubits=list(qubits),
        feedlines={name: list(feed.members) for name, feed in (chip.device.feedlines or {}).items()},
        duration_ns=float(chip.duration), settings={**_plain(options), "seed": seed},
        tolerances={"p_g": P_G_TOLERANCE, "snr_relative": SNR_TOLERANCE},
        members=[QubitCrosstalk.from_dict(o.result) for o in run.outcomes], fanout=run.summary(),
        definitions=CHIP_DEFINITIONS)
    return report, run


def _plain(options: dict) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in options.items()}


def verify_chip(chip, qubits: Sequence[str], options: dict, seed: int = 0, *, workers: int | None = None,
                scheduler: str | None = None, progress: bool = True) -> tuple[ChipReport | None, FanoutRun]:
    """The one-qubit verify of each of `qubits` of ChipSchedule `chip`, with its feedline's other
    tones playing and alone (`qubit_tasks.verify_task`; options as `verify_schedule`'s keywords:
    levels, shots, eta, fast, backend, extra_etas)."""
    return _chip_run("verify", chip, qubits, options, seed, workers=workers, scheduler=scheduler, progress=progress)


def readout_chip(chip, qubits: Sequence[str], options: dict, seed: int = 0, *, workers: int | None = None,
                 scheduler: str | None = None, progress: bool = True) -> tuple[ChipReport | None, FanoutRun]:
    """The SME readout of each of `qubits` with and without its neighbours (options: shots, eta,
    scheme, levels)."""
    return _chip_run("readout", chip, qubits, options, seed, workers=workers, scheduler=scheduler,
                     progress=progress)


def calibrate_qubits(device, qubits: Sequence[str], store, *, budget: float | None = None, check: bool = False,
                     workers: int | None = None, scheduler: str | None = None, progress: bool = True,
                     drift_window=None) -> FanoutRun:
    """Calibrate each qubit's one-qubit view (`qubit_tasks.calibrate_task`, reading the records
    of `store`'s directories), then save every finished qubit's new records into `store`'s first
    directory, also when other qubits failed (the store is per record, so nothing is partial).
    `drift_window`: a robust calibration's (`calibration.ensemble.DriftWindow`; None: nominal)."""
    spec = device.model_dump(mode="json")
    options = {"read_dirs": [str(d) for d in store.directories], "budget": budget, "check": check,
               "robust_window": None if drift_window is None else drift_window.text()}
    run = run_per_qubit(calibrate_task, [Job(q, spec, options, 0) for q in qubits], what="calibrate",
                        workers=workers, scheduler=scheduler, progress=progress)
    save_calibrations(run, store)
    return run


def save_calibrations(run: FanoutRun, store) -> list[Path]:
    """Write the new records of every finished calibrate task into `store`'s first directory."""
    from ..calibration.store import CalibrationRecord

    paths = []
    for outcome in run.outcomes:
        for data in (outcome.result or {}).get("records", ()):
            paths.append(store.save(CalibrationRecord.from_dict(data, f"the calibrate task of {outcome.qubit}")))
    return paths
