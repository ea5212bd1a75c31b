"""`demol` command line: thin wrappers that parse, call the API and print.

User errors print one line `demol: error: ...` on stderr and exit with status 2, before any
long work: arguments and output paths are checked first. Ctrl-C ends any command within a
moment with status 130 (outputs are written only at the end, atomically, so nothing partial
is left); a closed pipe (`demol show ... | head`) ends quietly."""

from __future__ import annotations

import argparse
import os
import signal
import sys

from .. import __version__
from ..errors import DemolError
from .args import _efficiency, _levels, _non_negative, _Parser, _positive, _shots
from .commands import (
    _cmd_calibrate,
    _cmd_compile,
    _cmd_device,
    _cmd_plugins,
    _cmd_readout,
    _cmd_show,
    _cmd_simulate,
    _cmd_verify,
)
from .export import add_export_parser
from .fanout_commands import add_fanout_flags
from .robustness_output import add_robustness_flags

__all__ = ["main"]


def _add_backend_flag(p: argparse.ArgumentParser) -> None:
    from ..simulation.backends import backend_names  # numpy-only: no jax while building the parser

    p.add_argument("--backend", choices=backend_names(), default=None,
                   help="simulator backend (default: $DEMOL_SIM_BACKEND, else auto = numba when installed)")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="demol", description="Compile transmon demolition measurements into AWG-ready schedules.")
    parser.add_argument("--version", action="version", version=f"demol-compiler {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_compile_commands(sub)
    _add_simulation_commands(sub)
    add_export_parser(sub, _shots(True), _levels)
    return parser


def _add_robust_flags(p: argparse.ArgumentParser, what: str) -> None:
    from ..calibration.ensemble import AXES, DEFAULT_WINDOW

    p.add_argument("--robust", action="store_true", help=what)
    default = ",".join(f"{k}={v:g}" for k, v in DEFAULT_WINDOW.items())
    p.add_argument("--robust-window", default=None, metavar="DRIFT=W,...",
                   help=f"the drift window's half-widths (default {default}; drifts: "
                        + ", ".join(f"{k} ({u})" for k, (u, _) in AXES.items()) + "); implies --robust")


def _add_compile_commands(sub) -> None:
    """compile, calibrate, device, plugins and show."""
    p = sub.add_parser("compile", help="compile demolition_measure for a device into a schedule file")
    p.add_argument("device", help="device spec file (YAML/JSON) or built-in name, e.g. 'paper'")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--qubit", help="qubit name in the spec, e.g. q0")
    which.add_argument("--qubits", metavar="Q0,Q1,...|all",
                       help="measure several qubits at once (comma-separated, or 'all'): one chip schedule")
    p.add_argument("--out", required=True, help="output schedule, FILE.json or FILE.h5")
    p.add_argument("--disable", action="append", default=[], metavar="STAGE", help="drop a stage (repeatable)")
    p.add_argument("--replace", action="append", default=[], metavar="STAGE=PLUGIN", help="pick the plugin for a stage")
    p.add_argument("--allow-clipping", action="store_true", help="clip samples beyond full scale instead of failing")
    p.add_argument("--option", action="append", default=[], metavar="STAGE.KEY=VALUE",
                   help="a stage option over the spec's pipeline.options, e.g. qubit_reset.duration=500 (repeatable)")
    p.add_argument("--max-duration", type=_positive, default=None, metavar="NS",
                   help="bound on the schedule length (default 1100 ns)")
    p.add_argument("--budget", type=_positive, default=None, metavar="NS",
                   help="ns the stage windows are planned into (default: the spec's pipeline.budget, else 1000; "
                        "at most --max-duration): longer unconstrained windows are re-planned, the trade printed")
    p.add_argument("--no-calibrate", action="store_true",
                   help="do not calibrate stages that have no stored calibration (default: calibrate them, about "
                        "1-2 min on 2 cores, saved to the user store); they use their uncalibrated design, marked in "
                        "the provenance")
    p.add_argument("--calibrate", action="store_true", help=argparse.SUPPRESS)  # now the default; kept for old scripts
    _add_robust_flags(p, "use the calibrations robust over a drift window (made by demol calibrate --robust; "
                         "missing ones are calibrated)")
    p.set_defaults(func=_cmd_compile)

    p = sub.add_parser("calibrate", help="calibrate the stages of a device and store the result (1-2 min on 2 "
                                         "cores for the paper device)")
    p.add_argument("device")
    p.add_argument("--qubit", default=None, help="the qubit to calibrate (or --qubits for several, one task each)")
    p.add_argument("--store", default=None, metavar="DIR", help="calibration directory (default: the user store)")
    p.add_argument("--force", action="store_true", help="delete the records in --store DIR first")
    p.add_argument("--budget", type=_positive, default=None, metavar="NS",
                   help="ns the stage windows are planned into (default: the spec's pipeline.budget, else 1000)")
    p.add_argument("--no-check", dest="check", action="store_false",
                   help="skip the check of every stage alone with one more transmon level (about 5 min at 5 x 25)")
    _add_robust_flags(p, "calibrate each stage for the mean over an ensemble of drifted chips (docs/calibration.md "
                         "'Robust calibration'; about 7x the Stage I optimisation)")
    add_fanout_flags(p, "device")
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser("device", help="print a device spec as commented YAML (no name: list the built-in ones); "
                                      "'demol device fit MEASURED' fits bare parameters to measured values")
    p.add_argument("name", nargs="?", default=None, help="built-in name or spec file, or 'fit'")
    p.add_argument("file", nargs="?", default=None, help="with 'fit': a spec of measured values (docs/user-guide.md)")
    p.add_argument("--out", default=None, help="with 'fit': write the fitted spec here (.yaml) instead of stdout")
    p.set_defaults(func=_cmd_device)

    p = sub.add_parser("plugins", help="list installed passes with their distribution and version")
    p.set_defaults(func=_cmd_plugins)

    p = sub.add_parser("show", help="summarise a schedule file")
    p.add_argument("file")
    p.set_defaults(func=_cmd_show)


def _add_simulation_commands(sub) -> None:
    """simulate, readout and verify."""
    p = sub.add_parser("simulate", help="lab-frame Lindblad simulation of the played schedule")
    p.add_argument("file")
    p.add_argument("--initial", action="append", default=[],
                   help="initial transmon state(s): g, e, f, e+0.1f (repeat or comma-separate)")
    p.add_argument("--levels", type=_levels, default=None,
                   help="truncation N_Q,N_R, or N_Q,N_R,N_F with a Purcell filter (default: the spec's, 5,25 for "
                        "paper)")
    p.add_argument("--t-start", type=_non_negative, default=0.0, metavar="NS")
    p.add_argument("--t-stop", type=_positive, default=None, metavar="NS", help="default: end of the schedule")
    p.add_argument("--observe-every", type=_positive, default=1.0, metavar="NS")
    p.add_argument("--error", choices=("embedded", "halving", "none"), default="embedded",
                   help="integration-error estimate")
    p.add_argument("--final-rho", action="store_true", help="include the full final density matrix")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_backend_flag(p)
    p.add_argument("--out", required=True)
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("readout", help="single-shot SME readout check of Stage I")
    p.add_argument("file")
    p.add_argument("--shots", type=_shots(False), default=600)
    p.add_argument("--eta", type=_efficiency, default=1.0, help="measurement efficiency")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scheme", choices=("heterodyne", "homodyne"), default="heterodyne")
    p.add_argument("--levels", type=_levels, default=None, help="truncation N_Q,N_R (default: the spec's)")
    p.add_argument("--plot", default=None, metavar="PNG")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--out", required=True)
    add_fanout_flags(p, "chip schedule")
    p.set_defaults(func=_cmd_readout)

    p = sub.add_parser("verify", help="check a schedule end to end: fidelities, readout, figures (5 x 25, 600 "
                                      "shots: about 7 min on 2 cores; it prints its own estimate)")
    p.add_argument("file")
    p.add_argument("--device", default=None, help="simulate on this device spec instead of the one in the file")
    p.add_argument("--levels", type=_levels, default=None, help="truncation N_Q,N_R (default: the spec's)")
    p.add_argument("--shots", type=_shots(True), default=600)
    p.add_argument("--eta", type=_efficiency, default=1.0)
    p.add_argument("--also-eta", type=_efficiency, action="append", default=[], metavar="ETA",
                   help="one more SME readout at this efficiency (repeatable; each as long as the first)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fast", action="store_true",
                   help="fewer resonator levels (12; the transmon keeps the spec's) for a quick look, labelled in the "
                        "report")
    p.add_argument("--plots", default=None, metavar="DIR", help="write PNG figures and report.html here")
    p.add_argument("--quiet", action="store_true")
    _add_backend_flag(p)
    p.add_argument("--out", required=True)
    add_fanout_flags(p, "chip schedule")
    add_robustness_flags(p)
    p.set_defaults(func=_cmd_verify)


def _run_interruptibly(func, args):
    """func(args) in a worker thread while the main thread waits in short joins: Python runs a
    signal handler only in the main thread between bytecodes, and a compiled kernel called from the
    main thread (an SME batch, ~10-30 s) would hold Ctrl-C back until it returns."""
    import threading

    box: dict = {}

    def target():
        try:
            box["value"] = func(args)
        except BaseException as exc:  # re-raised in the main thread, where main() handles it
            box["error"] = exc

    worker = threading.Thread(target=target, name="demol-command", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.1)
    if "error" in box:
        raise box["error"]
    return box["value"]


def _interrupted(signum, frame):  # noqa: ARG001 - signal handler API
    """Ctrl-C: stop now, whatever threads or compiled kernels are running. Outputs are only
    written at the end (atomically), so none is left half-written."""
    try:
        from ..model.atomic import remove_pending

        remove_pending()
        sys.stderr.write("\ndemol: interrupted\n")
        sys.stderr.flush()
        from ..fanout.dask_client import close_active  # a LocalCluster and its workers; nothing when none is open

        close_active()
    finally:
        os._exit(130)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `demol` command."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a one-line argument error
        return int(exc.code or 0)
    if argv is None:  # the installed command (tests call main(argv) in-process)
        signal.signal(signal.SIGINT, _interrupted)
    import warnings

    from ..errors import DemolWarning

    default_show = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, DemolWarning):
            print(f"demol: warning: {message}", file=sys.stderr)
        else:
            default_show(message, category, filename, lineno, file, line)

    warnings.showwarning = show
    try:
        return _run_interruptibly(args.func, args) if argv is None else args.func(args)
    except DemolError as exc:
        print(f"demol: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("demol: interrupted", file=sys.stderr)
        return 130
    except ValueError as exc:  # e.g. a pydantic validation error of a value the API refuses
        if os.environ.get("DEMOL_DEBUG"):
            raise
        print(f"demol: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (demol show ... | head): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141

