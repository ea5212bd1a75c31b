"""The drifts of a chip that `demol verify --robustness` probes, and the perturbed schedule each
one gives (docs/robustness.md).

A `DriftParameter` is one physical quantity of the device (or one property of a drive line)
with a signed drift `x` in its own unit (nominal x = 0), the drifts the report probes, the
largest drift the budget search goes to, and the stage whose calibration it upsets. `perturbed`
returns the schedule with that drift applied to its *physics*: the spec inside the schedule, or
the gain and phase with which a line's samples reach the chip. The samples the AWG plays are
never changed (the file is not touched; the model's copy of a line is scaled and rotated).

Drift units: frequencies in MHz (added to the spec's GHz), rates and times in % (T1, T2, kappa_r
and the coupling scaled by 1 + x/100), the bath temperature in mK (added), a line's gain in %
and its phase in degrees. Sources of the probe sizes: issue 27 (qubit frequency 10-100 kHz over
hours, ~1 MHz when a TLS switches: Burnett et al., npj QI 5, 54 (2019); Schlor et al., PRL 123,
190502 (2019); T1 by 2x over days: Carroll et al., npj QI 8, 132 (2022); line gain ~1-2 %).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import SpecError
from ..model.ir import SampledSchedule
from ..model.spec_changes import changed_qubit, scaled_linewidth, shifted_frequency

__all__ = ["DriftParameter", "drift_parameters", "perturbed", "T2_FLOOR_NOTE"]

#: Said of a T2 drift that would exceed 2 T1: the pure dephasing is then 0 (T2 = 2 T1).
T2_FLOOR_NOTE = "T2 capped at 2 T1 (no pure dephasing)"

_SIDEBANDS = "leakage_removal and qubit_reset (their sideband tone frequencies)"


@dataclass(frozen=True)
class DriftParameter:
    """One drift: `name` (report key), `label`, `unit` of the drift x, the `probes` (x values the
    sensitivity table reports), the search `limits` (most negative, most positive x) and the
    stages whose calibration compensates it (`recalibrate`). `apply(schedule, x)` gives the
    perturbed schedule."""

    name: str
    label: str
    unit: str
    probes: tuple[float, ...]
    limits: tuple[float, float]
    recalibrate: str
    apply: Callable[[SampledSchedule, float], SampledSchedule]

    def describe(self, x: float) -> str:
        """The drift x in words, e.g. '+0.1 MHz' or 'T1 x 0.5'."""
        if self.unit == "%" and self.name in ("t1", "t2"):
            return f"{self.label} x {1.0 + x / 100.0:.3g}"
        return f"{x:+.3g} {self.unit}"


def _qubit_update(schedule: SampledSchedule, change: Callable[[dict], None]) -> SampledSchedule:
    """The schedule with its qubit's spec (as JSON data) changed in place by `change`."""
    return replace(schedule, device=changed_qubit(schedule.device, schedule.timed.qubit, change))


def _shift(mode: str, key: str, mhz: float):
    def apply(schedule: SampledSchedule, x: float) -> SampledSchedule:
        return replace(schedule, device=shifted_frequency(schedule.device, schedule.timed.qubit, mode, key,
                                                          x * mhz * 1e-3))
    return apply


def _resonator_linewidth(schedule: SampledSchedule, x: float) -> SampledSchedule:
    """kappa_r x (1 + x/100) (`model.spec_changes.scaled_linewidth`: with a Purcell filter, the filter's)."""
    return replace(schedule, device=scaled_linewidth(schedule.device, schedule.timed.qubit, 1.0 + x / 100.0))


def _coupling(schedule: SampledSchedule, x: float) -> SampledSchedule:
    def change(d: dict) -> None:
        d["coupling"] = d["coupling"] * (1.0 + x / 100.0)
    return _qubit_update(schedule, change)


def _t1(schedule: SampledSchedule, x: float) -> SampledSchedule:
    """T1 x (1 + x/100) with the pure dephasing rate gamma kept."""
    q = schedule.device.qubits[schedule.timed.qubit].transmon
    kappa, gamma = q.kappa / (1.0 + x / 100.0), q.gamma

    def change(d: dict) -> None:
        t = d["transmon"]
        for key in ("decay_rate", "t1", "dephasing_rate", "t2"):
            t.pop(key, None)
        t["decay_rate"] = kappa / (2.0 * math.pi)
        t["dephasing_rate"] = gamma / (2.0 * math.pi)
    return _qubit_update(schedule, change)


def _t2(schedule: SampledSchedule, x: float) -> SampledSchedule:
    """T2 x (1 + x/100) with T1 kept; the pure dephasing gamma = 4 (1/T2 - kappa/2), at least 0."""
    q = schedule.device.qubits[schedule.timed.qubit].transmon
    t2 = (1.0 / q.field_damping) * (1.0 + x / 100.0)
    gamma = max(0.0, 4.0 * (1.0 / t2 - 0.5 * q.kappa))

    def change(d: dict) -> None:
        t = d["transmon"]
        t.pop("t2", None)
        t["dephasing_rate"] = gamma / (2.0 * math.pi)
    return _qubit_update(schedule, change)


