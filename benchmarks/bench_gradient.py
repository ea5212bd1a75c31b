"""Benchmark: wall time and peak memory of one reverse-mode gradient through a stage, 5 x 25,
lab frame (the jax path that calibration uses).

    python benchmarks/bench_gradient.py [--t-stop 300] [--levels 5,25] [--json F]

The cost is the final |g> population plus the resonator photon number after a Stage III-like
window: the sideband tone of bench_lindblad (9.4 GHz, 3 rad/ns) from |e, 0>, with the readout
tone on the resonator, both differentiated in all nine packed parameters. `evolve` checkpoints
one state per interval (about sqrt(steps) intervals). Peak memory is the process's maximum
resident set (ru_maxrss), so it includes jax and the compiled program.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_lindblad import READOUT, SIDEBAND  # noqa: E402

from demol_compiler.model.device import load_device  # noqa: E402
from demol_compiler.simulation import build_model, default_dt, evolve, parse_initial  # noqa: E402


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-stop", type=float, default=300.0, help="window (ns)")
    ap.add_argument("--levels", default="5,25")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    import jax
    import jax.numpy as jnp

    levels = tuple(int(x) for x in args.levels.split(","))
    model = build_model(load_device("paper"), levels=levels)
    drives = {"transmon": SIDEBAND, "resonator": READOUT}
    dt = default_dt(model, drives)
    rho0 = parse_initial("e", model)
    nq, nr = levels
    proj_g = jnp.asarray(np.kron(np.diag([1.0] + [0.0] * (nq - 1)), np.eye(nr)))
    n_r = jnp.asarray(np.kron(np.eye(nq), np.diag(np.arange(nr, dtype=float))))

    def cost(pq, pr):
        rho, _ = evolve(model, rho0, {"transmon": pq, "resonator": pr}, args.t_stop, dt)
        return jnp.real(jnp.trace(proj_g @ rho)) + jnp.real(jnp.trace(n_r @ rho))

    rss0 = peak_rss_mb()
    grad = jax.jit(jax.value_and_grad(cost, argnums=(0, 1)))
    t0 = time.perf_counter()
    value, (gq, gr) = grad(jnp.asarray(SIDEBAND), jnp.asarray(READOUT))
    gq.block_until_ready()
    wall = time.perf_counter() - t0
    report = {"levels": list(levels), "t_stop_ns": args.t_stop, "dt_ns": dt, "steps": int(np.ceil(args.t_stop / dt)),
              "wall_s_including_compile": wall, "peak_rss_mb": peak_rss_mb(), "rss_before_mb": rss0,
              "cost": float(value), "grad_transmon": np.asarray(gq).tolist(), "grad_resonator": np.asarray(gr).tolist(),
              "jax_backend": jax.default_backend(), "loadavg": os.getloadavg()}
    print(f"{args.t_stop} ns at {levels[0]} x {levels[1]} ({report['steps']} steps): gradient in {wall:.1f} s "
          f"(compile included), peak resident memory {report['peak_rss_mb']:.0f} MB (before: {rss0:.0f} MB)")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
