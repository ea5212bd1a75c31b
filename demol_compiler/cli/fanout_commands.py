"""The fan-out forms of `demol calibrate`, `demol verify` and `demol readout` (docs/distributed.md):
one task per qubit, on a LocalCluster (--workers N processes, one thread each), on an existing
Dask cluster (--scheduler ADDRESS or $DASK_SCHEDULER_ADDRESS), or here (--workers 0).

Exit status: 0 every qubit done; 1 a qubit failed (each named with its error on stderr; the other
qubits finish, and their results are written only where the output is per qubit, i.e. the
calibration store: a report file holds every qubit or is not written); 2 a user error found
before any task runs (a flag, an unknown qubit, a scheduler that does not answer); 130 Ctrl-C
(the cluster closed, no file written).

Importing this module imports neither Dask nor jax."""

from __future__ import annotations

import argparse
import sys

from ..errors import DemolError
from .args import _backend

__all__ = ["add_fanout_flags", "is_chip", "select_qubits", "check_one_qubit_flags", "calibrate_many",
           "verify_chip_file", "readout_chip_file", "print_stage_check"]


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"0 (run here, no Dask) or a number of worker processes, got {value}")
    return value


def add_fanout_flags(p: argparse.ArgumentParser, what: str) -> None:
    """--qubits, --workers and --scheduler of a fan-out command (`what`: 'device' or 'chip schedule')."""
    p.add_argument("--qubits", default=None, metavar="Q0,Q1|all",
                   help=f"the {what}'s qubits to run, one task each (comma-separated, or 'all')"
                        + ("; default all" if what != "device" else ""))
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="worker processes of the LocalCluster, one thread each (default: the cores, at most one "
                        "per qubit; 0: run here without Dask)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://HOST:8786 (default: $DASK_SCHEDULER_ADDRESS, else "
                        "a LocalCluster)")


def is_chip(schedule) -> bool:
    """Whether a loaded schedule is a chip's (several members) rather than one qubit's."""
    from ..model.chip_schedule import ChipSchedule

    return isinstance(schedule, ChipSchedule)


def select_qubits(text: str | None, available, where: str) -> tuple[str, ...]:
    """The qubits of --qubits (None or 'all': every one of `available`, in its order)."""
    available = tuple(available)
    if text is None or text.strip() == "all":
        return available
    names = [x.strip() for x in text.split(",") if x.strip()]
    if not names:
        raise DemolError(f"--qubits {text!r}: expected Q0,Q1,... or all")
    unknown = [q for q in names if q not in available]
    if unknown:
        raise DemolError(f"--qubits: {where} has no qubit {', '.join(unknown)} (it has: {', '.join(available)})")
    if len(set(names)) != len(names):
        raise DemolError(f"--qubits {text}: names a qubit twice")
    return tuple(names)


def check_one_qubit_flags(args: argparse.Namespace, schedule) -> None:
    """A one-qubit schedule runs as before: --qubits may only name its qubit (or all), and
    --workers / --scheduler have nothing to fan out (one note line) unless --robustness runs its
    drift parameters as tasks."""
    select_qubits(args.qubits, (schedule.timed.qubit,), f"the one-qubit schedule {args.file}")
    if (args.workers is not None or args.scheduler is not None) and not getattr(args, "robustness", False):
        print("demol: note: a one-qubit schedule is one task: --workers/--scheduler are not used", file=sys.stderr)


def _fail(run) -> int:
    """The failed qubits, one line each on stderr; exit status 1."""
    for outcome in run.failed:
        print(f"demol: error: {outcome.qubit}: {outcome.error}", file=sys.stderr)
    done = len(run.outcomes) - len(run.failed)
    print(f"demol: {len(run.failed)} of {len(run.outcomes)} qubits failed ({done} finished)", file=sys.stderr)
    return 1


def calibrate_many(args: argparse.Namespace, device, qubits: tuple[str, ...], store) -> int:
    """demol calibrate DEVICE --qubits ...: one task per qubit (its one-qubit view); the new
    records of every finished qubit go into the store, also when another failed."""
    from ..fanout import calibrate_qubits
    from .args import drift_window_of

    run = calibrate_qubits(device, qubits, store, budget=args.budget, check=args.check, workers=args.workers,
                           scheduler=args.scheduler, progress=True, drift_window=drift_window_of(args))
    for outcome in run.outcomes:
        if not outcome.ok:
            continue
        for notice in outcome.result["notices"]:
            print(f"{outcome.qubit}: {notice}", file=sys.stderr)
        print(f"calibrated {args.device} {outcome.qubit}: {outcome.result['calibration'] or 'nothing to calibrate'} "
              f"in {store.directories[0]}")
        if "check" in outcome.result:
            print_stage_check(outcome.result["check"], outcome.qubit)
    return _fail(run) if run.failed else 0