def _temperature(schedule: SampledSchedule, x: float) -> SampledSchedule:
    kelvin = schedule.device.bath_temperature + x * 1e-3
    if kelvin < 0.0:
        raise SpecError(f"drift: bath temperature {kelvin * 1e3:.3g} mK is below 0")
    return replace(schedule, device=schedule.device.model_copy(update={"bath_temperature": kelvin}))


def _line_gain(line_name: str):
    def apply(schedule: SampledSchedule, x: float) -> SampledSchedule:
        lines = tuple(replace(ln, scale=ln.scale * (1.0 + x / 100.0)) if ln.name == line_name else ln
                      for ln in schedule.lines)
        return replace(schedule, lines=lines)
    return apply


def _line_phase(line_name: str):
    """The line's I + iQ rotated by x degrees: its carrier phase shifted by x."""
    def apply(schedule: SampledSchedule, x: float) -> SampledSchedule:
        c, s = math.cos(math.radians(x)), math.sin(math.radians(x))

        def rotated(ln):
            i, q = np.asarray(ln.i, dtype=float), np.asarray(ln.q, dtype=float)
            return replace(ln, i=c * i - s * q, q=s * i + c * q)
        return replace(schedule, lines=tuple(rotated(ln) if ln.name == line_name else ln for ln in schedule.lines))
    return apply


def drift_parameters(schedule: SampledSchedule) -> list[DriftParameter]:
    """Every drift of issue 27 for this schedule: the qubit's physics, the bath, and the gain and
    phase of each line it plays."""
    base = schedule.device.bath_temperature * 1e3
    out = [
        DriftParameter("qubit_frequency", "qubit frequency", "MHz", (-1.0, -0.1, 0.1, 1.0), (-20.0, 20.0), _SIDEBANDS,
                       _shift("transmon", "frequency", 1.0)),
        DriftParameter("anharmonicity", "anharmonicity", "MHz", (-2.0, 2.0), (-40.0, 40.0),
                       "readout_reset (its e-f shelving tone) and " + _SIDEBANDS,
                       _shift("transmon", "anharmonicity", 1.0)),
        DriftParameter("resonator_frequency", "resonator frequency", "MHz", (-0.5, 0.5), (-20.0, 20.0),
                       "readout_reset (its readout and reset tones) and " + _SIDEBANDS,
                       _shift("resonator", "frequency", 1.0)),
        DriftParameter("resonator_linewidth", "resonator linewidth kappa_r", "%", (-10.0, 10.0), (-80.0, 200.0),
                       "readout_reset (its reset tone) and qubit_reset", _resonator_linewidth),
        DriftParameter("coupling", "coupling g", "%", (-1.0, 1.0), (-30.0, 30.0),
                       "every stage (the dispersive shift and the sideband rates)", _coupling),
        DriftParameter("t1", "T1", "%", (-50.0, 50.0), (-95.0, 400.0), "none: a coherence loss no pulse removes", _t1),
        DriftParameter("t2", "T2", "%", (-50.0, 50.0), (-95.0, 400.0), "none: a coherence loss no pulse removes", _t2),
        DriftParameter("bath_temperature", "bath temperature", "mK", (30.0 - base, 80.0 - base),
                       (-base, 250.0 - base), "none: thermal excitation (cool the fridge or the line)", _temperature),
    ]
    for line in schedule.lines:
        out.append(DriftParameter(f"gain:{line.name}", f"{line.name} gain", "%", (-2.0, 2.0), (-50.0, 50.0),
                                  _line_stages(schedule, line.name, "amplitudes"), _line_gain(line.name)))
        out.append(DriftParameter(f"phase:{line.name}", f"{line.name} phase", "deg", (-1.0, 1.0), (-90.0, 90.0),
                                  _line_stages(schedule, line.name, "phases"), _line_phase(line.name)))
    return out


def _line_stages(schedule: SampledSchedule, line_name: str, what: str) -> str:
    """The stages that play tones on `line_name` (their tone `what` to recalibrate)."""
    stages = [b.name for b in schedule.timed.blocks if any(p.line == line_name for p in b.pulses)]
    return (", ".join(stages) or "no stage") + f" (their tone {what})"


def perturbed(schedule: SampledSchedule, parameter: DriftParameter, x: float) -> SampledSchedule:
    """`schedule` with drift x (in the parameter's unit) applied; x = 0 gives it back unchanged."""
    if not math.isfinite(x):
        raise SpecError(f"drift {parameter.name}: the drift must be a finite number, got {x!r}")
    lo, hi = parameter.limits
    if not lo - 1e-12 <= x <= hi + 1e-12:
        raise SpecError(f"drift {parameter.name}: {x:g} {parameter.unit} is outside [{lo:g}, {hi:g}]")
    return schedule if x == 0.0 else parameter.apply(schedule, x)
