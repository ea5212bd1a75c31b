"""Device spec: transmons, their readout resonators, drive lines and AWG limits.

Units (see `demol_compiler.conventions`): frequencies f in GHz, rates as kappa/2pi in GHz
(or lifetimes in ns), time in ns, temperature in K, drive scale in rad/ns per unit sample.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, Field, ValidationError, model_serializer, model_validator

from ..conventions import TWO_PI, thermal_occupation
from ..errors import SpecError
from .base import FrozenModel
from .instruments import CHANNEL_SEPARATOR, ChannelSpec

__all__ = [
    "ModeSpec",
    "TransmonSpec",
    "ResonatorSpec",
    "FilterSpec",
    "NOISE_KINDS",
    "MixerSpec",
    "CHANNEL_SEPARATOR",
    "ChannelSpec",
    "LineSpec",
    "QubitSpec",
    "PipelineConfig",
    "DeviceSpec",
    "load_device",
    "builtin_device_names",
    "format_validation_error",
]

_BUILTIN_DIR = Path(__file__).resolve().parent.parent / "devices"

#: How a mode's dephasing acts (docs/physics-conventions.md, "Two kinds of noise"): 'white' is
#: the paper's bare (gamma/2) D[a^dag a]; 'low_frequency' dephases in the dressed basis of the
#: drift Hamiltonian only, so it spreads phases but drives no transitions.
NOISE_KINDS = ("white", "low_frequency")


class ModeSpec(FrozenModel):
    """One bosonic mode. Give decay as `decay_rate` (kappa/2pi, GHz) or `t1` (ns, = 1/kappa),
    and dephasing as `dephasing_rate` (gamma/2pi, GHz, the coefficient of gamma/2 D[a^dag a])
    or `t2` (ns). With D[a^dag a] weighted gamma/2 the 0-1 coherence decays at gamma/4, so
    1/T2 = kappa/2 + gamma/4."""

    levels: int = Field(ge=3, le=200, description="truncation (number of Fock levels)")
    frequency: float = Field(gt=0.0, le=1000.0, description="bare frequency f (GHz)")
    decay_rate: float | None = Field(default=None, ge=0.0, description="kappa/2pi (GHz)")
    t1: float | None = Field(default=None, gt=0.0, description="1/kappa (ns)")
    dephasing_rate: float | None = Field(default=None, ge=0.0, description="gamma/2pi (GHz)")
    t2: float | None = Field(default=None, gt=0.0, description="coherence time T2 (ns)")
    noise: Literal["white", "low_frequency"] = Field(
        default="white",
        description="dephasing spectrum: white (bare D[a^dag a], the paper's) or low_frequency (dressed basis, no transitions)")

    @model_serializer(mode="wrap")
    def _without_default_noise(self, handler):
        data = handler(self)
        if data.get("noise") == "white":  # specs and hashes without the field read as before
            del data["noise"]
        return data

    @model_validator(mode="after")
    def _one_of_each(self) -> "ModeSpec":
        if (self.decay_rate is None) == (self.t1 is None):
            raise ValueError("give exactly one of decay_rate (GHz) or t1 (ns)")
        if (self.dephasing_rate is None) == (self.t2 is None):
            raise ValueError("give exactly one of dephasing_rate (GHz) or t2 (ns)")
        if self.t2 is not None and self.t2 > 2.0 / self.kappa + 1e-9 * self.t2:
            raise ValueError(
                f"t2 = {self.t2} ns exceeds 2*T1 = {2.0 / self.kappa:.6g} ns, which is unphysical"
            )
        return self

    @property
    def omega(self) -> float:
        """Bare angular frequency (rad/ns)."""
        return TWO_PI * self.frequency

    @property
    def kappa(self) -> float:
        """Energy decay rate kappa (1/ns) in kappa D[a]."""
        if self.decay_rate is not None:
            return TWO_PI * self.decay_rate
        return 1.0 / self.t1  # type: ignore[operator]

    @property
    def gamma(self) -> float:
        """Dephasing rate gamma (1/ns) in (gamma/2) D[a^dag a]."""
        if self.dephasing_rate is not None:
            return TWO_PI * self.dephasing_rate
        return max(0.0, 4.0 * (1.0 / self.t2 - 0.5 * self.kappa))  # type: ignore[operator]

    @property
    def field_damping(self) -> float:
        """Decay rate of the mode's field <a> (1/ns): kappa/2 + gamma/4, also 1/T2 of its 0-1
        coherence (each photon number's coherence with the next decays at this rate)."""
        return 0.5 * self.kappa + 0.25 * self.gamma


class TransmonSpec(ModeSpec):
    """Duffing transmon: H = w a^dag a + (delta/2) a^dag a^dag a a."""

    anharmonicity: float = Field(lt=0.0, gt=-100.0, description="delta/2pi (GHz), negative")

    @property
    def delta(self) -> float:
        """Anharmonicity delta (rad/ns)."""
        return TWO_PI * self.anharmonicity


class ResonatorSpec(ModeSpec):
    """Linear readout resonator: H = w_r a_r^dag a_r. With a Purcell filter its `decay_rate`
    (or `t1`) is its internal loss, usually 0; its linewidth then comes through the filter."""


class FilterSpec(FrozenModel):
    """A Purcell-filter mode between the resonator and the feedline: H = w_f a_f^dag a_f
    + J (a_r + a_r^dag)(a_f + a_f^dag) (no RWA), decay kappa_f D[a_f] into the line with its
    thermal partner at the bath temperature. Units: GHz (f, kappa_f/2pi, J/2pi)."""

    levels: int = Field(ge=2, le=60, description="truncation (number of Fock levels)")
    frequency: float = Field(gt=0.0, le=1000.0, description="bare filter frequency f_f (GHz)")
    decay_rate: float = Field(gt=0.0, le=10.0, description="kappa_f/2pi (GHz), its decay into the feedline")
    coupling: float = Field(gt=0.0, le=10.0, description="J/2pi (GHz), resonator-filter coupling, no RWA")

    @property
    def omega(self) -> float:
        """Bare angular frequency (rad/ns)."""
        return TWO_PI * self.frequency

    @property
    def kappa(self) -> float:
        """Decay rate kappa_f (1/ns) in kappa_f D[a_f]."""
        return TWO_PI * self.decay_rate

    @property
    def j(self) -> float:
        """Resonator-filter coupling J (rad/ns)."""
        return TWO_PI * self.coupling

    def effective_linewidth(self, resonator_frequency: float) -> float:
        """kappa_eff/2pi (GHz) the filter gives a resonator at `resonator_frequency` (GHz):
        4 J^2 kappa_f / (kappa_f^2 + 4 Delta^2), 4 J^2 / kappa_f at resonance (adiabatic
        elimination of the filter, weak coupling J << kappa_f)."""
        detuning = resonator_frequency - self.frequency
        return 4.0 * self.coupling**2 * self.decay_rate / (self.decay_rate**2 + 4.0 * detuning**2)


class MixerSpec(FrozenModel):
    """IQ-mixer imperfection model (docs/schedule-format.md, "Mixer model"). The mixer plays
    (I + dc_i) cos(w_LO t) - gain (Q + dc_q) sin(w_LO t + phase)."""

    gain: float = Field(default=1.0, gt=0.0, le=10.0, description="Q/I arm gain ratio")
    phase: float = Field(default=0.0, gt=-1.5, lt=1.5, description="Q arm phase error (rad)")
    dc_i: float = Field(default=0.0, ge=-1.0, le=1.0, description="I DC offset (sample units)")
    dc_q: float = Field(default=0.0, ge=-1.0, le=1.0, description="Q DC offset (sample units)")


class LineSpec(FrozenModel):
    """One logical drive line of a mode: its full scale, and either its own AWG limits (one IQ
    output with an LO) or `channels`, the instrument outputs its tones are split between (the
    line's own sample_rate/LO/band then only bound calibration; playback uses the channels)."""

    target: Literal["transmon", "resonator", "filter"] = Field(
        description="the mode this line drives: transmon, resonator, or the Purcell filter (a feedline through the filter)")
    sample_rate: float = Field(gt=0.0, le=1000.0, description="AWG sample rate (GSa/s)")
    lo_frequency: float | None = Field(
        default=None, ge=0.0, le=1000.0,
        description="LO frequency (GHz); leave it out and the compiler centres it on the line's tones")
    if_bandwidth: float = Field(
        gt=0.0, description="two-sided IF band (GHz): tones need |f - f_LO| <= if_bandwidth/2"
    )
    dac_bits: int | None = Field(default=None, ge=2, le=32, description="DAC resolution")
    full_scale: float = Field(gt=0.0, description="drive amplitude (rad/ns) of a unit sample")
    granularity: int = Field(default=1, ge=1, le=10_000_000, description="length multiple (samples)")
    min_length: int = Field(default=0, ge=0, description="minimum waveform length (samples)")
    mixer: MixerSpec | None = None
    precorrect_mixer: bool = Field(default=True, description="pre-distort samples for `mixer`")
    channels: dict[str, ChannelSpec] | None = Field(
        default=None, min_length=1,
        description="instrument outputs that play this line's tones, each tone on one whose band covers it")

    @model_serializer(mode="wrap")
    def _without_unset_channels(self, handler):
        data = handler(self)
        if data.get("channels", 0) is None:  # specs and files without channels read as before
            del data["channels"]
        return data

    @model_validator(mode="after")
    def _nyquist(self) -> "LineSpec":
        for name in self.channels or {}:
            if not name or CHANNEL_SEPARATOR in name:
                raise ValueError(f"channel name {name!r} must be non-empty and without {CHANNEL_SEPARATOR!r}")
        if self.if_bandwidth > self.sample_rate * (1.0 + 1e-12):
            raise ValueError(
                f"if_bandwidth {self.if_bandwidth} GHz exceeds the sample rate "
                f"{self.sample_rate} GSa/s (complex IQ Nyquist band)"
            )
        return self


class QubitSpec(FrozenModel):
    """A transmon, its readout resonator (and optionally a Purcell filter), their couplings and
    the two drive lines: one on the transmon and one readout line, on the resonator or the filter."""

    transmon: TransmonSpec
    resonator: ResonatorSpec
    coupling: float = Field(gt=0.0, le=100.0, description="g/2pi (GHz), dipole, no RWA")
    purcell_filter: FilterSpec | None = Field(
        default=None, description="a Purcell-filter mode between the resonator and its feedline")
    lines: dict[str, LineSpec]

    @model_serializer(mode="wrap")
    def _without_unset_filter(self, handler):
        data = handler(self)
        if data.get("purcell_filter", 0) is None:  # specs and hashes without a filter read as before
            del data["purcell_filter"]
        return data

    @model_validator(mode="after")
    def _lines(self) -> "QubitSpec":
        for name in self.lines:
            if CHANNEL_SEPARATOR in name:
                raise ValueError(f"line name {name!r} must not contain {CHANNEL_SEPARATOR!r} "
                                 "(it separates a line from its channel in schedule files)")
        targets = [line.target for line in self.lines.values()]
        if targets.count("transmon") != 1:
            raise ValueError(f"needs exactly one line with target 'transmon', found {targets.count('transmon')}")
        readout = targets.count("resonator") + targets.count("filter")
        if readout != 1:
            raise ValueError(f"needs exactly one readout line (target 'resonator' or 'filter'), found {readout}")
        if "filter" in targets and self.purcell_filter is None:
            raise ValueError("a line targets the filter but the qubit declares no purcell_filter")
        return self

    @property
    def g(self) -> float:
        """Coupling g (rad/ns)."""
        return TWO_PI * self.coupling

    def line_for(self, target: str) -> tuple[str, LineSpec]:
        """The (name, spec) of the line driving `target`: 'transmon', or 'readout' for the
        readout line (whether it drives the resonator or its filter)."""
        wanted = ("resonator", "filter") if target == "readout" else (target,)
        for name, line in self.lines.items():
            if line.target in wanted:
                return name, line
        raise SpecError(f"no line drives the {target}")  # unreachable after validation

    @property
    def readout_target(self) -> str:
        """The mode the readout line drives: 'resonator' or 'filter'."""
        return self.line_for("readout")[1].target


class PipelineConfig(FrozenModel):
    """Which passes run: `disable` removes stages, `replace` maps a stage name to the plugin
    that should provide it, `options` passes keyword options to a stage."""

    disable: tuple[str, ...] = Field(default=(), description="stages to leave out, e.g. [gap1]")
    replace: dict[str, str] = Field(default_factory=dict, description="stage name -> plugin that provides it")
    options: dict[str, dict[str, float | int | str | bool]] = Field(
        default_factory=dict, description="stage name -> {option: value} (see demol plugins, docs/calibration.md)")
    budget: float | None = Field(
        default=None, gt=0.0,
        description="ns the stage windows are planned into (default 1000; never above the instruction's max_duration)")

    @model_serializer(mode="wrap")
    def _without_unset_budget(self, handler):
        data = handler(self)
        if data.get("budget", 0) is None:  # specs without a budget read and hash as before
            del data["budget"]
        return data


class DeviceSpec(FrozenModel):
    """A chip: one or more qubits (each with resonator and lines) at a bath temperature."""

    name: str = Field(min_length=1, max_length=200)
    bath_temperature: float = Field(ge=0.0, le=10.0, description="bath temperature (K)")
    qubits: dict[str, QubitSpec] = Field(min_length=1)
    pipeline: PipelineConfig = Field(default_factory=PipelineConfig)

    def qubit(self, name: str) -> QubitSpec:
        """The qubit called `name`, or a SpecError listing the ones there are."""
        try:
            return self.qubits[name]
        except KeyError:
            raise SpecError(
                f"device '{self.name}' has no qubit '{name}' (it has: {', '.join(self.qubits)})"
            ) from None

    def thermal_occupations(self, qubit: str) -> tuple[float, float]:
        """n_th of (transmon, resonator) of `qubit` at the bath temperature."""
        q = self.qubit(qubit)
        return (
            thermal_occupation(q.transmon.frequency, self.bath_temperature),
            thermal_occupation(q.resonator.frequency, self.bath_temperature),
        )

    def filter_occupation(self, qubit: str) -> float:
        """n_th of the Purcell filter of `qubit` at the bath temperature (0 without a filter)."""
        f = self.qubit(qubit).purcell_filter
        return 0.0 if f is None else thermal_occupation(f.frequency, self.bath_temperature)

    def canonical_json(self, exclude: tuple[str, ...] = (), channels: bool = True) -> str:
        """Deterministic JSON of the spec (sorted keys) without the top-level fields `exclude`
        and, with channels=False, without the lines' channels: the input of `spec_hash` and
        `physics_hash`."""
        doc = self.model_dump(mode="json")
        for name in exclude:
            doc.pop(name, None)
        if not channels:
            for qubit in doc.get("qubits", {}).values():
                for line in qubit.get("lines", {}).values():
                    line.pop("channels", None)
        return json.dumps(doc, sort_keys=True, separators=(",", ":"))

    def spec_hash(self) -> str:
        """sha256 of the canonical JSON; keys provenance and the schedule file's device check."""
        return hashlib.sha256(self.canonical_json().encode()).hexdigest()

    def physics_hash(self) -> str:
        """sha256 of the spec without its `name` and `pipeline` sections and without the lines'
        channels (how tones are played, not what they are): what a stage's calibration depends
        on (the stage's own options are part of the calibration key), so renaming a device,
        changing another stage's options or playing a line through instrument channels keeps
        its calibrations."""
        return hashlib.sha256(self.canonical_json(exclude=("name", "pipeline"), channels=False).encode()).hexdigest()

    def to_yaml(self, commented: bool = False) -> str:
        """YAML text of the spec, without unset optional fields; with `commented`, every field
        carries its meaning and unit as a comment, and decay and dephasing also as T1 and T2."""
        data = self.model_dump(mode="json", exclude_none=True)
        if not commented:
            return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)
        return "\n".join(_commented_lines(self, data, 0)) + "\n"


