"""Small low-frequency models shared by the readout tests (helpers only, no tests)."""

from __future__ import annotations

import numpy as np

from demol_compiler.physics.operators import LindbladModel, bare_energies

TWO_PI = 2.0 * np.pi


def small_model(**changes) -> LindbladModel:
    base = dict(
        n_q=3, n_r=6, omega_q=TWO_PI * 1.0, delta=-TWO_PI * 0.25, omega_r=TWO_PI * 0.7, g=TWO_PI * 0.03,
        kappa_q=0.05, gamma_q=0.1, kappa_r=0.8, gamma_r=0.3, nth_q=0.05, nth_r=0.1, name="test",
    )
    base.update(changes)
    return LindbladModel(**base)


def basis_state(model, nq: int, nr: int = 0) -> np.ndarray:
    psi = np.zeros((model.n_q, model.n_r), complex)
    psi[nq, nr] = 1.0
    return psi


def to_lab(model, psi_i: np.ndarray, t: float) -> np.ndarray:
    """psi_lab = e^{-i H0 t} psi_I for (..., N_q, N_r) arrays."""
    e = bare_energies(model).reshape(model.n_q, model.n_r)
    return psi_i * np.exp(-1j * e * t)


def qutip_ops(model):
    import qutip as qt

    aq = qt.tensor(qt.destroy(model.n_q), qt.qeye(model.n_r))
    ar = qt.tensor(qt.qeye(model.n_q), qt.destroy(model.n_r))
    from demol_compiler.physics.operators import collapse_operators, lab_hamiltonian_parts

    h_drift, x_q, x_r = lab_hamiltonian_parts(model)
    dims = [[model.n_q, model.n_r], [model.n_q, model.n_r]]
    q = lambda m: qt.Qobj(m, dims=dims)  # noqa: E731
    c_ops = [q(c) for c in collapse_operators(model)]
    return aq, ar, q(h_drift), q(x_q), q(x_r), c_ops
