"""Stage cost functions (paper Eqs. 6-11), differentiable in the pulse coordinates x.

Each `make_*_cost` returns f(x) -> scalar for jax.value_and_grad; the states come from the
lab-frame solver (`simulation.evolve`) at the model's truncation, so a reduced truncation
is a choice of the caller (and every reported number is re-measured at 5 x 25 later)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from .parametrize import StageParametrization

__all__ = ["StageCost", "readout_reset_cost", "population_cost"]


class StageCost:
    """A cost f(x) with its parametrisation, model and time step (ns)."""

    def __init__(self, fn, param: StageParametrization, model, dt: float, describe):
        self.fn = fn
        self.param = param
        self.model = model
        self.dt = dt
        self.describe = describe  # x -> dict of the stage's figures of merit (floats)


def _drives(param: StageParametrization, x, lines: dict[str, str]):
    return {target: param.packed(x, name, xp=jnp) for target, name in lines.items()}


def _evolve_batch(model, rho0, drives, t_stop, dt, n_intervals):
    from ..simulation import evolve

    def one(r):
        return evolve(model, r, drives, t_stop, dt, n_intervals=n_intervals, lab_frame=False)

    return jax.vmap(one)(rho0)


def readout_reset_cost(param: StageParametrization, model, lines: dict[str, str], *, dt: float,
                       d0: float = 1.0, w_g: float = 0.7, observe: float = 0.5) -> StageCost:
    """C_I = 1 - Phi_readout * Phi_reset from |g,0> and |e,0> (paper Eq. 7):
    Phi_readout = max_t (1 - exp(-d(t)/d0)), Phi_reset = w_g F_g + w_e F_e with the root
    fidelity F_s = sqrt(<s,0|rho_s|s,0>) and w_e = 1 - w_g."""
    nr = model.n_r
    rho0 = np.zeros((2, model.dim, model.dim), dtype=np.complex128)
    rho0[0, 0, 0] = 1.0
    rho0[1, nr, nr] = 1.0
    n_int = max(1, int(round(param.duration / observe)))

    def parts(x):
        rho, obs = _evolve_batch(model, rho0, _drives(param, x, lines), param.duration, dt, n_int)
        d = jnp.abs(obs["alpha"][0] - obs["alpha"][1])
        phi_read = jnp.max(1.0 - jnp.exp(-d / d0))
        fg = jnp.sqrt(jnp.maximum(jnp.real(rho[0, 0, 0]), 1e-30))
        fe = jnp.sqrt(jnp.maximum(jnp.real(rho[1, nr, nr]), 1e-30))
        return phi_read, fg, fe, jnp.max(d)

    def cost(x):
        phi_read, fg, fe, _ = parts(x)
        return 1.0 - phi_read * (w_g * fg + (1.0 - w_g) * fe)

    def describe(x):
        phi_read, fg, fe, dmax = (float(v) for v in jax.jit(parts)(jnp.asarray(x)))
        return {"cost": 1.0 - phi_read * (w_g * fg + (1 - w_g) * fe), "phi_readout": phi_read,
                "resonator_reset_fidelity_g": fg, "resonator_reset_fidelity_e": fe, "max_iq_separation": dmax}

    return StageCost(cost, param, model, dt, describe)


def population_cost(param: StageParametrization, model, lines: dict[str, str], ensemble: np.ndarray,
                    keep_levels: tuple[int, ...], *, dt: float, labels: tuple[str, ...]) -> StageCost:
    """1 - mean over the ensemble of the transmon population in `keep_levels` at the end:
    (0, 1) is the paper's C_II (leakage removal), (0,) its C_Reset (qubit reset)."""
    rho0 = jnp.asarray(ensemble)
    nq, nr = model.n_q, model.n_r
    keep = np.zeros(nq)
    keep[list(keep_levels)] = 1.0

    def populations(x):
        rho, _ = _evolve_batch(model, rho0, _drives(param, x, lines), param.duration, dt, 1)
        diag = jnp.real(jnp.diagonal(rho, axis1=1, axis2=2)).reshape(-1, nq, nr).sum(axis=2)
        return diag @ keep

    def cost(x):
        return 1.0 - jnp.mean(populations(x))

    def describe(x):
        kept = np.asarray(jax.jit(populations)(jnp.asarray(x)))
        out = {"cost": float(1.0 - kept.mean())}
        out.update({f"kept_{label}": float(v) for label, v in zip(labels, kept)})
        return out

    return StageCost(cost, param, model, dt, describe)
