"""A simulator backend outside the package: each observation interval integrated by scipy's
adaptive DOP853 (rtol 1e-10) on the package's interaction-picture right-hand side, a different
integrator from the built-in fixed-step Verner 7(6). For small models only (it is slow)."""

import numpy as np
from scipy.integrate import solve_ivp

from demol_compiler.simulation.backends import SimulatorBackend
from demol_compiler.simulation.result import observables_numpy


class Dop853Backend(SimulatorBackend):
    name = "dop853"
    description = "scipy DOP853, adaptive (a test backend)"

    def __init__(self):
        self.calls = 0

    def group(self, job):
        from demol_compiler.jax64 import jnp
        from demol_compiler.simulation.rhs import make_rhs

        model = job.model
        shape = (model.n_q, model.n_r, model.n_q, model.n_r)
        rhs = make_rhs(model)
        interval = job.steps_per_obs * job.dt
        self.calls += 1

        def derivative(t, y, pq, pr):
            rho = jnp.asarray(y.view(np.complex128).reshape(shape))
            tt = np.array([t])
            oq = job.kind_q.evaluate(tt, pq, xp=np)[0]
            orr = job.kind_r.evaluate(tt, pr, xp=np)[0]
            return np.asarray(rhs(t, rho, oq, orr)).reshape(-1).view(np.float64)

        def run_group(sl):
            rhos, obs_all = [], []
            for b in range(sl.start, sl.stop):
                pq = job.params_q[b] if job.batched_q else job.params_q
                pr = job.params_r[b] if job.batched_r else job.params_r
                y = np.ascontiguousarray(job.rho0[b], dtype=np.complex128).reshape(-1).view(np.float64).copy()
                obs = []
                for k in range(job.n_obs):
                    sol = solve_ivp(derivative, (k * interval, (k + 1) * interval), y, method="DOP853", rtol=1e-10,
                                    atol=1e-12, args=(pq, pr))
                    y = sol.y[:, -1].copy()
                    obs.append(observables_numpy(model, y.view(np.complex128).reshape((1,) + shape)))
                    if (k + 1) % job.chunk == 0:
                        job.advance_bar(1)
                rhos.append(y.view(np.complex128).reshape(shape))
                obs_all.append({key: np.concatenate([o[key] for o in obs], axis=0) for key in obs[0]})
            stacked = {key: np.stack([o[key] for o in obs_all]) for key in obs_all[0]}
            return np.stack(rhos), np.zeros(sl.stop - sl.start), stacked

        return run_group


BACKEND = Dop853Backend()
