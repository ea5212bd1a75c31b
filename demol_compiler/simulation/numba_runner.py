"""The driver of the fused CPU kernels (`fused`, numba): thread teams, the process's core
budget, and `NumbaRunner`, which advances one state by blocks of fixed steps. Used by the
'numba' simulator backend (`backends`), the adjoint gradient and `demol verify`'s estimate.
Importing this module does not import numba (the kernels load on first use)."""

from __future__ import annotations

import os
import threading

import numpy as np

from . import tableau as tb
from ..physics.operators import LindbladModel, dissipator_diagonal, jump_rates

__all__ = ["ENV_THREADS", "MAX_TEAM", "MIN_TEAM_ROWS", "thread_cap", "core_budget", "team_size", "kernel_constants",
           "NumbaRunner", "runner_for_this_thread"]


#: Most threads one state's rows are split between, and the fewest rows each must own (both
#: chosen, not tuned). Two threads measured 1.44-1.58x one (5 x 25, 2 cores, docs/benchmarks.md);
#: teams of 3 and 4 are allowed on larger machines but were not timed here.
MAX_TEAM = 4
MIN_TEAM_ROWS = 32
ENV_THREADS = "DEMOL_SIM_THREADS"


def thread_cap() -> int | None:
    """$DEMOL_SIM_THREADS as a positive int, or None when it is unset."""
    raw = os.environ.get(ENV_THREADS, "").strip()
    if not raw:
        return None
    try:
        value = int(raw)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"${ENV_THREADS} must be a positive integer, got {raw!r}")
    return value


