"""The compile context handed to every pass."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

from ..calibration.budget import DEFAULT_BUDGET, WindowPlan, plan_windows, slot_windows
from ..calibration.ensemble import DriftWindow
from ..calibration.store import CalibrationRecord, CalibrationStore, calibration_key
from ..model.device import DeviceSpec, QubitSpec
from ..model.instruction import DemolitionMeasure
from ..model.ir import CalibrationUse, CompileNotice, TimedSchedule
from ..physics.spectrum import Transitions, transitions
from .stage_options import StageOptions, read_number

__all__ = ["CompileContext"]


@dataclass
class CompileContext:
    """What a pass may read: the device, the instruction, the schedule built so far, the
    dressed transitions of the qubit and its own options. Passes return new blocks; the
    host appends them (a pass never edits the schedule in place). What the compile has to say
    goes to `notices` (and, as it happens, to `on_notice`), never straight to a terminal."""

    device: DeviceSpec
    instruction: DemolitionMeasure
    schedule: TimedSchedule
    options: dict[str, dict[str, object]] = field(default_factory=dict)
    allow_clipping: bool = False
    current_pass: str = ""
    calibrate: bool = False
    progress: bool = False  # calibrations that optimise may show a progress bar
    store: CalibrationStore = field(default_factory=CalibrationStore)
    calibration_uses: list[CalibrationUse] = field(default_factory=list)  # in the order the stages made them
    notices: list[CompileNotice] = field(default_factory=list)
    on_notice: Callable[[CompileNotice], None] | None = None  # e.g. the CLI printing each notice on stderr
    validated_options: dict[str, StageOptions] = field(default_factory=dict)  # of passes that declare a model
    active_stages: tuple[str, ...] = ()  # the planned stage passes, in order
    budget: float | None = None  # ns the stage windows are planned into (`calibration.budget`); None: the default
    drift_window: DriftWindow | None = None  # a robust calibration's window (`calibration.ensemble`); None: nominal

    @cached_property
    def window_plan(self) -> WindowPlan:
        """The windows (ns) of the protocol's slots under the duration budget: the smaller of
        `budget` (default DEFAULT_BUDGET) and the instruction's max_duration."""
        budget = min(self.budget if self.budget is not None else DEFAULT_BUDGET, self.instruction.max_duration)
        defaults, fixed = slot_windows(self.device, self.qubit_name, self.active_stages, self.options)
        return plan_windows(self.device, self.qubit_name, defaults, fixed, budget)

    def window(self, slot: str) -> float:
        """The planned window (ns) of the built-in slot `slot` (readout_reset, gap1, ...)."""
        return self.window_plan.windows[slot]

    @property
    def qubit_name(self) -> str:
        return self.instruction.qubit

    @property
    def qubit(self) -> QubitSpec:
        return self.device.qubit(self.instruction.qubit)

    @cached_property
    def transitions(self) -> Transitions:
        """Dressed transition frequencies (GHz) of the qubit at its spec truncation."""
        return transitions(self.device, self.instruction.qubit)

    def line_name(self, target: str) -> str:
        """Name of the line driving 'transmon' or 'resonator'."""
        return self.qubit.line_for(target)[0]

    def calibration_key(self, duration: float, params: dict | None = None) -> str:
        """Store key of the current pass's calibration: device, qubit, stage, its options,
        its window (ns), the design parameters `params` it was made with and a robust
        calibration's drift window."""
        options = {**self.options.get(self.current_pass, {}), **(params or {}), "window_ns": duration}
        if self.drift_window is not None:
            options["robust"] = self.drift_window.key()
        return calibration_key(self.device.qubit_physics_hash(self.qubit_name), self.qubit_name, self.current_pass,
                               options)

    @property
    def stage_options(self) -> StageOptions:
        """The current pass's options, validated into the model it declares (`PassRegistration.options`)."""
        return self.validated_options[self.current_pass]

    def notify(self, level: str, text: str) -> None:
        """Say `text` ('note' or 'warning') about the current pass: kept in `notices`, passed to `on_notice`."""
        notice = CompileNotice(level=level, stage=self.current_pass, text=text)
        self.notices.append(notice)
        if self.on_notice is not None:
            self.on_notice(notice)

    def record_calibration(self, key: str | None, source: str) -> None:
        """Note in the provenance which calibration (store key, None: none) the current pass used."""
        self.calibration_uses.append(CalibrationUse(stage=self.current_pass, key=key, source=source))

    def calibrated(self, design, duration: float, params: dict | None = None):
        """The current stage's tones: from the calibration store if a record exists; else,
        with `calibrate`, from `design()` -> (pulses, info), saved to the store; else None
        (the caller then uses its uncalibrated design)."""
        key = self.calibration_key(duration, params)
        record = self.store.load(key)
        if record is not None:
            self.record_calibration(key, "stored")
            return record.pulses
        if not self.calibrate:
            self.record_calibration(None, "uncalibrated")
            return None
        if self.progress:
            self.notify("note", f"no stored calibration for {self.current_pass} of this device: calibrating it now "
                        f"(saved to {self.store.directories[0]})")
        pulses, info = design()
        for kind in ("notice", "warning"):  # a design says plainly where it is limited
            if info.get(kind):
                self.notify("note" if kind == "notice" else "warning", f"{self.current_pass}: {info[kind]}")
        record = CalibrationRecord(key=key, device_spec_hash=self.device.qubit_physics_hash(self.qubit_name),
                                   qubit=self.qubit_name, stage=self.current_pass, duration=duration,
                                   pulses=tuple(pulses), figures=info,
                                   command=f"demol calibrate <device> --qubit {self.qubit_name}" + (
                                       "" if self.drift_window is None else
                                       f" --robust --robust-window {self.drift_window.text()}"))
        self.store.save(record)
        self.record_calibration(key, "calibrated")
        return record.pulses

    def option(self, name: str, default: float | None) -> float | None:
        """Numeric option `name` of the current pass (pipeline.options.<pass>.<name>);
        `default` when it is not set (None: tells "not set" apart from any number)."""
        value = self.options.get(self.current_pass, {}).get(name, default)
        return None if value is None else read_number(self.current_pass, name, value)
