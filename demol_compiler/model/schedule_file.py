"""Schedule files: one versioned schema, written as JSON or HDF5 (docs/schedule-format.md).

The file document (schema_version SCHEMA_VERSION) is a JSON object:

    schema_version, format = "demol-schedule", device (DeviceSpec JSON dump), timed
    (TimedSchedule JSON dump), provenance, reconstruction {rule, description}, lines [...]

Each entry of `lines` holds name, target, sample_rate (GSa/s), lo_frequency (GHz), t0 (ns),
scale (rad/ns per unit sample), n_samples, dac_bits, mixer, precorrected, and in a JSON file
the samples `i` and `q` as number lists. An HDF5 file holds the same document, without the
sample lists, as the UTF-8 string dataset `/metadata`, and the samples as float64 datasets
`/lines/<name>/i` and `/lines/<name>/q`. Both round-trip a SampledSchedule exactly.

Only numpy, json, pydantic and the model layer are imported here; h5py is imported on
first HDF5 use; jax never.
"""

from __future__ import annotations

import json
import math
import os
import uuid
from pathlib import Path
from typing import Any, Callable

import numpy as np
from pydantic import Field, ValidationError, model_validator

from ..errors import ScheduleFileError
from .atomic import atomic_write
from .base import FrozenModel
from .device import DeviceSpec, MixerSpec, format_validation_error
from .schedule import SCHEMA_VERSION, Provenance, SampledLine, SampledSchedule, TimedSchedule

__all__ = [
    "FORMAT_NAME",
    "KNOWN_SCHEMA_VERSIONS",
    "RECONSTRUCTION_RULES",
    "HDF5_SIGNATURE",
    "save_schedule",
    "load_schedule",
    "schedule_to_document",
    "schedule_from_document",
    "schedule_to_json",
    "schedule_from_json",
    "document_json_schema",
]

#: Value of the top-level `format` field.
FORMAT_NAME = "demol-schedule"
#: Schema versions this reader understands (the writer always writes SCHEMA_VERSION).
KNOWN_SCHEMA_VERSIONS = (SCHEMA_VERSION,)
#: Reconstruction rules (demol_compiler.pulses.reconstruction.RULES) and their descriptions.
RECONSTRUCTION_RULES = {
    "bandlimited": (
        "I and Q are each rebuilt by ideal band-limited (Whittaker-Shannon) interpolation of "
        "the samples, the AWG holding its first sample before the record and its last after it; "
        "then the mixer model and the LO: "
        "Omega(t) = scale*[I_eff(t) cos(2 pi f_LO t) - Q_eff(t) sin(2 pi f_LO t)] (rad/ns)"
    ),
    "zoh": (
        "zero-order hold: sample k is held over [t0 + k/sample_rate, t0 + (k+1)/sample_rate), "
        "no filter; then the mixer model and the LO: "
        "Omega(t) = scale*[I_eff(t) cos(2 pi f_LO t) - Q_eff(t) sin(2 pi f_LO t)] (rad/ns)"
    ),
}
#: The 8-byte HDF5 superblock signature.
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"

_JSON_SUFFIXES = (".json",)
_HDF5_SUFFIXES = (".h5", ".hdf5")
_LINE_META_FIELDS = (
    "name", "target", "sample_rate", "lo_frequency", "t0", "scale",
    "n_samples", "dac_bits", "mixer", "precorrected",
)
#: Line metadata mirrored as HDF5 group attributes (convenience copies, checked on load).
_HDF5_LINE_ATTRS = ("name", "target", "sample_rate", "lo_frequency", "t0", "scale", "n_samples")


# --------------------------------------------------------------------------- document model


def _finite(x: float) -> bool:
    return math.isfinite(x)


class _ReconstructionDoc(FrozenModel):
    rule: str = Field(min_length=1, description="reconstruction rule name")
    description: str = Field(description="human-readable statement of the rule")


