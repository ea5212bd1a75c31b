"""Choice of forward solver and the driver of the fused CPU kernels (`fused`).

Two implementations of the same equations, step and time grid:
  'jax'   -- `integrate` (XLA): the reference, differentiable (`evolve`), runs on GPU;
  'numba' -- `fused` (optional dependency, `pip install "demol-compiler[fast]"`): about 2.5x
             faster per state on CPU (docs/benchmarks.md), forward runs only.
'auto' picks numba when it is installed and jax runs on CPU, else jax. The environment
variable DEMOL_SIM_BACKEND (jax | numba | auto) overrides the default of `simulate`.
"""

from __future__ import annotations

import os
import threading
from functools import lru_cache

import numpy as np

from . import tableau as tb
from .operators import LindbladModel, dissipator_diagonal, jump_rates

__all__ = ["BACKENDS", "ENV_BACKEND", "numba_available", "resolve_backend", "NumbaRunner", "runner_for_this_thread"]

BACKENDS = ("auto", "jax", "numba")
ENV_BACKEND = "DEMOL_SIM_BACKEND"


@lru_cache(maxsize=1)
def numba_available() -> bool:
    """True when numba imports (the optional 'fast' extra)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def resolve_backend(requested: str | None) -> str:
    """'jax' or 'numba' for a requested backend (None: $DEMOL_SIM_BACKEND, else 'auto')."""
    source = "" if requested or not os.environ.get(ENV_BACKEND) else f" (from ${ENV_BACKEND})"
    choice = (requested or os.environ.get(ENV_BACKEND) or "auto").strip().lower()
    if choice not in BACKENDS:
        raise ValueError(f"unknown simulator backend {choice!r}{source}; choose one of {', '.join(BACKENDS)}")
    if choice == "numba" and not numba_available():
        raise ValueError('backend "numba" needs numba: pip install "demol-compiler[fast]" (or pip install numba)')
    if choice == "auto":
        import jax

        return "numba" if numba_available() and jax.default_backend() == "cpu" else "jax"
    return choice


class NumbaRunner:
    """Integrates one state at a time with the fused kernels. An instance owns its work
    buffers and must not be used by two threads at once: each thread takes its own
    (`runner_for_this_thread`)."""

    def __init__(self, model: LindbladModel, dt: float, with_error: bool):
        from . import fused

        self._fused = fused
        self.model, self.dt, self.with_error = model, float(dt), bool(with_error)
        nq, nr, d = model.n_q, model.n_r, model.dim
        self.n_st = tb.N_STAGES if with_error else tb.N_STAGES_SOLUTION
        self.a = np.ascontiguousarray(tb.A[: self.n_st, : self.n_st])
        self.b = np.ascontiguousarray(tb.B[: self.n_st])
        self.c = np.ascontiguousarray(tb.C[: self.n_st])
        self.e = np.ascontiguousarray((tb.B - tb.B_HAT)[: self.n_st])
        self.sq = np.sqrt(np.arange(1, nq, dtype=np.float64))
        self.sr = np.sqrt(np.arange(1, nr, dtype=np.float64))
        self.w_tr = np.asarray(model.transmon_transitions(), dtype=np.float64)
        self.consts = np.array([model.g, model.omega_r, model.delta, *jump_rates(model)])
        self.diag = np.ascontiguousarray(dissipator_diagonal(model).reshape(d, d))
        self.ks = np.zeros((self.n_st, d, d), np.complex128)
        self.yi = np.zeros((d, d), np.complex128)
        self.u = np.zeros((d, d), np.complex128)
        self.m = np.zeros((d, d), np.complex128)
        self.cvec = np.zeros(nq + nr - 2, np.complex128)
        self.c_dn = np.zeros((nq, d), np.complex128)
        r_level = np.arange(d) % nr
        self.w = np.where(r_level < nr - 1, np.sqrt(np.minimum(r_level, nr - 2) + 1.0), 0.0)

    def stage_times(self, n0: int, steps: int) -> np.ndarray:
        """(steps, n_st) stage times (ns): (step index + c_i) * dt, as in `integrate`."""
        return (np.arange(n0, n0 + steps, dtype=np.float64)[:, None] + self.c[None, :]) * self.dt

    def advance(self, rho: np.ndarray, n0: int, omega_q: np.ndarray, omega_r: np.ndarray) -> float:
        """Advance rho (D, D, complex128, C-contiguous) in place by omega_q.shape[0] steps
        from step index n0; returns the summed embedded error estimate (0 without)."""
        m = self.model
        err = self._fused.interval(rho, int(n0), self.dt, np.ascontiguousarray(omega_q, dtype=np.float64),
                                   np.ascontiguousarray(omega_r, dtype=np.float64), self.a, self.b, self.c,
                                   self.e, self.n_st, tb.N_STAGES_SOLUTION, self.with_error, m.n_q, m.n_r,
                                   self.sq, self.sr, self.w_tr, self.consts, self.diag, self.ks, self.yi,
                                   self.u, self.m, self.cvec, self.c_dn, self.w)
        return float(err)


_local = threading.local()


def runner_for_this_thread(model: LindbladModel, dt: float, with_error: bool) -> NumbaRunner:
    """This thread's runner for (model, dt, with_error), reused across calls: its work buffers
    (about 3.5 MB at 5 x 25) are then not re-allocated and re-faulted for every simulation."""
    runner = getattr(_local, "runner", None)
    if runner is None or runner.model is not model or runner.dt != float(dt) or runner.with_error != bool(with_error):
        runner = _local.runner = NumbaRunner(model, dt, with_error)
    return runner
