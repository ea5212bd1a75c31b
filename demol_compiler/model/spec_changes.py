"""A device spec with one qubit's physics changed: the perturbed chips of the drift budget
(`verification.drift_parameters`) and of the robust calibration's ensemble
(`calibration.ensemble`). Units: frequencies in GHz as in the spec, factors plain."""

from __future__ import annotations

from collections.abc import Callable

from ..errors import SpecError
from .device import DeviceSpec

__all__ = ["changed_qubit", "shifted_frequency", "scaled_linewidth"]


def changed_qubit(device: DeviceSpec, qubit: str, change: Callable[[dict], None], *, why: str = "drift") -> DeviceSpec:
    """`device` with `qubit`'s spec (as JSON data) changed in place by `change` and validated
    again; a SpecError starting with `why` when the changed spec is invalid."""
    data = device.qubits[qubit].model_dump(mode="json", exclude_none=True)
    change(data)
    try:
        spec = type(device.qubits[qubit]).model_validate(data)
    except ValueError as exc:
        words = " ".join(str(exc).split())[:200]
        raise SpecError(f"{why}: the perturbed spec of {qubit} is invalid: {words}") from None
    return device.model_copy(update={"qubits": {**device.qubits, qubit: spec}})


def shifted_frequency(device: DeviceSpec, qubit: str, mode: str, key: str, delta_ghz: float, *,
                      why: str = "drift") -> DeviceSpec:
    """`mode`'s `key` ('transmon' 'frequency' or 'anharmonicity', 'resonator' 'frequency') + delta_ghz."""
    def change(d: dict) -> None:
        d[mode][key] = d[mode][key] + delta_ghz
    return changed_qubit(device, qubit, change, why=why)


def scaled_linewidth(device: DeviceSpec, qubit: str, factor: float, *, why: str = "drift") -> DeviceSpec:
    """kappa_r x factor: the resonator's own decay (its decay_rate, or its t1 divided), or with a
    Purcell filter the filter's decay into the feedline (what sets the dressed linewidth there)."""
    def change(d: dict) -> None:
        m = d["purcell_filter"] if "purcell_filter" in d else d["resonator"]
        if "decay_rate" in m:
            m["decay_rate"] = m["decay_rate"] * factor
        else:
            m["t1"] = m["t1"] / factor
    return changed_qubit(device, qubit, change, why=why)
