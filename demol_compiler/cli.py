"""`demol` command line: thin wrappers that parse, call the API and print.

User errors print one line `demol: error: ...` on stderr and exit with status 2."""

from __future__ import annotations

import argparse
import sys

from . import __version__
from .errors import DemolError

__all__ = ["main"]


def _parse_replace(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        stage, sep, plugin = item.partition("=")
        if not sep or not stage or not plugin:
            raise DemolError(f"--replace expects STAGE=PLUGIN, got {item!r}")
        out[stage] = plugin
    return out


def _cmd_compile(args: argparse.Namespace) -> int:
    from .model.device import load_device
    from .model.instruction import DemolitionMeasure
    from .pipeline.compiler import compile_schedule
    from .schedule import save_schedule

    device = load_device(args.device)
    instruction = DemolitionMeasure(qubit=args.qubit, **({"max_duration": args.max_duration} if args.max_duration else {}))
    schedule = compile_schedule(
        device,
        instruction,
        disable=tuple(args.disable),
        replace=_parse_replace(args.replace),
        allow_clipping=args.allow_clipping,
    )
    save_schedule(schedule, args.out)
    stages = " -> ".join(b.name for b in schedule.timed.blocks)
    print(f"wrote {args.out}: {schedule.duration:.1f} ns, {len(schedule.lines)} lines, stages {stages}")
    return 0


def _cmd_device(args: argparse.Namespace) -> int:
    from .model.device import builtin_device_names, load_device

    if args.name is None:
        print("\n".join(builtin_device_names()))
        return 0
    sys.stdout.write(load_device(args.name).to_yaml())
    return 0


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
    rows = [("stage", "kind", "after", "plugin", "distribution", "version", "description")]
    for reg, plugin in passes:
        rows.append((reg.name, reg.kind, reg.after or "-", plugin.name, plugin.distribution, plugin.version, reg.description))
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]) - 1)]
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1])
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from .schedule import load_schedule
    from .summary import summarise

    print(summarise(load_schedule(args.file)))
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="demol", description="Compile transmon demolition measurements into AWG-ready schedules.")
    parser.add_argument("--version", action="version", version=f"demol-compiler {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("compile", help="compile demolition_measure for a device into a schedule file")
    p.add_argument("device", help="device spec file (YAML/JSON) or built-in name, e.g. 'paper'")
    p.add_argument("--qubit", required=True, help="qubit name in the spec, e.g. q0")
    p.add_argument("--out", required=True, help="output schedule, FILE.json or FILE.h5")
    p.add_argument("--disable", action="append", default=[], metavar="STAGE", help="drop a stage (repeatable)")
    p.add_argument("--replace", action="append", default=[], metavar="STAGE=PLUGIN", help="pick the plugin for a stage")
    p.add_argument("--allow-clipping", action="store_true", help="clip samples beyond full scale instead of failing")
    p.add_argument("--max-duration", type=float, default=None, metavar="NS", help="bound on the schedule length (default 1100 ns)")
    p.set_defaults(func=_cmd_compile)

    p = sub.add_parser("device", help="print a built-in device spec as YAML (no name: list them)")
    p.add_argument("name", nargs="?", default=None)
    p.set_defaults(func=_cmd_device)

    p = sub.add_parser("plugins", help="list installed passes with their distribution and version")
    p.set_defaults(func=_cmd_plugins)

    p = sub.add_parser("show", help="summarise a schedule file")
    p.add_argument("file")
    p.set_defaults(func=_cmd_show)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `demol` command."""
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except DemolError as exc:
        print(f"demol: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("demol: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