def _scalar(value: object) -> str:
    """One value as flow-style YAML on one line (without the document-end marker)."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def _times_comment(mode: "ModeSpec", key: str) -> str:
    """T1 = 1/kappa and T2 = 1/(kappa/2 + gamma/4) of a mode, for its rate fields' comments."""
    if key in ("decay_rate", "t1"):
        return f"; T1 = {1e-3 / mode.kappa:.4g} us" if mode.kappa > 0 else "; no decay"
    rate = mode.field_damping
    return f"; T2 = {1e-3 / rate:.4g} us (0-1 coherence)" if rate > 0 else ""


def _commented_lines(obj: object, data: dict, depth: int) -> list[str]:
    pad = "  " * depth
    fields = type(obj).model_fields if isinstance(obj, BaseModel) else {}
    out = []
    for key, value in data.items():
        field = fields.get(key)
        note = field.description if field is not None and field.description else ""
        if isinstance(obj, ModeSpec) and key in ("decay_rate", "t1", "dephasing_rate", "t2"):
            note += _times_comment(obj, key)
        comment = f"  # {note}" if note else ""
        child = getattr(obj, key, None) if isinstance(obj, BaseModel) else None
        if isinstance(value, dict) and value:
            out.append(f"{pad}{key}:{comment}")
            if isinstance(child, BaseModel):
                out.extend(_commented_lines(child, value, depth + 1))
            elif isinstance(child, dict):
                for name, item in value.items():
                    member = child.get(name)
                    if isinstance(item, dict) and isinstance(member, BaseModel):
                        out.append(f"{pad}  {name}:")
                        out.extend(_commented_lines(member, item, depth + 2))
                    else:
                        out.extend(f"{pad}  {line}" for line in yaml.safe_dump({name: item}, sort_keys=False).splitlines())
            else:
                out.extend(f"{pad}  {line}" for line in yaml.safe_dump(value, sort_keys=False).splitlines())
        else:
            out.append(f"{pad}{key}: {_scalar(value)}{comment}")
    return out


