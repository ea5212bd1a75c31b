"""Robust calibration (`demol calibrate --robust`, docs/calibration.md "Robust calibration"): the
drift window a user gives, the ensemble of perturbed chips it stands for, and the ensemble-mean
cost a stage's design minimises, as the paper's ensembles of initial states do (its Eq. 8).

A `DriftWindow` holds half-widths: the qubit frequency, the anharmonicity and the resonator
frequency in MHz, the resonator linewidth kappa_r and every drive line's amplitude in %. Its
ensemble (`members`) is a star: the nominal chip, and each drift at -w and +w alone (one line's
amplitude at a time). A star sees each drift's curvature, which is what a calibrated optimum
loses to first, at 2k + 1 members rather than 3^k. Members carry their drifted device spec
(`Member.device`) and the gain of each line (`Member.gain`); the designs turn them into their
own terms (the sideband chain's detunings and couplings, `design`; the SNR estimate's physics,
`readout_control`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import SpecError
from ..model.device import DeviceSpec
from ..model.spec_changes import scaled_linewidth, shifted_frequency

__all__ = ["AXES", "DEFAULT_WINDOW", "DriftWindow", "Member"]

#: The drifts a window may hold: name -> (unit, words).
AXES = {
    "qubit_frequency": ("MHz", "qubit frequency"),
    "anharmonicity": ("MHz", "anharmonicity"),
    "resonator_frequency": ("MHz", "resonator frequency"),
    "resonator_linewidth": ("%", "kappa_r"),
    "amplitude": ("%", "each line's amplitude"),
}
#: Issue 27's default window: a slow qubit-frequency drift and the drive lines' gain drift.
DEFAULT_WINDOW = {"qubit_frequency": 0.1, "amplitude": 2.0}
_MODE_KEY = {"qubit_frequency": ("transmon", "frequency"), "anharmonicity": ("transmon", "anharmonicity"),
             "resonator_frequency": ("resonator", "frequency")}


@dataclass(frozen=True)
class Member:
    """One chip of the ensemble: `drifts` ((axis, x) in the axis' unit, the physics) and `gains`
    ((line, fractional gain change), the lines' amplitudes); nominal when both are empty."""

    drifts: tuple[tuple[str, float], ...] = ()
    gains: tuple[tuple[str, float], ...] = ()

    @property
    def label(self) -> str:
        parts = [f"{AXES[a][1]} {x:+g} {AXES[a][0]}" for a, x in self.drifts]
        parts += [f"{line} amplitude {100 * x:+g} %" for line, x in self.gains]
        return ", ".join(parts) or "nominal"

    def gain(self, line: str) -> float:
        """The factor on `line`'s amplitude (1 + the drift)."""
        return 1.0 + dict(self.gains).get(line, 0.0)

    def device(self, device: DeviceSpec, qubit: str) -> DeviceSpec:
        """`device` with this member's physics drifts applied to `qubit`."""
        for axis, x in self.drifts:
            if axis in _MODE_KEY:
                device = shifted_frequency(device, qubit, *_MODE_KEY[axis], x * 1e-3, why="robust window")
            elif axis == "resonator_linewidth":
                device = scaled_linewidth(device, qubit, 1.0 + x / 100.0, why="robust window")
        return device


@dataclass(frozen=True)
class DriftWindow:
    """Half-widths of the drifts a robust calibration is made for ((axis, w) sorted, w > 0;
    units in AXES)."""

    half_widths: tuple[tuple[str, float], ...]

    def __post_init__(self):
        for axis, w in self.half_widths:
            if axis not in AXES:
                raise SpecError(f"robust window: no drift '{axis}' (there are: {', '.join(AXES)})")
            if not (math.isfinite(w) and w > 0.0):
                raise SpecError(f"robust window: {axis} must be a positive number, got {w!r}")
        if not self.half_widths:
            raise SpecError("robust window: give at least one drift, e.g. qubit_frequency=0.1,amplitude=2")
        if self.half_widths != tuple(sorted(self.half_widths)):
            object.__setattr__(self, "half_widths", tuple(sorted(self.half_widths)))

    @classmethod
    def of(cls, widths: dict[str, float]) -> DriftWindow:
        return cls(tuple((k, float(v)) for k, v in widths.items() if v != 0.0))

    @classmethod
    def default(cls) -> DriftWindow:
        return cls.of(DEFAULT_WINDOW)

    @classmethod
    def parse(cls, text: str | None) -> DriftWindow:
        """'qubit_frequency=0.1,amplitude=2' (units in AXES); None or '': the default window."""
        if not text:
            return cls.default()
        widths = {}
        for item in text.split(","):
            name, sep, value = item.partition("=")
            if name.strip() in widths:
                raise SpecError(f"robust window: {name.strip()} is given twice")
            try:
                widths[name.strip()] = float(value) if sep else math.nan
            except ValueError:
                widths[name.strip()] = math.nan
        return cls(tuple(widths.items()))

    def key(self) -> dict[str, float]:
        """The window as the calibration key and record keep it."""
        return dict(self.half_widths)

    def text(self) -> str:
        """The window as `parse` reads it."""
        return ",".join(f"{a}={w:g}" for a, w in self.half_widths)

    def describe(self) -> str:
        return ", ".join(f"{AXES[a][1]} +-{w:g} {AXES[a][0]}" for a, w in self.half_widths)

    def members(self, lines: tuple[str, ...]) -> tuple[Member, ...]:
        """The star ensemble (module doc): nominal first, then -w and +w of each drift; the
        amplitude drift on each of `lines` in turn."""
        out = [Member()]
        for axis, w in self.half_widths:
            for sign in (-1.0, 1.0):
                if axis == "amplitude":
                    out.extend(Member(gains=((line, sign * w / 100.0),)) for line in lines)
                else:
                    out.append(Member(drifts=((axis, sign * w),)))
        return tuple(out)
