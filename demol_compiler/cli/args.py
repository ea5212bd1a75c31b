"""Argument types and checks of the `demol` command line: every user error is one line and
exit 2, found before any long work (numbers finite and in range, output paths writable)."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from ..errors import DemolError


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
                f"need at least 8 (4 per state for cross-fitted weights)"
                f"{' or 0 to skip the readout' if minimum_zero else ''}, got {value}")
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


def _levels(text: str) -> tuple[int, ...]:
    """argparse type of --levels: N_Q,N_R, or N_Q,N_R,N_F for a device with a Purcell filter."""
    try:
        levels = tuple(int(x) for x in text.split(","))
    except ValueError:
        levels = ()
    if len(levels) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected N_Q,N_R (e.g. 5,25) or N_Q,N_R,N_F, got {text!r}")
    if levels[0] < 3 or levels[1] < 2:
        raise argparse.ArgumentTypeError(f"{text}: need at least 3 transmon and 2 resonator levels")
    if len(levels) == 3 and levels[2] < 2:
        raise argparse.ArgumentTypeError(f"{text}: need at least 2 filter levels")
    return levels


def _initial(items: list[str]) -> list[str]:
    out = [x.strip() for item in items for x in item.split(",") if x.strip()]
    return out or ["g"]


def _backend(name: str | None) -> str | None:
    """The simulator backend a command asks for (--backend, else None: $DEMOL_SIM_BACKEND, else
    auto), checked before any work starts. The request itself is returned: 'auto' is resolved
    where the model is known (`simulate`), since the fused kernels do not solve every model."""
    from ..simulation.backends import resolve_backend

    try:
        resolve_backend(name)
    except ValueError as exc:
        raise DemolError(f"--backend {name}: {exc}" if name else str(exc)) from None
    return name


def _check_folder(path: str | None, what: str) -> None:
    """Fail before any work when folder `path` can be neither used nor created (its parent missing,
    a file in its place, not writable)."""
    if path is None:
        return
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DemolError(f"{what} {path}: is a file, not a folder")
    _writable_folder(p if p.is_dir() else (p.parent if str(p.parent) else Path(".")), what, path)


def drift_window_of(args: argparse.Namespace):
    """The robust calibration's window of --robust / --robust-window (None: a nominal calibration)."""
    from ..calibration.ensemble import DriftWindow

    if not (getattr(args, "robust", False) or getattr(args, "robust_window", None)):
        return None
    return DriftWindow.parse(args.robust_window)