def format_validation_error(err: ValidationError, source: str) -> str:
    """One line naming the first bad field of a pydantic error, e.g.
    "paper.yaml: qubits.q0.transmon.levels: Input should be >= 3 (got 2)"."""
    first = err.errors()[0]
    loc = ".".join(_loc_part(p) for p in first["loc"]) or "(top level)"
    msg = first["msg"]
    extra = ""
    if first["type"] not in ("missing", "extra_forbidden") and "input" in first:
        value = first["input"]
        if not isinstance(value, (dict, list)):
            extra = f" (got {value!r})"
    more = f" [+{len(err.errors()) - 1} more]" if len(err.errors()) > 1 else ""
    return f"{source}: {loc}: {msg}{extra}{more}"


def builtin_device_names() -> list[str]:
    """Names of the devices shipped with the package (e.g. 'paper')."""
    return sorted(p.stem for p in _BUILTIN_DIR.glob("*.yaml"))


def _parse_text(text: str, source: str, suffix: str) -> object:
    try:
        if suffix == ".json":
            return json.loads(text)
        return yaml.safe_load(text)
    except (yaml.YAMLError, json.JSONDecodeError) as exc:
        detail = str(exc).replace("\n", " ")
        raise SpecError(f"{source}: not valid {'JSON' if suffix == '.json' else 'YAML'}: {detail}") from None


