"""Stage cost functions (paper Eqs. 6-11), differentiable in the pulse coordinates x.

Each cost is a function of the solver's states after every observation interval, at the
model's truncation (a reduced truncation is a choice of the caller, and every reported number
is re-measured at 5 x 25 later). `StageCost.value_and_grad` differentiates it either with
jax through `simulation.evolve` (the reference, and the GPU path) or with the fused kernels'
discrete adjoint (`simulation.adjoint`, numba, about 3 forward runs of CPU work); both give
the same gradient to round-off."""

from __future__ import annotations

import numpy as np

from ..jax64 import jax, jnp
from .parametrize import StageParametrization

__all__ = ["StageCost", "ensemble_cost", "readout_reset_cost", "population_cost"]


class StageCost:
    """A cost f(x) (jax) with its parametrisation, model and time step (ns); for the adjoint
    path also the pieces f is made of: the initial states, the drives of x, the number of
    observation intervals and the cost of the states after them (`simulation.adjoint`)."""

    def __init__(self, fn, param: StageParametrization, model, dt: float, describe, *, rho0=None, drives_of=None,
                 n_intervals: int = 1, of_states=None):
        self.fn = fn
        self.param = param
        self.model = model
        self.dt = dt
        self.describe = describe  # x -> dict of the stage's figures of merit (floats)
        self.rho0, self.drives_of, self.n_intervals, self.of_states = rho0, drives_of, n_intervals, of_states

    def value_and_grad(self, backend: str | None = "auto"):
        """x -> (cost, gradient) as numpy: 'numba' (the adjoint; 'auto' picks it as
        `simulation.backends.resolve_backend` does, when the cost has its pieces and the adjoint
        solves the model, `simulation.adjoint.supports`) or 'jax'."""
        from ..simulation.adjoint import supports
        from ..simulation.backends import resolve_backend

        if (self.of_states is not None and resolve_backend(backend, self.model) == "numba"
                and supports(self.model)):
            from ..simulation.adjoint import AdjointGradient

            return AdjointGradient(self.model, self.rho0, self.drives_of, self.param.duration, self.dt,
                                   self.of_states, n_intervals=self.n_intervals)
        fn = jax.jit(jax.value_and_grad(self.fn))

        def jax_value_and_grad(x):
            v, g = fn(jnp.asarray(x))
            return float(v), np.asarray(g, dtype=np.float64)

        return jax_value_and_grad


def ensemble_cost(members: list[StageCost], labels: list[str]) -> StageCost:
    """The mean of `members`' costs (the same coordinates x, e.g. one stage on each chip of a
    robust calibration's ensemble, `ensemble`), differentiated with jax; its figures are the
    members' mean and each member's, under its label."""
    def fn(x):
        return sum(m.fn(x) for m in members) / len(members)

    def describe(x):
        each = [m.describe(x) for m in members]
        out = {k: float(np.mean([d[k] for d in each])) for k in each[0]}
        out["members"] = {label: d for label, d in zip(labels, each)}
        return out

    first = members[0]
    return StageCost(fn, first.param, first.model, first.dt, describe)


def _drives(param: StageParametrization, x, lines: dict[str, str]):
    return {target: param.packed(x, name, xp=jnp) for target, name in lines.items()}


def _from_states(model, states):
    """(final states (B, D, D), observables per interval (B, K, ...)) of states (B, K, D, D)."""
    from ..simulation.integrate import observables

    shape = (model.n_q, model.n_r, model.n_q, model.n_r)
    obs = jax.vmap(jax.vmap(lambda s: observables(model, jnp.reshape(s, shape))))(states)
    return states[:, -1], obs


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

    def figures(rho, obs):
        d = jnp.abs(obs["alpha"][0] - obs["alpha"][1])
        phi_read = jnp.max(1.0 - jnp.exp(-d / d0))
        fg = jnp.sqrt(jnp.maximum(jnp.real(rho[0, 0, 0]), 1e-30))
        fe = jnp.sqrt(jnp.maximum(jnp.real(rho[1, nr, nr]), 1e-30))
        return phi_read, fg, fe, jnp.max(d)

    def parts(x):
        return figures(*_evolve_batch(model, rho0, _drives(param, x, lines), param.duration, dt, n_int))

    def combine(phi_read, fg, fe, _):
        return 1.0 - phi_read * (w_g * fg + (1.0 - w_g) * fe)

    def cost(x):
        return combine(*parts(x))

    def of_states(states):
        return combine(*figures(*_from_states(model, states)))

    def describe(x):
        phi_read, fg, fe, dmax = (float(v) for v in jax.jit(parts)(jnp.asarray(x)))
        return {"cost": combine(phi_read, fg, fe, dmax), "phi_readout": phi_read,
                "resonator_reset_fidelity_g": fg, "resonator_reset_fidelity_e": fe, "max_iq_separation": dmax}

    return StageCost(cost, param, model, dt, describe, rho0=rho0, drives_of=lambda x: _drives(param, x, lines),
                     n_intervals=n_int, of_states=of_states)


def population_cost(param: StageParametrization, model, lines: dict[str, str], ensemble: np.ndarray,
                    keep_levels: tuple[int, ...], *, dt: float, labels: tuple[str, ...]) -> StageCost:
    """1 - mean over the ensemble of the transmon population in `keep_levels` at the end:
    (0, 1) is the paper's C_II (leakage removal), (0,) its C_Reset (qubit reset)."""
    rho0 = jnp.asarray(ensemble)
    nq, nr = model.n_q, model.n_r
    keep = np.zeros(nq)
    keep[list(keep_levels)] = 1.0

    def kept(rho):
        diag = jnp.real(jnp.diagonal(rho, axis1=1, axis2=2)).reshape(-1, nq, nr).sum(axis=2)
        return diag @ keep

    def populations(x):
        return kept(_evolve_batch(model, rho0, _drives(param, x, lines), param.duration, dt, 1)[0])

    def cost(x):
        return 1.0 - jnp.mean(populations(x))

    def describe(x):
        values = np.asarray(jax.jit(populations)(jnp.asarray(x)))
        out = {"cost": float(1.0 - values.mean())}
        out.update({f"kept_{label}": float(v) for label, v in zip(labels, values)})
        return out

    return StageCost(cost, param, model, dt, describe, rho0=np.asarray(ensemble), n_intervals=1,
                     drives_of=lambda x: _drives(param, x, lines),
                     of_states=lambda states: 1.0 - jnp.mean(kept(states[:, -1])))