class _LineDoc(FrozenModel):
    """Line metadata as stored (the samples are handled as arrays, not here)."""

    name: str = Field(min_length=1, max_length=200, pattern=r"^[^/\x00]+$")
    target: str = Field(min_length=1)
    sample_rate: float = Field(gt=0.0, allow_inf_nan=False, description="GSa/s")
    lo_frequency: float = Field(ge=0.0, allow_inf_nan=False, description="GHz")
    t0: float = Field(allow_inf_nan=False, description="time of sample 0 (ns)")
    scale: float = Field(gt=0.0, allow_inf_nan=False, description="rad/ns per unit sample")
    n_samples: int = Field(ge=0)
    dac_bits: int | None = Field(default=None, ge=2, le=32)
    mixer: MixerSpec | None = None
    precorrected: bool = False

    @model_validator(mode="after")
    def _name(self) -> "_LineDoc":
        if self.name in (".", ".."):
            raise ValueError(f"line name {self.name!r} is not allowed")
        return self


class _DocumentMeta(FrozenModel):
    """Everything in a schedule document except the sample arrays."""

    schema_version: str
    format: str
    device: DeviceSpec
    timed: TimedSchedule
    provenance: Provenance
    reconstruction: _ReconstructionDoc
    lines: tuple[_LineDoc, ...]


# --------------------------------------------------------------------------- helpers


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _fail(source: str, what: str) -> ScheduleFileError:
    return ScheduleFileError(_one_line(f"{source}: {what}"))


def _find_nonfinite(node: Any, path: str) -> str | None:
    """Dotted path of the first non-finite float in parsed JSON, else None."""
    if isinstance(node, float) and not math.isfinite(node):
        return path or "(top level)"
    if isinstance(node, dict):
        for key, value in node.items():
            found = _find_nonfinite(value, f"{path}.{key}" if path else str(key))
            if found:
                return found
    elif isinstance(node, list):
        for k, value in enumerate(node):
            found = _find_nonfinite(value, f"{path}.{k}" if path else str(k))
            if found:
                return found
    return None


def _check_header(data: Any, source: str) -> None:
    if not isinstance(data, dict):
        raise _fail(source, f"a schedule document must be a JSON object, got {type(data).__name__}")
    fmt = data.get("format")
    if fmt != FORMAT_NAME:
        got = "missing" if "format" not in data else repr(fmt)
        raise _fail(source, f"not a demol schedule: field 'format' is {got}, expected {FORMAT_NAME!r}")
    version = data.get("schema_version")
    if "schema_version" not in data:
        raise _fail(source, "schema_version: field required")
    if not isinstance(version, str):
        raise _fail(source, f"schema_version: must be a string (got {version!r})")
    if version not in KNOWN_SCHEMA_VERSIONS:
        raise _fail(
            source,
            f"unknown schema_version {version!r}; this reader knows {', '.join(KNOWN_SCHEMA_VERSIONS)}",
        )


