"""The `demol` subcommands: thin wrappers that parse, call the API and print."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..errors import DemolError
from .args import _backend, _check_folder, _check_output, _initial, _parse_options, _parse_replace, drift_window_of


def _print_notice(notice) -> None:
    """A compile notice (`model.ir.CompileNotice`) on stderr, as it happens."""
    print(notice, file=sys.stderr, flush=True)


def _notice_uncalibrated(schedule, device: str, qubit: str) -> None:
    """One line on stderr when a stage found no stored calibration for this device's physics
    and fell back to its uncalibrated design (source 'uncalibrated' in the provenance)."""
    uses = [u for u in schedule.provenance.calibrations if u.source == "uncalibrated"]
    if uses:
        missing = ", ".join(f"{u.qubit}.{u.stage}" if u.qubit else u.stage for u in uses)
        flag = "--qubits" if "," in qubit else "--qubit"
        print(f"demol: note: no stored calibration for {missing} of this device (its physics or stage "
              "options match no stored record): --no-calibrate uses the uncalibrated design, marked in the "
              f"provenance; `demol calibrate {device} {flag} {qubit}` (about 1-2 min a qubit) or compile without "
              "--no-calibrate makes one",
              file=sys.stderr)


def _cmd_compile(args: argparse.Namespace) -> int:
    from ..model.formats import registered_formats

    _check_output(args.out, "--out", tuple(s for fmt in registered_formats() for s in fmt.suffixes))
    from ..model.instruction import DemolitionMeasure
    from ..pipeline.compiler import compile_schedule
    from ..schedule import save_schedule

    device = _load_device(args.device)
    bound = {"max_duration": args.max_duration} if args.max_duration else {}
    if args.qubits is not None:
        instruction = DemolitionMeasure(qubits=_qubit_list(args.qubits, device), **bound)
    else:
        instruction = DemolitionMeasure(qubit=args.qubit, **bound)
    # one compile: the spec and the options are checked before any stage runs, so their errors show
    # before minutes of calibration; a stage without a stored record is calibrated (unless --no-calibrate)
    schedule = compile_schedule(device, instruction, disable=tuple(args.disable), replace=_parse_replace(args.replace),
                                allow_clipping=args.allow_clipping, options=_parse_options(args.option),
                                budget=args.budget, calibrate=not args.no_calibrate, progress=True,
                                on_notice=_print_notice, drift_window=drift_window_of(args))
    save_schedule(schedule, args.out)
    if hasattr(schedule, "members"):  # a chip schedule
        _notice_uncalibrated(schedule, args.device, ",".join(schedule.qubits))
        feeds = ", ".join(f"{line.name} (crest factor {schedule.crest_factor(line.name):.2f})"
                          for line in schedule.feedline_lines())
        print(f"wrote {args.out}: {schedule.duration:.1f} ns, {len(schedule.qubits)} qubit"
              f"{'s' if len(schedule.qubits) > 1 else ''} "
              f"({', '.join(schedule.qubits)}), {len(schedule.lines)} lines"
              + (f", feedlines {feeds}" if feeds else "") + f", {len(schedule.collisions)} collision warning(s)")
        return 0
    _notice_uncalibrated(schedule, args.device, args.qubit)
    stages = " -> ".join(b.name for b in schedule.timed.blocks)
    print(f"wrote {args.out}: {schedule.duration:.1f} ns, {len(schedule.lines)} lines, stages {stages}")
    return 0


def _qubit_list(text: str, device) -> tuple[str, ...]:
    """The qubits of a --qubits value: 'all' (the device's, in spec order) or comma-separated
    names, each checked against the device (a DemolError naming the unknown ones)."""
    if text.strip() == "all":
        return tuple(device.qubits)
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in device.qubits]
    if not names or unknown:
        raise DemolError(f"--qubits {text!r}: {'no qubit named' if not names else 'unknown ' + ', '.join(unknown)}; "
                         f"device '{device.name}' has {', '.join(device.qubits)}")
    if len(set(names)) != len(names):
        raise DemolError(f"--qubits {text!r} names a qubit twice")
    return names


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from ..calibration.store import CalibrationStore
    from ..model.instruction import DemolitionMeasure
    from ..pipeline.compiler import compile_schedule
    from .fanout_commands import calibrate_many, select_qubits

    if (args.qubit is None) == (args.qubits is None):
        raise DemolError("demol calibrate needs --qubit Q, or --qubits Q0,Q1|all (one task per qubit), not both")
    device = _load_device(args.device)
    qubits = None if args.qubits is None else select_qubits(args.qubits, device.qubits, f"device '{device.name}'")
    store_dir = Path(args.store) if args.store else None
    # a fresh calibration: read nothing but the target directory, write there
    store = CalibrationStore([store_dir]) if store_dir else CalibrationStore()
    if args.force and store_dir is None:
        raise DemolError("--force needs --store DIR (it recalibrates into that directory)")
    if args.force:
        for old in store_dir.glob("*.json"):
            old.unlink()
    if qubits is not None:  # one task per qubit, on Dask (docs/distributed.md)
        return calibrate_many(args, device, qubits, store)
    default_bound = DemolitionMeasure.model_fields["max_duration"].default
    instruction = DemolitionMeasure(qubit=args.qubit, max_duration=max(default_bound, args.budget or 0.0))
    schedule = compile_schedule(device, instruction, calibrate=True, store=store, progress=True,
                                budget=args.budget, on_notice=_print_notice, drift_window=drift_window_of(args))
    print(f"calibrated {args.device} {args.qubit}: {schedule.provenance.calibration or 'nothing to calibrate'} "
          f"in {store.directories[0]}")
    if args.check:
        _check_calibrated_stages(schedule)
    return 0


def _check_calibrated_stages(schedule) -> None:
    """Each stage alone at the spec's truncation and with one more transmon level; a warning line
    when a figure moves by more than the verify threshold."""
    from ..verification.stage_checks import stage_truncation_check
    from .fanout_commands import print_stage_check

    q = schedule.device.qubit(schedule.timed.qubit)
    print(f"demol: checking the stages at {q.transmon.levels} x {q.resonator.levels} and {q.transmon.levels + 1} x "
          f"{q.resonator.levels} levels (--no-check skips this; about 5 min at 5 x 25 on 2 cores)",
          file=sys.stderr, flush=True)
    print_stage_check(stage_truncation_check(schedule, progress=True))


def _load_device(name: str):
    """A built-in device or a spec file; a spec of measured values is fitted (one note line)."""
    from ..physics.fit import load_any_device

    device, fit = load_any_device(name)
    if fit is not None:
        print(f"demol: note: {name}: bare parameters fitted to the measured values (residuals <= "
              f"{fit.max_residual:.1e} GHz; "
              f"see demol device fit {name})", file=sys.stderr)
    return device


def _cmd_device(args: argparse.Namespace) -> int:
    from ..model.device import builtin_device_names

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
    from ..model.atomic import atomic_write
    from ..model.device import read_spec_data
    from ..physics.fit import fit_device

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
    from ..physics.spectrum import transitions

    lines = [f"# device '{device.name}': units GHz, ns, K, rad/ns (full_scale). Bare parameters; the spectrum",
             "# of this model, for comparison with measured values:"]
    for name in device.qubits:
        tr = transitions(device, name)
        lines.append(f"#   {name}: f_ge {tr.ge:.6f}, f_ef {tr.ef:.6f}, resonator with the qubit in g / e "
                     f"{tr.resonator_g:.6f} / {tr.resonator_e:.6f} GHz, "
                     f"chi/2pi = (f_r|e - f_r|g)/2 {1e3 * tr.chi:.4f} MHz")
        lines.extend(_decay_lines(device, name))
    return "\n".join(lines) + "\n"


def _decay_lines(device, name: str) -> list[str]:
    """The resonator's dressed linewidth and the transmon's T1 of the model (physics.linewidths)."""
    from ..physics.linewidths import decay_rates

    rates = decay_rates(device, name)
    width = f"{1e3 * rates.linewidth_ghz('g'):.4f} / {1e3 * rates.linewidth_ghz('e'):.4f} MHz"
    filt = device.qubit(name).purcell_filter
    if filt is None:
        return [f"#   {name}: resonator linewidth kappa/2pi (dressed, g / e) {width}; T1 of the dressed |e> "
                f"{1e-3 * rates.t1:.4g} us (intrinsic, Purcell and dephasing-driven decay)"]
    weak = 1e3 * filt.effective_linewidth(filt.frequency)
    return [f"#   {name}: Purcell filter {filt.frequency:.6f} GHz, kappa_f/2pi {1e3 * filt.decay_rate:.4g} MHz, "
            f"J/2pi {1e3 * filt.coupling:.4g} MHz: resonator linewidth kappa_eff/2pi 4J^2/kappa_f {weak:.4f} MHz "
            f"(weak coupling, at resonance), dressed (g / e) {width}",
            f"#   {name}: T1 of the dressed |e> {1e-3 * rates.t1:.4g} us with the filter, "
            f"{1e-3 * rates.t1_without_filter:.4g} us with the same linewidth straight into the line (no filter)"]


def _cmd_plugins(args: argparse.Namespace) -> int:
    from ..pipeline.manager import plan_pipeline
    from ..pipeline.plugin_loader import discover_plugins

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
    from ..model.schedule_file import file_schema_version
    from ..schedule import load_schedule
    from ..summary import summarise

    # a one-qubit or a chip schedule (summarise tells them apart); a file read as a newer schema names its own
    print(summarise(load_schedule(args.file), file_version=file_schema_version(args.file)))
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    _check_output(args.out, "--out", (".json",))
    from ..model.atomic import write_json
    from ..schedule import load_schedule
    from ..verification.schedule_run import simulate_schedule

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
    data.update({"schedule": str(args.file), "t_start_ns": args.t_start,
                 "model": "lab frame, no RWA, drives from the sampled I/Q"})
    write_json(args.out, data, "simulation result")
    pg = ", ".join(f"{lab}: P_g={result.populations[k, -1, 0]:.5f}" for k, lab in enumerate(result.labels))
    err = ("" if result.integration_error is None
           else f", integration error <= {float(np.max(result.integration_error)):.2e}")
    dims = "x".join(str(n) for n in result.levels)
    print(f"wrote {args.out}: {result.times[-1]:.1f} ns at {dims} in {result.wall_time:.1f} s "
          f"[{result.backend}] ({pg}{err})")
    return 0


def _cmd_readout(args: argparse.Namespace) -> int:
    _check_output(args.out, "--out", (".json",))
    _check_output(args.plot, "--plot", (".png", ".pdf", ".svg"))
    from ..model.atomic import write_json
    from ..readout import plot_readout, run_readout
    from ..schedule import load_schedule

    schedule = load_schedule(args.file)
    from .fanout_commands import check_one_qubit_flags, is_chip, readout_chip_file

    if is_chip(schedule):  # one task per qubit, on Dask (docs/distributed.md)
        return readout_chip_file(args, schedule)
    check_one_qubit_flags(args, schedule)
    result = run_readout(schedule, shots=args.shots, eta=args.eta, seed=args.seed, scheme=args.scheme,
                         levels=args.levels, progress=not args.quiet)
    write_json(args.out, result.to_dict(), "readout result")
    if args.plot:
        plot_readout(result, args.plot)
    from ..verification.targets import budget_line
    from ..verification.verify_report import ReadoutFigures

    figures = ReadoutFigures.from_result(result)
    print(f"wrote {args.out}: {_readout_figures(figures)} ({figures.shots} shots, eta {figures.eta})")
    if figures.error_budget:
        print(budget_line(figures.error_budget))
    return 0


def _readout_figures(figures) -> str:
    """'SNR 2.41 ± 0.13, F_r 91.2 ± 1.8 %, F_a 79.3 ± 2.5 % (P(e|g) 6.7 ± 2.3 %, P(g|e) 14.0 ± 2.6 %)': each
    figure of a `verification.verify_report.ReadoutFigures` with its bootstrap standard error, rounded to it."""
    from ..verification.targets import format_with_error

    err = figures.std_error or {}

    def f(key, unit=""):
        return format_with_error(getattr(figures, key), err.get(key), unit)

    return (f"SNR {f('snr')}, F_r {f('fidelity', '%')}, F_a {f('assignment_fidelity', '%')} "
            f"(P(e|g) {f('p_e_given_g', '%')}, P(g|e) {f('p_g_given_e', '%')})")


def _cmd_verify(args: argparse.Namespace) -> int:
    _check_output(args.out, "--out", (".json",))
    _check_folder(args.plots, "--plots")
    from ..model.atomic import write_json
    from ..schedule import load_schedule
    from ..verification.verify import verify_schedule

    backend = _backend(args.backend)
    schedule = load_schedule(args.file)
    if args.device:
        import dataclasses

        schedule = dataclasses.replace(schedule, device=_load_device(args.device))
    from .fanout_commands import check_one_qubit_flags, is_chip, verify_chip_file

    if is_chip(schedule):  # each qubit with its neighbours and alone, one task per qubit (docs/distributed.md)
        if args.robustness:
            raise DemolError("--robustness runs on a one-qubit schedule; verify a member's view for its budget")
        return verify_chip_file(args, schedule)
    check_one_qubit_flags(args, schedule)
    if not args.quiet:
        from ..verification.truncation import verify_levels
        from ..verification.wall_time_estimate import estimate_seconds

        levels = verify_levels(schedule, args.levels, args.fast)
        seconds = estimate_seconds(schedule, levels, args.shots, len(args.also_eta), backend)
        if seconds is not None:
            print(f"demol: verify: expect about {max(1, round(seconds / 60))} min on this machine "
                  f"({levels[0]} x {levels[1]} levels, {args.shots} SME shots); --fast takes a quick look",
                  file=sys.stderr, flush=True)
    run = verify_schedule(schedule, levels=args.levels, shots=args.shots, eta=args.eta, seed=args.seed,
                          fast=args.fast, progress=not args.quiet, plots_dir=args.plots, backend=backend,
                          extra_etas=tuple(args.also_eta))
    report = run.report
    if args.robustness:
        from .robustness_output import run_robustness

        run_robustness(args, schedule, report)
    write_json(args.out, report.to_dict(), "verification report")
    from ..verification.targets import budget_line, judgement_lines

    fid = ", ".join(f"{k}: {v:.4f}" for k, v in report.reset_fidelity.items())
    fast = f" [fast mode, {report.levels[0]} x {report.levels[1]} levels]" if args.fast else ""
    print(f"wrote {args.out}: {report.duration_ns:.0f} ns, reset fidelity {fid}{fast}")
    print("\n".join(judgement_lines(report.judgement)))
    if report.readout is not None:
        print(f"readout: {_readout_figures(report.readout)}")
        if report.readout.error_budget:
            print(f"readout: {budget_line(report.readout.error_budget)}")
    if report.robustness is not None:
        from .robustness_output import print_robustness

        print_robustness(report)
    if report.truncation_check.warning:
        print(f"demol: warning: {report.truncation_check.warning}", file=sys.stderr)
    return 0
