"""SimulationResult: observables at the observation times and the final state.

Shapes (B = batch of initial states / parameter sets, T = observation times):
times (T,) ns; populations (B, T, N_q); photon_number (B, T); photon_distribution
(B, T, N_r); alpha_re / alpha_im (B, T): <a_r> in the frame rotating at the bare resonator
frequency, <a_r>_lab e^{i w_r t}; final_rho (B, D, D) lab frame; reduced_qubit_rho
(B, N_q, N_q) lab frame, = Tr_r final_rho; integration_error (B,) or None; wall_time (s).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SimulationResult", "observables_numpy"]


def _complex_json(a: np.ndarray) -> dict[str, Any]:
    return {"re": np.real(a).tolist(), "im": np.imag(a).tolist()}


@dataclass
class SimulationResult:
    """Result of `simulate` (see the module docstring for shapes and frames)."""

    times: np.ndarray
    populations: np.ndarray
    photon_number: np.ndarray
    photon_distribution: np.ndarray
    alpha_re: np.ndarray
    alpha_im: np.ndarray
    final_rho: np.ndarray
    reduced_qubit_rho: np.ndarray
    integration_error: np.ndarray | None
    wall_time: float
    dt: float
    levels: tuple[int, int]
    labels: list[str] = field(default_factory=list)
    error_method: str = "none"
    backend: str = "jax"

    def to_dict(self, include_final_rho: bool = False) -> dict[str, Any]:
        """Plain JSON-able data (lists, floats, strings); complex matrices as {'re', 'im'}.
        The full final density matrix is included only on request (it is D x D per state)."""
        out: dict[str, Any] = {
            "levels": list(self.levels),
            "labels": list(self.labels),
            "dt_ns": float(self.dt),
            "times_ns": np.asarray(self.times).tolist(),
            "populations": np.asarray(self.populations).tolist(),
            "photon_number": np.asarray(self.photon_number).tolist(),
            "photon_distribution": np.asarray(self.photon_distribution).tolist(),
            "alpha_re": np.asarray(self.alpha_re).tolist(),
            "alpha_im": np.asarray(self.alpha_im).tolist(),
            "alpha_frame": "rotating at the bare resonator frequency: <a_r>_lab * exp(i w_r t)",
            "reduced_qubit_rho": _complex_json(np.asarray(self.reduced_qubit_rho)),
            "reduced_qubit_rho_frame": "lab",
            "integration_error": None if self.integration_error is None else np.asarray(self.integration_error).tolist(),
            "integration_error_method": self.error_method,
            "wall_time_s": float(self.wall_time),
            "backend": self.backend,
        }
        if include_final_rho:
            out["final_rho"] = _complex_json(np.asarray(self.final_rho))
        return out


def observables_numpy(model, rho: np.ndarray) -> dict[str, np.ndarray]:
    """Populations, photon distribution and number, and <a_r> of a batch of states
    (B, N_q, N_r, N_q, N_r), in numpy."""
    d = np.einsum("bimim->bim", rho).real
    dist = d.sum(axis=1)
    sub = np.einsum("bimin->bmn", rho)
    sr = np.sqrt(np.arange(1, model.n_r))
    alpha = np.sum(sr * np.diagonal(sub, offset=-1, axis1=1, axis2=2), axis=-1)
    return {
        "populations": d.sum(axis=2),
        "photon_distribution": dist,
        "photon_number": dist @ np.arange(model.n_r),
        "alpha": alpha,
    }