def _samples_from_list(value: Any, source: str, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise _fail(source, f"{where}: must be a list of numbers (got {type(value).__name__})")
    for k, x in enumerate(value):
        if type(x) is not float and type(x) is not int:
            raise _fail(source, f"{where}.{k}: must be a number (got {x!r})")
    try:
        return np.array(value, dtype=np.float64)
    except (OverflowError, ValueError, TypeError) as exc:
        raise _fail(source, f"{where}: not representable as float64 ({exc})") from None


def _check_samples(name: str, which: str, x: np.ndarray, n_samples: int, source: str) -> None:
    where = f"line {name}: {which}"
    if not isinstance(x, np.ndarray):
        raise _fail(source, f"{where}: must be a numpy array (got {type(x).__name__})")
    if x.dtype != np.float64:
        raise _fail(source, f"{where}: samples must be float64 (got {x.dtype})")
    if x.ndim != 1:
        raise _fail(source, f"{where}: must be one-dimensional (got shape {x.shape})")
    if x.shape[0] != n_samples:
        raise _fail(source, f"{where}: has {x.shape[0]} samples but n_samples is {n_samples}")
    if x.size:
        bad = ~np.isfinite(x)
        if bad.any():
            k = int(np.argmax(bad))
            raise _fail(source, f"{where}[{k}]: sample is not finite ({x[k]!r})")
        out = np.abs(x) > 1.0
        if out.any():
            k = int(np.argmax(out))
            raise _fail(source, f"{where}[{k}]: sample {x[k]!r} is outside [-1, 1]")


def _check_consistency(schedule: SampledSchedule, source: str) -> None:
    """Cross-field checks shared by the writer and the reader."""
    device, timed = schedule.device, schedule.timed
    if schedule.reconstruction not in RECONSTRUCTION_RULES:
        raise _fail(
            source,
            f"reconstruction.rule: unknown rule {schedule.reconstruction!r} "
            f"(known: {', '.join(RECONSTRUCTION_RULES)})",
        )
    expected_hash = device.spec_hash()
    if schedule.provenance.device_spec_hash != expected_hash:
        raise _fail(
            source,
            f"provenance.device_spec_hash {schedule.provenance.device_spec_hash!r} does not match "
            f"the embedded device spec (its hash is {expected_hash!r})",
        )
    if timed.instruction.qubit != timed.qubit:
        raise _fail(
            source, f"timed.qubit {timed.qubit!r} differs from timed.instruction.qubit {timed.instruction.qubit!r}"
        )
    if timed.qubit not in device.qubits:
        raise _fail(
            source, f"timed.qubit {timed.qubit!r} is not a qubit of device {device.name!r} "
            f"(it has: {', '.join(device.qubits)})"
        )
    device_lines = device.qubits[timed.qubit].lines
    seen: set[str] = set()
    for line in schedule.lines:
        if line.name in seen:
            raise _fail(source, f"line {line.name}: appears more than once")
        seen.add(line.name)
        spec = device_lines.get(line.name)
        if spec is None:
            raise _fail(
                source, f"line {line.name}: not a line of qubit {timed.qubit!r} "
                f"(its lines: {', '.join(device_lines)})"
            )
        if spec.target != line.target:
            raise _fail(
                source, f"line {line.name}: target {line.target!r} but the device line drives {spec.target!r}"
            )
        if line.precorrected and line.mixer is None:
            raise _fail(source, f"line {line.name}: precorrected is true but no mixer is given")
    for block in timed.blocks:
        for pulse in block.pulses:
            if pulse.line not in device_lines:
                raise _fail(
                    source, f"timed block {block.name}: pulse '{pulse.label}' is on line {pulse.line!r}, "
                    f"which qubit {timed.qubit!r} does not have"
                )


# --------------------------------------------------------------------------- document <-> IR


def _line_meta(line: SampledLine) -> dict[str, Any]:
    return {
        "name": line.name,
        "target": line.target,
        "sample_rate": line.sample_rate,
        "lo_frequency": line.lo_frequency,
        "t0": line.t0,
        "scale": line.scale,
        "n_samples": line.n_samples,
        "dac_bits": line.dac_bits,
        "mixer": None if line.mixer is None else line.mixer.model_dump(mode="json"),
        "precorrected": line.precorrected,
    }


def _metadata(schedule: SampledSchedule) -> dict[str, Any]:
    """The document without sample arrays (what HDF5 stores as /metadata)."""
    rule = schedule.reconstruction
    return {
        "schema_version": schedule.schema_version,
        "format": FORMAT_NAME,
        "device": schedule.device.model_dump(mode="json"),
        "timed": schedule.timed.model_dump(mode="json"),
        "provenance": schedule.provenance.model_dump(mode="json"),
        "reconstruction": {"rule": rule, "description": RECONSTRUCTION_RULES.get(rule, "")},
        "lines": [_line_meta(line) for line in schedule.lines],
    }


def schedule_to_document(schedule: SampledSchedule) -> dict[str, Any]:
    """The JSON file's document as plain Python data (samples as float lists)."""
    doc = _metadata(schedule)
    for entry, line in zip(doc["lines"], schedule.lines):
        entry["i"] = line.i.tolist()
        entry["q"] = line.q.tolist()
    return doc


def _build(meta: Any, arrays: dict[str, tuple[np.ndarray, np.ndarray]] | None, source: str) -> SampledSchedule:
    """Validate metadata (+ arrays: line name -> (i, q)) into a checked SampledSchedule.
    With arrays None the metadata's line entries must carry `i` and `q` lists (JSON)."""
    _check_header(meta, source)
    where = _find_nonfinite(meta, "")
    if where is not None:
        raise _fail(source, f"{where}: must be a finite number")
    raw_lines = meta.get("lines")
    if arrays is None:
        if not isinstance(raw_lines, list):
            raise _fail(source, f"lines: must be a list (got {type(raw_lines).__name__})")
        meta = dict(meta)
        stripped, samples = [], []
        for k, entry in enumerate(raw_lines):
            if not isinstance(entry, dict):
                raise _fail(source, f"lines.{k}: must be an object (got {type(entry).__name__})")
            entry = dict(entry)
            pair = []
            for which in ("i", "q"):
                if which not in entry:
                    raise _fail(source, f"lines.{k}.{which}: Field required")
                pair.append(_samples_from_list(entry.pop(which), source, f"lines.{k}.{which}"))
            stripped.append(entry)
            samples.append(tuple(pair))
        meta["lines"] = stripped
    try:
        doc = _DocumentMeta.model_validate_json(json.dumps(meta))
    except ValidationError as err:
        raise ScheduleFileError(_one_line(format_validation_error(err, source))) from None
    except (ValueError, RecursionError) as exc:  # e.g. recursion limit in the validator
        raise _fail(source, f"invalid document ({exc})") from None
    if arrays is not None:
        samples = []
        for entry in doc.lines:
            if entry.name not in arrays:
                raise _fail(source, f"line {entry.name}: sample arrays missing")
            samples.append(arrays[entry.name])
    lines = []
    for entry, (i, q) in zip(doc.lines, samples):
        _check_samples(entry.name, "i", i, entry.n_samples, source)
        _check_samples(entry.name, "q", q, entry.n_samples, source)
        lines.append(SampledLine(**{k: getattr(entry, k) for k in _LINE_META_FIELDS if k != "n_samples"}, i=i, q=q))
    if doc.reconstruction.rule not in RECONSTRUCTION_RULES:
        raise _fail(
            source,
            f"reconstruction.rule: unknown rule {doc.reconstruction.rule!r} "
            f"(known: {', '.join(RECONSTRUCTION_RULES)})",
        )
    schedule = SampledSchedule(
        device=doc.device,
        timed=doc.timed,
        lines=tuple(lines),
        provenance=doc.provenance,
        reconstruction=doc.reconstruction.rule,
        schema_version=doc.schema_version,
    )
    _check_consistency(schedule, source)
    return schedule


def schedule_from_document(data: Any, source: str = "<document>") -> SampledSchedule:
    """Validate a parsed JSON document (as `schedule_to_document` makes) into a schedule."""
    return _build(data, None, source)


def _check_writable(schedule: SampledSchedule, source: str) -> None:
    """Refuse, before any file exists, a schedule the reader would reject or not
    reproduce exactly."""
    if not isinstance(schedule, SampledSchedule):
        raise _fail(source, f"expected a SampledSchedule, got {type(schedule).__name__}")
    if schedule.schema_version != SCHEMA_VERSION:
        raise _fail(
            source, f"cannot write schema_version {schedule.schema_version!r}; this writer writes {SCHEMA_VERSION!r}"
        )
    for line in schedule.lines:
        n = line.i.shape[0] if isinstance(line.i, np.ndarray) and line.i.ndim == 1 else -1
        for which in ("i", "q"):
            _check_samples(line.name, which, getattr(line, which), n, source)
    try:
        meta = _metadata(schedule)
    except Exception as exc:  # a model that cannot be dumped
        raise _fail(source, f"cannot serialise the schedule ({type(exc).__name__}: {exc})") from None
    arrays = {line.name: (line.i, line.q) for line in schedule.lines}
    rebuilt = _build(meta, arrays, source)
    if not rebuilt.equals(schedule):
        raise _fail(source, "schedule does not round-trip exactly through the file schema")


# --------------------------------------------------------------------------- JSON


def schedule_to_json(schedule: SampledSchedule) -> str:
    """JSON text of the file document: metadata indented, each sample list on one line."""
    _check_writable(schedule, "<schedule>")
    return _json_text(schedule)


def _json_text(schedule: SampledSchedule) -> str:
    doc = _metadata(schedule)
    token = uuid.uuid4().hex
    placeholders: dict[str, str] = {}
    for k, (entry, line) in enumerate(zip(doc["lines"], schedule.lines)):
        for which in ("i", "q"):
            key = f"@{token}:{k}:{which}@"
            entry[which] = key
            placeholders[json.dumps(key)] = json.dumps(getattr(line, which).tolist(), allow_nan=False)
    text = json.dumps(doc, indent=2, allow_nan=False, ensure_ascii=False)
    for key, value in placeholders.items():
        text = text.replace(key, value, 1)
    return text + "\n"


def _parse_json_text(text: str, source: str) -> Any:
    if not text.strip():
        raise _fail(source, "empty file (not a schedule)")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise _fail(source, f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except RecursionError:
        raise _fail(source, "not valid JSON: nested too deeply") from None


def schedule_from_json(text: str | bytes, source: str = "<json>") -> SampledSchedule:
    """Parse and validate JSON schedule text."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise _fail(source, f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return _build(_parse_json_text(text, source), None, source)


# --------------------------------------------------------------------------- HDF5


def _import_h5py(source: str):
    try:
        import h5py
    except ImportError:  # pragma: no cover - h5py is a dependency
        raise _fail(source, "h5py is required for HDF5 schedule files (pip install h5py)") from None
    return h5py


def _write_hdf5(schedule: SampledSchedule, path: str) -> None:
    h5py = _import_h5py(path)
    meta_text = json.dumps(_metadata(schedule), indent=2, allow_nan=False, ensure_ascii=False)
    with h5py.File(path, "w") as f:
        # Fixed-length strings only: no variable-length data, hence no global heap, which
        # keeps every string inline (and avoids HDF5's heap parser on damaged files).
        _put_attr(h5py, f.attrs, "format", FORMAT_NAME)
        _put_attr(h5py, f.attrs, "schema_version", schedule.schema_version)
        meta_bytes = meta_text.encode("utf-8")
        f.create_dataset(
            "metadata", data=np.array(meta_bytes, dtype=h5py.string_dtype("utf-8", len(meta_bytes)))
        )
        lines = f.create_group("lines")
        for line in schedule.lines:
            group = lines.create_group(line.name)
            meta = _line_meta(line)
            for key in _HDF5_LINE_ATTRS:
                value = meta[key]
                if isinstance(value, str):
                    _put_attr(h5py, group.attrs, key, value)
                else:
                    group.attrs[key] = value
            group.create_dataset("i", data=np.ascontiguousarray(line.i, dtype="<f8"))
            group.create_dataset("q", data=np.ascontiguousarray(line.q, dtype="<f8"))


def _put_attr(h5py, attrs, key: str, value: str) -> None:
    data = value.encode("utf-8")
    attrs.create(key, np.array(data, dtype=h5py.string_dtype("utf-8", max(len(data), 1))))


def _attr_text(value: Any) -> Any:
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8", "replace")
    return value.item() if isinstance(value, np.generic) else value


def _check_size(ds, limit: int, what: str, path: str) -> None:
    """Refuse a dataset whose declared size cannot fit the file (damaged header)."""
    declared = int(np.prod(ds.shape, dtype=np.int64)) * int(ds.dtype.itemsize) if ds.shape else int(ds.dtype.itemsize)
    if declared > limit or ds.id.get_storage_size() > limit:
        raise _fail(path, f"{what}: declared size {declared} bytes exceeds the file size: truncated or corrupt")


def _read_hdf5(path: str) -> SampledSchedule:
    h5py = _import_h5py(path)
    try:
        f = h5py.File(path, "r")
    except Exception as exc:
        raise _fail(path, f"cannot open as HDF5, truncated or corrupt ({type(exc).__name__}: {exc})") from None
    try:
        with f:
            try:
                meta_obj = f.get("metadata")
                if not isinstance(meta_obj, h5py.Dataset):
                    raise _fail(path, "HDF5 file has no /metadata string dataset (not a demol schedule)")
                if meta_obj.shape != () or meta_obj.dtype.kind not in ("O", "S", "U"):
                    raise _fail(path, f"/metadata must be a scalar string (got shape {meta_obj.shape}, dtype {meta_obj.dtype})")
                limit = os.path.getsize(path)
                _check_size(meta_obj, limit, "/metadata", path)
                raw = meta_obj[()]
                if isinstance(raw, np.bytes_):
                    raw = bytes(raw)
                if isinstance(raw, bytes):
                    try:
                        raw = raw.decode("utf-8")
                    except UnicodeDecodeError as exc:
                        raise _fail(path, f"/metadata is not UTF-8 ({exc.reason})") from None
                if not isinstance(raw, str):
                    raise _fail(path, f"/metadata must be a string (got {type(raw).__name__})")
                meta = _parse_json_text(raw, f"{path}:/metadata")
                _check_header(meta, path)
                for key in ("format", "schema_version"):
                    if key in f.attrs:
                        value = _attr_text(f.attrs[key])
                        if value != meta[key]:
                            raise _fail(path, f"root attribute {key} {value!r} differs from /metadata ({meta[key]!r})")
                raw_lines = meta.get("lines")
                arrays: dict[str, tuple[np.ndarray, np.ndarray]] = {}
                if isinstance(raw_lines, list):
                    group = f.get("lines")
                    for entry in raw_lines:
                        name = entry.get("name") if isinstance(entry, dict) else None
                        if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
                            continue  # the document validation names the bad field
                        arrays[name] = _read_line_arrays(h5py, group, name, entry, path, limit)
            except ScheduleFileError:
                raise
            except Exception as exc:  # anything h5py raises on a damaged file
                raise _fail(path, f"cannot read HDF5 contents, truncated or corrupt ({type(exc).__name__}: {exc})") from None
    except ScheduleFileError:
        raise
    except Exception as exc:  # closing a damaged file
        raise _fail(path, f"cannot read HDF5 contents, truncated or corrupt ({type(exc).__name__}: {exc})") from None
    return _build(meta, arrays, path)


def _read_line_arrays(h5py, group, name: str, entry: dict, path: str, limit: int) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(group, h5py.Group) or not isinstance(group.get(name), h5py.Group):
        raise _fail(path, f"line {name}: HDF5 group /lines/{name} missing")
    line_group = group[name]
    pair = []
    for which in ("i", "q"):
        ds = line_group.get(which)
        if not isinstance(ds, h5py.Dataset):
            raise _fail(path, f"line {name}: dataset /lines/{name}/{which} missing")
        if ds.dtype.kind != "f" or ds.dtype.itemsize != 8:
            raise _fail(path, f"line {name}: /lines/{name}/{which} must be float64 (got {ds.dtype})")
        if len(ds.shape) != 1:
            raise _fail(path, f"line {name}: /lines/{name}/{which} must be one-dimensional (got shape {ds.shape})")
        _check_size(ds, limit, f"line {name}: /lines/{name}/{which}", path)
        pair.append(np.ascontiguousarray(ds[()], dtype=np.float64))
    for key in _HDF5_LINE_ATTRS:
        if key in line_group.attrs and key in entry:
            value = _attr_text(line_group.attrs[key])
            if value != entry[key]:
                raise _fail(
                    path, f"line {name}: HDF5 attribute {key} {value!r} differs from /metadata ({entry[key]!r})"
                )
    return pair[0], pair[1]


# --------------------------------------------------------------------------- files


def _format_for_path(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in _JSON_SUFFIXES:
        return "json"
    if suffix in _HDF5_SUFFIXES:
        return "hdf5"
    raise _fail(
        str(path), f"unknown schedule file extension {path.suffix or '(none)'!r}; use .json, .h5 or .hdf5"
    )


def _atomic_write(path: Path, write: Callable[[str], None]) -> None:
    """Atomic write (see `model.atomic`); errors are ScheduleFileErrors naming the path."""
    atomic_write(path, write, error=ScheduleFileError, what="schedule")


def save_schedule(schedule: SampledSchedule, path: str | os.PathLike[str]) -> Path:
    """Write `schedule` atomically as JSON (.json) or HDF5 (.h5, .hdf5); returns the path.
    A schedule that cannot be written exactly raises ScheduleFileError before any file
    is created."""
    target = Path(path)
    kind = _format_for_path(target)
    _check_writable(schedule, str(target))
    if kind == "json":
        text = _json_text(schedule)

        def write(tmp: str) -> None:
            with open(tmp, "w", encoding="utf-8") as handle:
                handle.write(text)

        _atomic_write(target, write)
    else:
        _import_h5py(str(target))
        _atomic_write(target, lambda tmp: _write_hdf5(schedule, tmp))
    return target


def _detect(path: Path, head: bytes) -> str:
    if head.startswith(HDF5_SIGNATURE):
        return "hdf5"
    if head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"{"):
        return "json"
    # HDF5 allows a user block of 512, 1024, 2048, ... bytes before the superblock.
    try:
        size = path.stat().st_size
        with open(path, "rb") as handle:
            offset = 512
            while offset + 8 <= size:
                handle.seek(offset)
                if handle.read(8) == HDF5_SIGNATURE:
                    return "hdf5"
                offset *= 2
    except OSError:
        pass
    suffix = path.suffix.lower()
    if suffix in _HDF5_SUFFIXES:
        return "bad-hdf5"
    return "json"  # let the JSON parser say what is wrong


def load_schedule(path: str | os.PathLike[str]) -> SampledSchedule:
    """Read a JSON or HDF5 schedule file (the format is detected from its content)."""
    target = Path(path)
    source = str(target)
    if not target.exists():
        raise _fail(source, "no such file")
    if target.is_dir():
        raise _fail(source, "is a directory, not a schedule file")
    try:
        with open(target, "rb") as handle:
            head = handle.read(64)
    except OSError as exc:
        raise _fail(source, f"cannot read: {exc.strerror or exc}") from None
    if not head:
        raise _fail(source, "empty file (not a schedule)")
    kind = _detect(target, head)
    if kind == "hdf5":
        return _read_hdf5(source)
    if kind == "bad-hdf5":
        raise _fail(source, "not an HDF5 file (no HDF5 signature): truncated or corrupt")
    try:
        data = target.read_bytes()
    except OSError as exc:
        raise _fail(source, f"cannot read: {exc.strerror or exc}") from None
    return schedule_from_json(data, source)


# --------------------------------------------------------------------------- JSON Schema


def _number_list() -> dict[str, Any]:
    return {"type": "array", "items": {"type": "number", "minimum": -1.0, "maximum": 1.0}}


def document_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of the JSON file (docs/schedule.schema.json)."""
    schema = _DocumentMeta.model_json_schema(mode="validation", ref_template="#/$defs/{model}")
    defs = schema.setdefault("$defs", {})
    line = defs.pop("_LineDoc")
    line["title"] = "Line"
    line["description"] = (
        "One AWG line: sample k of i and q plays at t0 + k/sample_rate (ns); "
        "Omega(t) = scale*[I cos(2 pi lo_frequency t) - Q sin(2 pi lo_frequency t)]."
    )
    line["properties"]["i"] = {**_number_list(), "description": "in-phase samples, float64, length n_samples"}
    line["properties"]["q"] = {**_number_list(), "description": "quadrature samples, float64, length n_samples"}
    line["required"] = sorted(set(line.get("required", [])) | {"i", "q"})
    defs["Line"] = line
    recon = defs.pop("_ReconstructionDoc")
    recon["title"] = "Reconstruction"
    recon["properties"]["rule"] = {"enum": list(RECONSTRUCTION_RULES), "description": "reconstruction rule name"}
    defs["Reconstruction"] = recon
    text = json.dumps(schema).replace('"#/$defs/_LineDoc"', '"#/$defs/Line"').replace(
        '"#/$defs/_ReconstructionDoc"', '"#/$defs/Reconstruction"'
    )
    schema = json.loads(text)
    props = schema["properties"]
    props["schema_version"] = {"const": SCHEMA_VERSION, "description": "schema version of this file"}
    props["format"] = {"const": FORMAT_NAME}
    props["device"]["description"] = "the full device spec the schedule was compiled for"
    props["timed"]["description"] = "the pulse-level description: stage blocks and their pulse events"
    props["lines"]["description"] = "sampled AWG lines, in schedule order"
    ordered = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"https://demol-compiler.invalid/schedule-{SCHEMA_VERSION}.schema.json",
        "title": "demol-compiler schedule file",
        "description": (
            f"A sampled, AWG-ready schedule (schema_version {SCHEMA_VERSION}); "
            "see docs/schedule-format.md."
        ),
    }
    ordered.update({k: v for k, v in schema.items() if k not in ("title", "description")})
    return ordered
