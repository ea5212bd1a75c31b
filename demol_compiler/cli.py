"""`demol` command line: thin wrappers that parse, call the API and print.

User errors print one line `demol: error: ...` on stderr and exit with status 2, before any
long work: arguments and output paths are checked first. Ctrl-C ends any command within a
moment with status 130 (outputs are written only at the end, atomically, so nothing partial
is left); a closed pipe (`demol show ... | head`) ends quietly."""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from pathlib import Path

import numpy as np

from . import __version__
from .errors import DemolError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse with the CLI's one-line error format (usage stays in --help)."""

    def error(self, message: str):  # noqa: D102 - argparse API
        print(f"demol: error: {self.prog}: {message}", file=sys.stderr)
        raise SystemExit(2)


def _number(accept, requirement: str):
    """An argparse type: a float for which accept(value) holds, else `requirement` in the error."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
        if not accept(value):
            raise argparse.ArgumentTypeError(f"{requirement}, got {text}")
        return value

    return parse


_positive = _number(lambda v: v > 0.0, "must be positive")
_non_negative = _number(lambda v: v >= 0.0, "must not be negative")
_efficiency = _number(lambda v: 0.0 < v <= 1.0, "a measurement efficiency lies in (0, 1]")


def _shots(minimum_zero: bool):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not (value >= 8 or (minimum_zero and value == 0)):
            raise argparse.ArgumentTypeError(
                f"need at least 8 (4 per state for cross-fitted weights){' or 0 to skip the readout' if minimum_zero else ''}, got {value}")
        return value

    return parse


def _check_output(path: str | None, what: str, suffixes: tuple[str, ...] | None = None) -> None:
    """Fail before any work when `path` cannot be written: missing folder, a folder in its
    place, or (with `suffixes`) a file type the command cannot write."""
    if path is None:
        return
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise DemolError(f"{what} {path}: expected a {' or '.join(suffixes)} file")
    if p.is_dir():
        raise DemolError(f"{what} {path}: is a folder")
    _writable_folder(p.parent if str(p.parent) else Path("."), what, path)


def _writable_folder(folder: Path, what: str, path: str) -> None:
    if not folder.is_dir():
        raise DemolError(f"{what} {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise DemolError(f"{what} {path}: folder {folder} is not writable")


def _notice_uncalibrated(schedule, device: str, qubit: str) -> None:
    """One line on stderr when a stage found no stored calibration for this device's physics
    and fell back to its uncalibrated design (marked `STAGE=uncalibrated` in the provenance)."""
    entries = (schedule.provenance.calibration or "").split(",")
    missing = [e.split("=")[0] for e in entries if e.endswith("=uncalibrated")]
    if missing:
        print(f"demol: note: no stored calibration for {', '.join(missing)} of this device (its physics or stage options match no "
              f"stored record): --no-calibrate uses the uncalibrated design, marked in the provenance; "
              f"`demol calibrate {device} --qubit {qubit}` (about 1-2 min) or compile without --no-calibrate makes one",
              file=sys.stderr)


def _parse_options(items: list[str]) -> dict[str, dict]:
    """--option STAGE.KEY=VALUE items as {stage: {key: value}}; VALUE is read as YAML (a number,
    true/false, or text)."""
    import yaml

    out: dict[str, dict] = {}
    for item in items:
        name, sep, text = item.partition("=")
        stage, dot, key = name.partition(".")
        if not (sep and dot and stage and key):
            raise DemolError(f"--option {item!r}: expected STAGE.KEY=VALUE, e.g. qubit_reset.duration=500")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            value = text
        if isinstance(value, float) and not math.isfinite(value):
            raise DemolError(f"--option {item!r}: the value must be finite")
        if not isinstance(value, (int, float, str, bool)):
            raise DemolError(f"--option {item!r}: the value must be a number, true/false or text")
        out.setdefault(stage, {})[key] = value
    return out


def _parse_replace(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        stage, sep, plugin = item.partition("=")
        if not sep or not stage or not plugin:
            raise DemolError(f"--replace expects STAGE=PLUGIN, got {item!r}")
        out[stage] = plugin
    return out


def _cmd_compile(args: argparse.Namespace) -> int:
    from .model.formats import registered_formats

    _check_output(args.out, "--out", tuple(s for fmt in registered_formats() for s in fmt.suffixes))
    from .model.instruction import DemolitionMeasure
    from .pipeline.compiler import compile_schedule
    from .schedule import save_schedule

    device = _load_device(args.device)
    instruction = DemolitionMeasure(qubit=args.qubit, **({"max_duration": args.max_duration} if args.max_duration else {}))
    options = dict(disable=tuple(args.disable), replace=_parse_replace(args.replace), allow_clipping=args.allow_clipping,
                   options=_parse_options(args.option))
    # first without calibrating (seconds): every error of the spec, the options or legalisation
    # shows before minutes of calibration; then calibrate what has no stored record
    schedule = compile_schedule(device, instruction, **options)
    if "=uncalibrated" in (schedule.provenance.calibration or "") and not args.no_calibrate:
        schedule = compile_schedule(device, instruction, calibrate=True, progress=True, **options)
    _notice_uncalibrated(schedule, args.device, args.qubit)
    save_schedule(schedule, args.out)
    stages = " -> ".join(b.name for b in schedule.timed.blocks)
    print(f"wrote {args.out}: {schedule.duration:.1f} ns, {len(schedule.lines)} lines, stages {stages}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .calibration.store import CalibrationStore
    from .model.instruction import DemolitionMeasure
    from .pipeline.compiler import compile_schedule

    store_dir = Path(args.store) if args.store else None
    # a fresh calibration: read nothing but the target directory, write there
    store = CalibrationStore([store_dir]) if store_dir else CalibrationStore()
    if args.force and store_dir is None:
        raise DemolError("--force needs --store DIR (it recalibrates into that directory)")
    if args.force:
        for old in store_dir.glob("*.json"):
            old.unlink()
    schedule = compile_schedule(_load_device(args.device), DemolitionMeasure(qubit=args.qubit), calibrate=True, store=store,
                                progress=True)
    print(f"calibrated {args.device} {args.qubit}: {schedule.provenance.calibration or 'nothing to calibrate'} in {store.directories[0]}")
    return 0


def _load_device(name: str):
    """A built-in device or a spec file; a spec of measured values is fitted (one note line)."""
    from .physics.fit import load_any_device

    device, fit = load_any_device(name)
    if fit is not None:
        print(f"demol: note: {name}: bare parameters fitted to the measured values (residuals <= "
              f"{fit.max_residual:.1e} GHz; "
              f"see demol device fit {name})", file=sys.stderr)
    return device


def _cmd_device(args: argparse.Namespace) -> int:
    from .model.device import builtin_device_names

    if args.name is None:
        print("\n".join(builtin_device_names()))
        return 0
    if args.name == "fit":
        return _device_fit(args)
    if args.file is not None:
        raise DemolError(f"demol device {args.name} takes no file (did you mean: demol device fit {args.file}?)")
    device = _load_device(args.name)
    sys.stdout.write(_device_header(device) + device.to_yaml(commented=True))
    return 0


def _device_fit(args: argparse.Namespace) -> int:
    """demol device fit MEASURED [--out SPEC]: the bare spec of a measured one, residuals on stderr."""
    from .model.atomic import atomic_write
    from .physics.fit import fit_device
    from .model.device import read_spec_data

    if args.file is None:
        raise DemolError("demol device fit needs a spec of measured values: demol device fit measured.yaml")
    _check_output(args.out, "--out", (".yaml", ".yml"))
    data, source = read_spec_data(args.file)
    fit = fit_device(data, source)
    text = _device_header(fit.device) + "# fitted by demol device fit from " + source + ":\n" + "".join(
        f"#   {line}\n" for line in fit.table().splitlines()) + fit.device.to_yaml(commented=True)
    print(fit.table(), file=sys.stderr)
    if args.out is None:
        sys.stdout.write(text)
    else:
        atomic_write(Path(args.out), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"), what="device spec")
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


def _device_header(device) -> str:
    """Comment lines with what a lab measures, from the spec's bare model (exact diagonalisation)."""
    from .physics.spectrum import transitions

    lines = [f"# device '{device.name}': units GHz, ns, K, rad/ns (full_scale). Bare parameters; the spectrum",
             "# of this model, for comparison with measured values:"]
    for name in device.qubits:
        tr = transitions(device, name)
        lines.append(f"#   {name}: f_ge {tr.ge:.6f}, f_ef {tr.ef:.6f}, resonator with the qubit in g / e "
                     f"{tr.resonator_g:.6f} / {tr.resonator_e:.6f} GHz, chi/2pi = (f_r|e - f_r|g)/2 {1e3 * tr.chi:.4f} MHz")
    return "\n".join(lines) + "\n"


