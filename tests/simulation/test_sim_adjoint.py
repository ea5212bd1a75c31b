"""The fused kernels' adjoint (`simulation.adjoint`) gives the jax gradient of the same steps to
round-off and agrees with finite differences, on every dissipation channel, both drive lines,
costs of intermediate and final states, and segments that split an observation interval."""

import numpy as np
import pytest

from demol_compiler.model.device import load_device
from demol_compiler.simulation import build_model, parse_initial
from demol_compiler.simulation.backends import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed (extra 'fast')")

SIDEBAND = np.array([[0.0, 1e3, 3.0, 0.3, 900.0, 0.2, 2 * np.pi * 9.4, 0.3, 0.05]])
READOUT = np.array([[0.0, 1e3, 0.4, 0.3, 900.0, 0.2, 2 * np.pi * 6.0, 0.2, 0.0]])
T_STOP, DT, INTERVALS = 0.8, 0.01, 2  # 80 steps: intervals of 40, segments of 32 + 8


@pytest.fixture(scope="module")
def problem():
    import jax
    import jax.numpy as jnp

    from demol_compiler.simulation.integrate import observables

    model = build_model(load_device("paper"), levels=(4, 6)).replace(
        kappa_q=0.4, gamma_q=0.3, kappa_r=0.5, gamma_r=0.2, nth_q=0.15, nth_r=0.25)
    nq, nr = model.n_q, model.n_r

    def drives_of(x):  # transmon amplitude, phase, DRAG; resonator amplitude, carrier
        q = jnp.asarray(SIDEBAND).at[0, 2].set(x[0]).at[0, 7].set(x[1]).at[0, 8].set(x[2])
        r = jnp.asarray(READOUT).at[0, 2].set(x[3]).at[0, 6].set(x[4])
        return {"transmon": q, "resonator": r}

    def cost(states):  # (B, K, D, D): pointer separation at every interval, final populations
        obs = jax.vmap(jax.vmap(lambda s: observables(model, s.reshape(nq, nr, nq, nr))))(states)
        sep = jnp.abs(obs["alpha"][0] - obs["alpha"][1]) ** 2
        return jnp.sum(sep) + jnp.real(states[0, -1, 0, 0]) + 0.3 * obs["photon_number"][1, -1]

    rho0 = np.stack([parse_initial(s, model) for s in ("e", "e+0.1f")])
    x0 = np.array([3.0, 0.3, 0.05, 0.4, 2 * np.pi * 6.0])
    return model, drives_of, cost, rho0, x0


def _adjoint(problem, x):
    from demol_compiler.simulation.adjoint import value_and_grad

    model, drives_of, cost, rho0, _ = problem
    return value_and_grad(model, rho0, drives_of, x, T_STOP, DT, cost, n_intervals=INTERVALS)


def test_adjoint_equals_the_jax_gradient_of_the_same_steps(problem):
    import jax
    import jax.numpy as jnp

    from demol_compiler.simulation.adjoint import time_grid
    from demol_compiler.simulation.drives import split_drive
    from demol_compiler.simulation.integrate import make_interval

    model, drives_of, cost, rho0, x0 = problem
    steps_per, dt = time_grid(T_STOP, DT, INTERVALS)
    assert steps_per == 40

    def reference(x):
        drives = drives_of(x)
        (kq, pq), (kr, pr) = split_drive(drives["transmon"]), split_drive(drives["resonator"])
        step = make_interval(model, kq, kr, steps_per, dt, False)
        out = []
        for b in range(rho0.shape[0]):
            y, kept = jnp.asarray(rho0[b]).reshape(model.n_q, model.n_r, model.n_q, model.n_r), []
            for k in range(INTERVALS):
                y, _ = step(y, jnp.asarray(k * steps_per, dtype=jnp.int64), pq, pr)
                kept.append(y.reshape(model.dim, model.dim))
            out.append(jnp.stack(kept))
        return cost(jnp.stack(out))

    value, grad = _adjoint(problem, x0)
    ref_value, ref_grad = jax.value_and_grad(reference)(jnp.asarray(x0))
    ref_grad = np.asarray(ref_grad)
    assert value == pytest.approx(float(ref_value), rel=1e-12)
    assert np.all(np.abs(ref_grad) > 1e-4)  # every coordinate matters
    assert np.max(np.abs(grad - ref_grad)) < 1e-10 * np.max(np.abs(ref_grad))


def test_adjoint_agrees_with_finite_differences(problem):
    *_, x0 = problem
    _, grad = _adjoint(problem, x0)
    h = 1e-5
    for i in (0, 3):  # one coordinate per line
        e = np.zeros_like(x0)
        e[i] = h
        fd = (_adjoint(problem, x0 + e)[0] - _adjoint(problem, x0 - e)[0]) / (2 * h)
        assert fd == pytest.approx(grad[i], rel=1e-6)


def test_stage_cost_gradients_agree_between_backends(paper):
    """`StageCost.value_and_grad`: the adjoint ('numba') and jax give the same Stage II-like
    population cost and gradient."""
    from swap_stage import swap_population_cost

    param, cost = swap_population_cost(paper, 3.0, 0.3)
    x = param.x0()
    v_nb, g_nb = cost.value_and_grad("numba")(x)
    v_jx, g_jx = cost.value_and_grad("jax")(x)
    assert v_nb == pytest.approx(v_jx, rel=1e-12)
    assert np.max(np.abs(g_nb - g_jx)) < 1e-9 * np.max(np.abs(g_jx)) and np.max(np.abs(g_jx)) > 1e-3