def device_from_data(data: object, source: str) -> DeviceSpec:
    """Validate parsed spec data; every problem becomes a one-line SpecError."""
    if not isinstance(data, dict):
        raise SpecError(f"{source}: a device spec must be a mapping, got {type(data).__name__}")
    _reject_nonfinite(data, source, "")
    try:
        # JSON mode: strict about numbers and strings, but lists may fill tuple fields
        return DeviceSpec.model_validate_json(json.dumps(data, default=str))
    except ValidationError as err:
        raise SpecError(format_validation_error(err, source)) from None


def _loc_part(key: object) -> str:
    """A key of an error's location as printed: quoted when it is empty, padded or unprintable
    (so an error stays one line)."""
    if isinstance(key, str) and not (key and key.isprintable() and key.strip() == key):
        return repr(key)
    return str(key)


def _reject_nonfinite(node: object, source: str, path: str) -> None:
    if isinstance(node, float) and not math.isfinite(node):
        raise SpecError(f"{source}: {path.lstrip('.')}: must be a finite number (got {node!r})")
    if isinstance(node, dict):
        for key, value in node.items():
            _reject_nonfinite(value, source, f"{path}.{_loc_part(key)}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            _reject_nonfinite(value, source, f"{path}.{i}")


def read_spec_data(name_or_path: str | Path) -> tuple[object, str]:
    """(parsed YAML/JSON data, source name) of a built-in device name or a spec file."""
    text_name = str(name_or_path)
    if text_name in builtin_device_names():
        path = _BUILTIN_DIR / f"{text_name}.yaml"
    else:
        path = Path(name_or_path)
        if not path.exists():
            builtins = ", ".join(builtin_device_names())
            raise SpecError(f"device '{text_name}': no such file and no built-in device of that name (built-in: {builtins})")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"{path}: cannot read device spec: {exc}") from None
    return _parse_text(text, str(path), path.suffix.lower()), str(path)


def load_device(name_or_path: str | Path) -> DeviceSpec:
    """Load a built-in device by name ('paper') or a YAML/JSON spec file of bare parameters (a
    spec of measured values goes through `physics.fit.load_any_device`)."""
    data, source = read_spec_data(name_or_path)
    return device_from_data(data, source)