def _cmd_plugins(args: argparse.Namespace) -> int:
    from .pipeline.manager import plan_pipeline
    from .pipeline.registry import discover_plugins

    plugins = discover_plugins()
    stages, lowering = plan_pipeline(plugins)
    order = {p.name: k for k, p in enumerate(stages + [lowering])}
    passes = sorted(
        ((reg, plugin) for plugin in plugins for reg in plugin.passes),
        key=lambda item: (order.get(item[0].name, len(order)), item[0].name),
    )
    rows = [("stage", "kind", "anchor", "priority", "plugin", "distribution", "version", "description")]
    for reg, plugin in passes:
        anchor = f"after {reg.after}" if reg.after else f"before {reg.before}" if reg.before else "-"
        rows.append((reg.name, reg.kind, anchor, str(reg.priority), plugin.name, plugin.distribution, plugin.version,
                     reg.description))
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]) - 1)]
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1])
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from .schedule import load_schedule
    from .summary import summarise

    print(summarise(load_schedule(args.file)))
    return 0


def _levels(text: str) -> tuple[int, int]:
    """argparse type of --levels: N_Q,N_R."""
    try:
        nq, nr = (int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N_Q,N_R (e.g. 5,25), got {text!r}") from None
    if nq < 3 or nr < 2:
        raise argparse.ArgumentTypeError(f"{text}: need at least 3 transmon and 2 resonator levels")
    return nq, nr


def _initial(items: list[str]) -> list[str]:
    out = [x.strip() for item in items for x in item.split(",") if x.strip()]
    return out or ["g"]


def _backend(name: str | None) -> str:
    """The simulator backend a command uses (--backend, else $DEMOL_SIM_BACKEND, else auto),
    checked before any work starts."""
    from .simulation.backends import resolve_backend

    try:
        return resolve_backend(name)
    except ValueError as exc:
        raise DemolError(f"--backend {name}: {exc}" if name else str(exc)) from None


def _cmd_simulate(args: argparse.Namespace) -> int:
    _check_output(args.out, "--out", (".json",))
    from .model.atomic import write_json
    from .schedule import load_schedule
    from .verification.verify import simulate_schedule

    backend = _backend(args.backend)
    schedule = load_schedule(args.file)
    error = {"embedded": True, "halving": "halving", "none": False}[args.error]
    try:
        result = simulate_schedule(
            schedule, _initial(args.initial), levels=args.levels, t_start=args.t_start, t_stop=args.t_stop,
            observe_every=args.observe_every, progress=not args.quiet, error_estimate=error, backend=backend,
        )
    except ValueError as exc:  # bad window, bad initial-state label
        raise DemolError(str(exc)) from None
    data = result.to_dict(include_final_rho=args.final_rho)
    data.update({"schedule": str(args.file), "t_start_ns": args.t_start, "model": "lab frame, no RWA, drives from the sampled I/Q"})
    write_json(args.out, data, "simulation result")
    pg = ", ".join(f"{lab}: P_g={result.populations[k, -1, 0]:.5f}" for k, lab in enumerate(result.labels))
    err = "" if result.integration_error is None else f", integration error <= {float(np.max(result.integration_error)):.2e}"
    print(f"wrote {args.out}: {result.times[-1]:.1f} ns at {result.levels[0]}x{result.levels[1]} in {result.wall_time:.1f} s "
          f"[{result.backend}] ({pg}{err})")
    return 0


def _cmd_readout(args: argparse.Namespace) -> int:
    _check_output(args.out, "--out", (".json",))
    _check_output(args.plot, "--plot", (".png", ".pdf", ".svg"))
    from .model.atomic import write_json
    from .readout import plot_readout, run_readout
    from .schedule import load_schedule

    schedule = load_schedule(args.file)
    result = run_readout(schedule, shots=args.shots, eta=args.eta, seed=args.seed, scheme=args.scheme,
                         levels=args.levels, progress=not args.quiet)
    data = result.to_dict()
    write_json(args.out, data, "readout result")
    if args.plot:
        plot_readout(result, args.plot)
    print(f"wrote {args.out}: SNR {data['snr']:.3f}, F_r {data['fidelity']:.5f}, assignment {data['assignment_fidelity']:.5f} ({data['shots']} shots, eta {data['eta']})")
    return 0


def _check_folder(path: str | None, what: str) -> None:
    """Fail before any work when folder `path` can be neither used nor created (its parent missing,
    a file in its place, not writable)."""
    if path is None:
        return
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DemolError(f"{what} {path}: is a file, not a folder")
    _writable_folder(p if p.is_dir() else (p.parent if str(p.parent) else Path(".")), what, path)


def _cmd_verify(args: argparse.Namespace) -> int:
    _check_output(args.out, "--out", (".json",))
    _check_folder(args.plots, "--plots")
    from .model.atomic import write_json
    from .schedule import load_schedule
    from .verification.verify import verify_schedule

    backend = _backend(args.backend)
    schedule = load_schedule(args.file)
    if args.device:
        import dataclasses

        schedule = dataclasses.replace(schedule, device=_load_device(args.device))
    if not args.quiet:
        from .verification.verify import estimate_seconds, verify_levels

        levels = verify_levels(schedule, args.levels, args.fast)
        seconds = estimate_seconds(schedule, levels, args.shots, len(args.also_eta), backend)
        if seconds is not None:
            print(f"demol: verify: expect about {max(1, round(seconds / 60))} min on this machine "
                  f"({levels[0]} x {levels[1]} levels, {args.shots} SME shots); --fast takes a quick look",
                  file=sys.stderr, flush=True)
    run = verify_schedule(schedule, levels=args.levels, shots=args.shots, eta=args.eta, seed=args.seed,
                          fast=args.fast, progress=not args.quiet, plots_dir=args.plots, backend=backend,
                          extra_etas=tuple(args.also_eta))
    write_json(args.out, run.report, "verification report")
    r = run.report
    from .verification.targets import judgement_lines

    fid = ", ".join(f"{k}: {v:.4f}" for k, v in r["reset_fidelity"].items())
    print(f"wrote {args.out}: {r['duration_ns']:.0f} ns, reset fidelity {fid}" + (f" [fast mode, {r['levels'][0]} x {r['levels'][1]} levels]" if args.fast else ""))
    print("\n".join(judgement_lines(r["judgement"])))
    if r["truncation_check"]["warning"]:
        print(f"demol: warning: {r['truncation_check']['warning']}", file=sys.stderr)
    return 0


def _add_backend_flag(p: argparse.ArgumentParser) -> None:
    from .simulation.backends import backend_names  # numpy-only: no jax while building the parser

    p.add_argument("--backend", choices=backend_names(), default=None,
                   help="simulator backend (default: $DEMOL_SIM_BACKEND, else auto = numba when installed)")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="demol", description="Compile transmon demolition measurements into AWG-ready schedules.")
    parser.add_argument("--version", action="version", version=f"demol-compiler {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("compile", help="compile demolition_measure for a device into a schedule file")
    p.add_argument("device", help="device spec file (YAML/JSON) or built-in name, e.g. 'paper'")
    p.add_argument("--qubit", required=True, help="qubit name in the spec, e.g. q0")
    p.add_argument("--out", required=True, help="output schedule, FILE.json or FILE.h5")
    p.add_argument("--disable", action="append", default=[], metavar="STAGE", help="drop a stage (repeatable)")
    p.add_argument("--replace", action="append", default=[], metavar="STAGE=PLUGIN", help="pick the plugin for a stage")
    p.add_argument("--allow-clipping", action="store_true", help="clip samples beyond full scale instead of failing")
    p.add_argument("--option", action="append", default=[], metavar="STAGE.KEY=VALUE",
                   help="a stage option over the spec's pipeline.options, e.g. qubit_reset.duration=500 (repeatable)")
    p.add_argument("--max-duration", type=_positive, default=None, metavar="NS", help="bound on the schedule length (default 1100 ns)")
    p.add_argument("--no-calibrate", action="store_true",
                   help="do not calibrate stages that have no stored calibration (default: calibrate them, about "
                        "1-2 min on 2 cores, saved to the user store); they use their uncalibrated design, marked in "
                        "the provenance")
    p.add_argument("--calibrate", action="store_true", help=argparse.SUPPRESS)  # now the default; kept for old scripts
    p.set_defaults(func=_cmd_compile)

    p = sub.add_parser("calibrate", help="calibrate the stages of a device and store the result (1-2 min on 2 cores for the paper device)")
    p.add_argument("device")
    p.add_argument("--qubit", required=True)
    p.add_argument("--store", default=None, metavar="DIR", help="calibration directory (default: the user store)")
    p.add_argument("--force", action="store_true", help="delete the records in --store DIR first")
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

    p = sub.add_parser("simulate", help="lab-frame Lindblad simulation of the played schedule")
    p.add_argument("file")
    p.add_argument("--initial", action="append", default=[], help="initial transmon state(s): g, e, f, e+0.1f (repeat or comma-separate)")
    p.add_argument("--levels", type=_levels, default=None, help="truncation N_Q,N_R (default: the spec's, 5,25 for paper)")
    p.add_argument("--t-start", type=_non_negative, default=0.0, metavar="NS")
    p.add_argument("--t-stop", type=_positive, default=None, metavar="NS", help="default: end of the schedule")
    p.add_argument("--observe-every", type=_positive, default=1.0, metavar="NS")
    p.add_argument("--error", choices=("embedded", "halving", "none"), default="embedded", help="integration-error estimate")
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
    p.set_defaults(func=_cmd_readout)

    p = sub.add_parser("verify", help="check a schedule end to end: fidelities, readout, figures (5 x 25, 600 shots: about 7 min on 2 cores; it prints its own estimate)")
    p.add_argument("file")
    p.add_argument("--device", default=None, help="simulate on this device spec instead of the one in the file")
    p.add_argument("--levels", type=_levels, default=None, help="truncation N_Q,N_R (default: the spec's)")
    p.add_argument("--shots", type=_shots(True), default=600)
    p.add_argument("--eta", type=_efficiency, default=1.0)
    p.add_argument("--also-eta", type=_efficiency, action="append", default=[], metavar="ETA",
                   help="one more SME readout at this efficiency (repeatable; each as long as the first)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fast", action="store_true", help="fewer resonator levels (12; the transmon keeps the spec's) for a quick look, labelled in the report")
    p.add_argument("--plots", default=None, metavar="DIR", help="write PNG figures and report.html here")
    p.add_argument("--quiet", action="store_true")
    _add_backend_flag(p)
    p.add_argument("--out", required=True)
    p.set_defaults(func=_cmd_verify)
    return parser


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
        from .model.atomic import remove_pending

        remove_pending()
        sys.stderr.write("\ndemol: interrupted\n")
        sys.stderr.flush()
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

    from .errors import DemolWarning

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


if __name__ == "__main__":
    sys.exit(main())
