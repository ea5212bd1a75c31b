"""`run_readout`: single-shot readout check of a stage window of a sampled schedule."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .analysis import ReadoutStatistics, analyse

__all__ = ["ReadoutResult", "run_readout"]


_FIGURES = ("snr", "fidelity", "assignment_fidelity", "threshold", "p_e_given_g", "p_g_given_e")


@dataclass(frozen=True, eq=False)
class ReadoutResult:
    """Outcome of `run_readout`. Scalars describe the end of the window; `stats` holds
    the integrated signals S_g, S_e (shots_per_state, bins) and the weights; `times` the
    record-bin end times (ns, schedule time); mean_signal_* the trajectory mean of the
    noise-free record sqrt(eta kappa_r) <a_r> per bin (heterodyne, complex; I + iQ)."""

    shots: int
    shots_per_state: int
    eta: float
    seed: int
    scheme: str
    levels: tuple[int, int]
    wall_time: float
    t_integration: float
    stage: str
    window: tuple[float, float]
    dt: float
    record_dt: float
    weights: str
    initial: str
    mean_jumps: float
    times: np.ndarray = field(repr=False)
    stats: ReadoutStatistics = field(repr=False)
    mean_signal_g: np.ndarray = field(repr=False)
    mean_signal_e: np.ndarray = field(repr=False)

    def __getattr__(self, name: str):
        """The scalar figures (snr, fidelity, assignment_fidelity, threshold, p_e_given_g,
        p_g_given_e) are the analysis's (`stats`)."""
        if name in _FIGURES:
            return getattr(self.stats, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def to_dict(self) -> dict:
        """JSON-able summary (plain floats, ints, strings and lists)."""
        return {
            "snr": float(self.snr),
            "fidelity": float(self.fidelity),
            "assignment_fidelity": float(self.assignment_fidelity),
            "threshold": float(self.threshold),
            "p_e_given_g": float(self.p_e_given_g),
            "p_g_given_e": float(self.p_g_given_e),
            "shots": int(self.shots),
            "shots_per_state": int(self.shots_per_state),
            "eta": float(self.eta),
            "seed": int(self.seed),
            "scheme": self.scheme,
            "levels": [int(self.levels[0]), int(self.levels[1])],
            "wall_time": float(self.wall_time),
            "t_integration": float(self.t_integration),
            "stage": self.stage,
            "window": [float(self.window[0]), float(self.window[1])],
            "dt": float(self.dt),
            "record_dt": float(self.record_dt),
            "weights": self.weights,
            "initial": self.initial,
            "mean_jumps": float(self.mean_jumps),
            "fidelity_definition": "F_r = 1 - erfc(SNR/2) (paper Eq. A6)",
            "assignment_fidelity_definition": "1 - P(e|g) - P(g|e) at the optimal threshold",
            "snr_trace": [float(x) for x in self.stats.snr_trace],
            "times": [float(x) for x in self.times],
            "mean_signal_g": [[float(z.real), float(z.imag)] for z in self.mean_signal_g],
            "mean_signal_e": [[float(z.real), float(z.imag)] for z in self.mean_signal_e],
        }


def _stage_window(schedule, stage: str) -> tuple[float, float]:
    for block in schedule.timed.blocks:
        if block.name == stage:
            return float(block.start), float(block.duration)
    names = ", ".join(b.name for b in schedule.timed.blocks)
    raise KeyError(f"schedule has no block {stage!r} (blocks: {names})")


#: Largest SME step (ns) of `run_readout` by default.
READOUT_MAX_DT = 1.0 / 128


def run_readout(
    schedule,
    *,
    shots: int = 600,
    eta: float = 1.0,
    seed: int = 0,
    scheme: str = "heterodyne",
    levels: tuple[int, int] | None = None,
    stage: str = "readout_reset",
    progress: bool = True,
    phase: float = 0.0,
    weights: str = "signal",
    initial: str = "bare",
    batch_size: int = 100,
    max_dt: float = READOUT_MAX_DT,
    record_dt: float = 1.0,
    workers: int = 1,
    bar_position: int | None = None,
) -> ReadoutResult:
    """Simulate `shots` single-shot records of the `stage` block window of a
    SampledSchedule (shots // 2 from |g,0> and shots // 2 from |e,0>; the paper's 600 =
    2 x 300), with the drives the AWG plays (reconstruct_line of every line under the
    schedule's rule), and analyse them (see `analysis`). `levels` = (N_q, N_r) defaults to
    the spec's (5 x 25). Trajectory i of state s uses the PRNG stream (seed, s, i), so
    results depend on the seed only, not on batch_size or workers. bar_position: the tqdm row
    of the progress bar when other bars run at the same time (`demol verify`)."""
    from ..jax64 import jax
    from tqdm.auto import tqdm

    from ..simulation.drives import drives_from_schedule
    from ..simulation.initial import initial_ket
    from ..physics.operators import build_model
    from .sse import SSEIntegrator
    from .sse_problem import Measurement, TimeGrid, trajectory_keys

    wall0 = time.perf_counter()
    if shots < 8:
        raise ValueError("shots must be at least 8 (4 per state for cross-fitted weights)")
    per_state = shots // 2
    model = build_model(schedule.device, schedule.timed.qubit, levels)
    t0, duration = _stage_window(schedule, stage)
    grid = TimeGrid.for_window(t0, duration, record_dt, max_dt)
    measurement = Measurement(eta=eta, scheme=scheme, phase=phase)
    drives = drives_from_schedule(schedule)
    integ = SSEIntegrator(
        model,
        grid,
        measurement,
        drive_q=drives["transmon"],
        drive_r=drives["resonator"],
    )
    psi = {s: initial_ket(model, s, initial, t0) for s in ("g", "e")}
    jobs = [(s, i) for s in ("g", "e") for i in range(per_state)]
    batch_size = max(1, min(batch_size, len(jobs)))
    batches = [jobs[k : k + batch_size] for k in range(0, len(jobs), batch_size)]
    out = {s: {"rec": np.zeros((per_state, grid.n_bins), complex), "sig": np.zeros((per_state, grid.n_bins), complex)} for s in ("g", "e")}
    jumps = []

    def run_batch(batch):
        pad = batch + [batch[-1]] * (batch_size - len(batch))
        psi0 = np.stack([psi[s] for s, _ in pad])
        idx = np.array([(0 if s == "g" else 1) * (1 << 30) + i for s, i in pad])
        res = integ.run(psi0, trajectory_keys(seed, idx))
        return batch, res

    def store(batch, res):
        for j, (s, i) in enumerate(batch):
            out[s]["rec"][i] = res.records[j]
            out[s]["sig"][i] = res.signal[j]
        jumps.extend(res.jumps[: len(batch)].tolist())

    bar = tqdm(total=len(batches), desc=f"readout {stage} eta={eta}", unit="batch", disable=not progress,
               position=bar_position, leave=bar_position is None)
    if workers > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(workers) as pool:
            for batch, res in pool.map(run_batch, batches):
                store(batch, res)
                bar.update(1)
    else:
        for batch in batches:
            store(*run_batch(batch))
            bar.update(1)
    bar.close()
    stats = analyse(out["g"]["rec"], out["e"]["rec"], out["g"]["sig"], out["e"]["sig"], weights=weights)
    tau = grid.record_dt
    return ReadoutResult(
        shots=2 * per_state,
        shots_per_state=per_state,
        eta=float(eta),
        seed=int(seed),
        scheme=scheme,
        levels=model.levels,
        wall_time=time.perf_counter() - wall0,
        t_integration=grid.duration,
        stage=stage,
        window=(t0, t0 + grid.duration),
        dt=grid.dt,
        record_dt=tau,
        weights=weights,
        initial=initial,
        mean_jumps=float(np.mean(jumps)) if jumps else 0.0,
        times=grid.bin_edges()[1:],
        stats=stats,
        mean_signal_g=out["g"]["sig"].mean(0) / tau,
        mean_signal_e=out["e"]["sig"].mean(0) / tau,
    )
