"""Initial-state ensembles of the stage costs (paper Sec. III), as density matrices of a
LindbladModel's truncation. Weights are populations of coherent superpositions."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ket", "superposition", "RESIDUAL_F", "LEAKAGE_GEF", "RESIDUAL_G", "stage2_ensemble", "stage3_ensemble"]

#: |f> with residual resonator photons (paper's rho_2): populations of |f,0>, |f,1>, |f,2>.
RESIDUAL_F = (0.80, 0.15, 0.05)
#: small leakage (rho_3): populations of |g,0>, |e,0>, |f,0>, beta_3 < beta_1, beta_2.
LEAKAGE_GEF = (0.45, 0.45, 0.10)
#: ground state with residual photons (rho_4): populations of |g,0>, |g,1>, |g,2>.
RESIDUAL_G = (0.90, 0.08, 0.02)


def ket(model, nq: int, nr: int) -> np.ndarray:
    psi = np.zeros(model.dim, dtype=np.complex128)
    psi[nq * model.n_r + nr] = 1.0
    return psi


def superposition(model, terms: list[tuple[int, int, float]]) -> np.ndarray:
    """Density matrix of sum_k sqrt(p_k) |nq_k, nr_k> (populations p_k, normalised)."""
    psi = sum(math.sqrt(p) * ket(model, a, b) for a, b, p in terms)
    psi = psi / np.linalg.norm(psi)
    return np.outer(psi, psi.conj())


def stage2_ensemble(model, rho_stage1: np.ndarray) -> np.ndarray:
    """(4, D, D): rho_I(T) after Stage I and the gap, |f> with residual photons, g/e/f
    superposition, g with residual photons (paper Eq. 10)."""
    return np.stack([
        rho_stage1,
        superposition(model, [(2, n, p) for n, p in enumerate(RESIDUAL_F)]),
        superposition(model, [(k, 0, p) for k, p in enumerate(LEAKAGE_GEF)]),
        superposition(model, [(0, n, p) for n, p in enumerate(RESIDUAL_G)]),
    ])


def stage3_ensemble(model, rho_before: np.ndarray) -> np.ndarray:
    """(4, D, D): the state reaching Stage III from e, |e,0>, |g,0>, g with residual photons."""
    e0, g0 = ket(model, 1, 0), ket(model, 0, 0)
    return np.stack([
        rho_before,
        np.outer(e0, e0.conj()),
        np.outer(g0, g0.conj()),
        superposition(model, [(0, n, p) for n, p in enumerate(RESIDUAL_G)]),
    ])