def core_budget() -> int:
    """Cores the fused kernels may keep busy in this process: $DEMOL_SIM_THREADS, else the
    cores this process may run on."""
    cap = thread_cap()
    if cap is not None:
        return cap
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def team_size(batch: int, dim: int) -> int:
    """Threads to split each state of a batch of `batch` states (D = dim rows) between: the
    cores left over when every state has one, within MAX_TEAM and MIN_TEAM_ROWS; 1 where the
    barrier cannot yield (Windows). Needs numba."""
    from .fused import CAN_YIELD

    if not CAN_YIELD:
        return 1
    return max(1, min(MAX_TEAM, core_budget() // max(1, batch), dim // MIN_TEAM_ROWS))


class _Cores:
    """Process-wide count of busy kernel threads, so that concurrent simulations (e.g. the
    checks of `demol verify`) split states only into cores nobody else is using."""

    def __init__(self):
        self._lock = threading.Lock()
        self.busy = 0

    def claim(self, wanted: int) -> int:
        with self._lock:
            granted = max(1, min(wanted, core_budget() - self.busy))
            self.busy += granted
            return granted

    def release(self, n: int) -> None:
        with self._lock:
            self.busy -= n


_cores = _Cores()


def kernel_constants(model: LindbladModel) -> tuple[np.ndarray, ...]:
    """The model's constants as the fused kernels take them: (sq, sr, w_tr, consts, diag, w):
    sqrt(n) ladders of transmon and resonator, the transmon transition frequencies (rad/ns),
    [g, w_r, delta, jump rates] (`jump_rates`), the dissipator diagonal (D, D) and
    w[k] = sqrt(r + 1) for resonator level r = k % N_r below the top (else 0)."""
    nq, nr, d = model.n_q, model.n_r, model.dim
    r_level = np.arange(d) % nr
    return (np.sqrt(np.arange(1, nq, dtype=np.float64)), np.sqrt(np.arange(1, nr, dtype=np.float64)),
            np.asarray(model.transmon_transitions(), dtype=np.float64),
            np.array([model.g, model.omega_r, model.delta, *jump_rates(model)]),
            np.ascontiguousarray(dissipator_diagonal(model).reshape(d, d)),
            np.where(r_level < nr - 1, np.sqrt(np.minimum(r_level, nr - 2) + 1.0), 0.0))


class NumbaRunner:
    """Integrates one state at a time with the fused kernels, its rows split between up to
    `threads` threads (the calling one and a pool of helpers). An instance owns its work buffers
    and must not be used by two threads at once: each calling thread takes its own
    (`runner_for_this_thread`)."""

    def __init__(self, model: LindbladModel, dt: float, with_error: bool, threads: int = 1):
        from . import fused

        self._fused = fused
        self.model, self.dt, self.with_error = model, float(dt), bool(with_error)
        self.threads = max(1, int(threads))
        nq, nr, d = model.n_q, model.n_r, model.dim
        self.n_st = tb.N_STAGES if with_error else tb.N_STAGES_SOLUTION
        self.a = np.ascontiguousarray(tb.A[: self.n_st, : self.n_st])
        self.b = np.ascontiguousarray(tb.B[: self.n_st])
        self.e = np.ascontiguousarray((tb.B - tb.B_HAT)[: self.n_st])
        self.sq, self.sr, self.w_tr, self.consts, self.diag, self.w = kernel_constants(model)
        # shared by the team
        self.ks = np.zeros((self.n_st, d, d), np.complex128)
        self.yi2 = np.zeros((2 if self.threads > 1 else 1, d, d), np.complex128)
        self.m = np.zeros((d, d), np.complex128)
        # private to each thread: u (real and imaginary parts, `fused._u_rows`), cvec, c_dn
        self.private = [(np.zeros((2, d, d)), np.zeros(nq + nr - 2, np.complex128),
                         np.zeros((nq, d), np.complex128)) for _ in range(self.threads)]
        self._pool = None
        if self.threads > 1:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(max_workers=self.threads - 1, thread_name_prefix="demol-team")

    def stage_times(self, n0: int, steps: int) -> np.ndarray:
        """(steps, n_st) stage times (ns) from step index n0, as in `integrate`."""
        return tb.stage_times(n0, steps, self.dt, self.n_st)

    def advance(self, rho: np.ndarray, times: np.ndarray, omega_q: np.ndarray, omega_r: np.ndarray,
                threads: int | None = None, first_step: int = 0) -> float:
        """Advance rho (D, D, complex128, C-contiguous) in place by times.shape[0] steps;
        times: their stage times (`stage_times` from step index first_step), omega_q/omega_r the drives
        there; returns the summed embedded error estimate (0 without; sampled every
        tableau.ERROR_STRIDE-th global step and counted that many times, as `integrate`). The rows
        are split between `threads` threads (default: as many of this runner's as there are
        idle cores, `_cores`)."""
        from .fused import ABORT, SYNC_SIZE

        wanted = self.threads if threads is None else max(1, min(int(threads), self.threads))
        team = _cores.claim(wanted) if threads is None else wanted
        try:
            ts = np.ascontiguousarray(times, dtype=np.float64)
            oq = np.ascontiguousarray(omega_q, dtype=np.float64)
            orr = np.ascontiguousarray(omega_r, dtype=np.float64)
            sync = np.zeros(SYNC_SIZE, np.int64)
            err_sq = np.zeros((team, oq.shape[0]))
            m = self.model

            def run(tid: int) -> bool:
                u, cvec, c_dn = self.private[tid]
                return self._fused.interval(tid, team, sync, rho, ts, self.dt, oq, orr, self.a, self.b,
                                            self.e, self.n_st, tb.N_STAGES_SOLUTION, self.with_error,
                                            int(first_step), tb.ERROR_STRIDE, m.n_q, m.n_r, self.sq, self.sr, self.w_tr, self.consts, self.diag,
                                            self.ks, self.yi2, self.m, err_sq, u, cvec, c_dn, self.w)

            if team == 1:
                run(0)
            else:
                def member(tid: int) -> bool:
                    try:
                        return run(tid)
                    except BaseException:
                        sync[ABORT] = 1  # release the others waiting at a barrier
                        raise

                helpers = []
                try:
                    for tid in range(1, team):
                        helpers.append(self._pool.submit(member, tid))
                except BaseException:
                    sync[ABORT] = 1
                    for h in helpers:
                        h.result()
                    raise
                finished = member(0)
                if not (all([h.result() for h in helpers]) and finished):  # result() re-raises
                    raise RuntimeError("the fused solver's thread team was aborted")
        finally:
            if threads is None:
                _cores.release(team)
        if not self.with_error:
            return 0.0
        return tb.ERROR_STRIDE * self.dt * float(np.sum(np.sqrt(err_sq.sum(axis=0))))


_local = threading.local()


def runner_for_this_thread(model: LindbladModel, dt: float, with_error: bool, threads: int = 1) -> NumbaRunner:
    """This thread's runner for (model, dt, with_error, threads), reused across calls: its work
    buffers (about 4 MB at 5 x 25) and thread pool are then not re-created for every simulation."""
    runner = getattr(_local, "runner", None)
    if (runner is None or runner.model is not model or runner.dt != float(dt)
            or runner.with_error != bool(with_error) or runner.threads != max(1, int(threads))):
        runner = _local.runner = NumbaRunner(model, dt, with_error, threads)
    return runner