def print_stage_check(report: dict, qubit: str | None = None) -> None:
    """The table of `stage_truncation_check`'s report, and its warning on stderr."""
    from ..verification.truncation import TRUNCATION_WARNING

    n, m = report["levels"][0], report["check_levels"][0]
    head = f"{qubit} " if qubit else ""
    print(f"{head + 'stage figure':<48}{n} levels  {m} levels   change")
    for name, (base, more, change) in report["figures"].items():
        mark = "  > %.1f %%" % (100 * TRUNCATION_WARNING) if abs(change) > TRUNCATION_WARNING else ""
        print(f"{head + name:<48}{100 * base:7.3f} %  {100 * more:7.3f} %  {100 * change:+.3f} %{mark}")
    if report["warning"]:
        print(f"demol: warning: {head}{report['warning']}", file=sys.stderr)


def _chip_options(args: argparse.Namespace, chip, kind: str) -> tuple[tuple[str, ...], dict]:
    if getattr(args, "plots", None):
        raise DemolError("--plots: not available for a chip schedule yet (the report's per-qubit figures are in --out)")
    if getattr(args, "plot", None):
        raise DemolError("--plot: not available for a chip schedule yet (the per-qubit figures are in --out)")
    qubits = select_qubits(args.qubits, chip.qubits, f"the chip schedule {args.file}")
    options = {"levels": args.levels, "shots": args.shots, "eta": args.eta}
    if kind == "verify":
        options.update(fast=args.fast, backend=_backend(args.backend), extra_etas=tuple(args.also_eta))
    else:
        options.update(scheme=args.scheme)
    return qubits, options


def verify_chip_file(args: argparse.Namespace, chip) -> int:
    """demol verify CHIP_FILE: each qubit's one-qubit verify with its neighbours playing and alone."""
    from ..fanout import verify_chip

    qubits, options = _chip_options(args, chip, "verify")
    report, run = verify_chip(chip, qubits, options, args.seed, workers=args.workers, scheduler=args.scheduler,
                              progress=not args.quiet)
    return _write_chip_report(args, report, run, "chip verification report")


def readout_chip_file(args: argparse.Namespace, chip) -> int:
    """demol readout CHIP_FILE: each qubit's SME readout with its neighbours playing and alone."""
    from ..fanout import readout_chip

    qubits, options = _chip_options(args, chip, "readout")
    report, run = readout_chip(chip, qubits, options, args.seed, workers=args.workers, scheduler=args.scheduler,
                               progress=not args.quiet)
    return _write_chip_report(args, report, run, "chip readout report")


def _write_chip_report(args: argparse.Namespace, report, run, what: str) -> int:
    from ..model.atomic import write_json

    if report is None:
        return _fail(run)
    write_json(args.out, report.to_dict(), what)
    print(f"wrote {args.out}: {len(report.members)} qubits on {run.where}, {run.wall_time_s:.1f} s")
    _print_chip_table(report)
    return 0


#: The figures the terminal table shows (the report has every figure).
_TABLE = (("reset_fidelity.g", "P(g) from g"), ("reset_fidelity.e", "P(g) from e"),
          ("reset_fidelity.e+0.1f", "P(g) from e+0.1f"), ("readout.snr", "readout SNR"),
          ("readout.assignment_fidelity", "readout F_a"))


def _print_chip_table(report) -> None:
    print(f"{'qubit':<8}{'figure':<20}{'neighbours':>12}{'alone':>12}{'difference':>12}")
    for block in report.members:
        for key, label in _TABLE:
            if key not in block.with_neighbours:
                continue
            a, b, d = block.with_neighbours[key], block.alone[key], block.difference[key]
            scale, unit = (1.0, "") if key == "readout.snr" else (100.0, " %")
            print(f"{block.qubit:<8}{label:<20}{scale * a:>10.4f}{unit:2}{scale * b:>10.4f}{unit:2}"
                  f"{scale * d:>+10.4f}{unit:2}")
        if block.idle:
            i = block.idle
            print(f"{block.qubit:<8}idle through {', '.join(i['neighbours'])}'s tones ({i['window_ns']:.0f} ns): "
                  f"{i['photons_max']:.3g} photons at most, coherence -{100 * i['dephasing']:.2f} %, "
                  f"Stark {i['stark_shift_mhz']:+.3f} MHz")
        for line in block.penalties:
            print(f"demol: warning: {block.qubit}: {line}", file=sys.stderr)
