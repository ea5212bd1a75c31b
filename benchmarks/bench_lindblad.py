"""Benchmark: our JAX Lindblad solver against QuTiP mesolve on the paper device (5 x 25, lab
frame, no RWA), readout tone on the resonator (6.0 GHz, 0.3 rad/ns) and an f0g1-like
sideband on the transmon (9.4 GHz, 3 rad/ns), initial |e, 0>.

    python benchmarks/bench_lindblad.py [--repeats 3] [--qutip-windows 2] [--long]

Prints median wall times, their ratio, the final-state trace distance, our s per simulated
ns and the batch throughput. QuTiP runs vern7, rtol 1e-6, sparse (CSR) operators. Windows
QuTiP does not run (default: only 2 ns) are compared by extrapolating its s/ns, as printed.
--long: a 1.05 us forward run of the batch (g, e, e+0.1f) at 5 x 25 instead.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from demol_compiler.model.device import load_device  # noqa: E402
from demol_compiler.simulation import build_model, simulate, trace_distance  # noqa: E402

# rows: start, duration, amplitude (rad/ns), t0, t1, t_rise (ns), omega (rad/ns), phase, drag
READOUT = np.array([[0.0, 1e4, 0.3, 0.5, 1e4, 0.3, 2 * np.pi * 6.0, 0.0, 0.0]])
SIDEBAND = np.array([[0.0, 1e4, 3.0, 0.5, 1e4, 0.3, 2 * np.pi * 9.4, 0.0, 0.0]])
DRIVES = {"transmon": SIDEBAND, "resonator": READOUT}


def qutip_run(model, t_stop, rtol=1e-6, atol=1e-8):
    import qutip
    from test_sim_qutip import packed_coefficient

    from demol_compiler.simulation import parse_initial
    from demol_compiler.simulation.operators import collapse_operators, lab_hamiltonian_parts

    hd, xq, xr = lab_hamiltonian_parts(model)
    csr = lambda m: qutip.Qobj(m).to("csr")  # noqa: E731
    h = [csr(hd), [csr(xq), packed_coefficient(SIDEBAND)], [csr(xr), packed_coefficient(READOUT)]]
    c_ops = [csr(c) for c in collapse_operators(model)]
    rho0 = qutip.Qobj(parse_initial("e", model)).to("csr")
    opts = {"method": "vern7", "rtol": rtol, "atol": atol, "nsteps": 10**8, "progress_bar": False}
    t0 = time.perf_counter()
    out = qutip.mesolve(h, rho0, [0.0, t_stop], c_ops, options=opts)
    return time.perf_counter() - t0, out.final_state.full()


def ours_run(model, t_stop, initial="e", error_estimate=False):
    res = simulate(model, DRIVES, initial, t_stop, observe_every=None, error_estimate=error_estimate,
                   progress=False)
    return res.wall_time, res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--windows", type=float, nargs="+", default=[2.0, 20.0])
    ap.add_argument("--qutip-windows", type=float, nargs="*", default=[2.0])
    ap.add_argument("--batches", type=int, nargs="*", default=[1, 4, 16])
    ap.add_argument("--long", action="store_true", help="1.05 us run of g, e, e+0.1f instead")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = ap.parse_args(argv)
    model = build_model(load_device("paper"), levels=(5, 25))
    report: dict = {"levels": [5, 25], "loadavg_start": os.getloadavg(), "cpu_count": os.cpu_count()}

    if args.long:
        from demol_compiler.simulation import drives_from_schedule  # noqa: F401  (API check)

        # readout tone for the first 300 ns, then the sideband until 1050 ns
        ro = np.array([[0.0, 300.0, 0.3, 10.0, 290.0, 3.0, 2 * np.pi * 6.0, 0.0, 0.0]])
        sb = np.array([[300.0, 750.0, 3.0, 10.0, 740.0, 3.0, 2 * np.pi * 9.4, 0.0, 0.0]])
        t0 = time.perf_counter()
        res = simulate(model, {"transmon": sb, "resonator": ro}, ["g", "e", "e+0.1f"], 1050.0,
                       observe_every=1.0, error_estimate=True, progress=True)
        wall = time.perf_counter() - t0
        print(f"1.05 us, 5x25, batch (g, e, e+0.1f): wall {wall:.1f} s (dt {res.dt:.5f} ns, "
              f"{1050.0 / res.dt:.0f} steps), embedded error estimate {res.integration_error}")
        print("final transmon populations:", np.round(res.populations[:, -1], 5).tolist())
        report["long"] = {"wall_s": wall, "dt_ns": res.dt, "integration_error": res.integration_error.tolist()}
        if args.json:
            args.json.write_text(json.dumps(report, indent=2))
        return 0

    ours_warm = {}
    for w in args.windows:
        ours_run(model, w)  # compile
        times, res = [], None
        for _ in range(args.repeats):
            t, res = ours_run(model, w)
            times.append(t)
        ours_warm[w] = (statistics.median(times), res)
        print(f"ours  {w:5.1f} ns: median {statistics.median(times):.3f} s over {args.repeats} "
              f"(dt {res.dt:.5f} ns) -> {statistics.median(times) / w:.4f} s per simulated ns")
    report["ours"] = {str(w): {"median_s": v[0], "s_per_ns": v[0] / w, "dt_ns": v[1].dt} for w, v in ours_warm.items()}

    qutip_sns = None
    report["qutip"] = {}
    for w in args.qutip_windows:
        times, final = [], None
        for _ in range(args.repeats):
            t, final = qutip_run(model, w)
            times.append(t)
        med = statistics.median(times)
        qutip_sns = med / w
        ours_t, res = ours_warm.get(w) or ours_run(model, w)
        dist = trace_distance(res.final_rho[0], final)
        print(f"qutip {w:5.1f} ns: median {med:.2f} s ({qutip_sns:.3f} s/ns); ratio qutip/ours "
              f"{med / ours_t:.1f}x; trace distance {dist:.2e}")
        report["qutip"][str(w)] = {"median_s": med, "s_per_ns": qutip_sns, "ratio": med / ours_t,
                                   "trace_distance": dist}
    if qutip_sns is not None:
        for w, (t, _) in ours_warm.items():
            if str(w) not in report["qutip"]:
                print(f"       {w:5.1f} ns: qutip extrapolated {qutip_sns * w:.1f} s -> ratio {qutip_sns * w / t:.1f}x")
                report["qutip"][str(w) + "_extrapolated"] = {"s": qutip_sns * w, "ratio": qutip_sns * w / t}
    # tight reference for our accuracy (2 ns)
    w = min(args.windows)
    _, tight = qutip_run(model, w, rtol=1e-9, atol=1e-11)
    _, res = ours_warm[w]
    dist_tight = trace_distance(res.final_rho[0], tight)
    print(f"accuracy {w} ns: trace distance to QuTiP at rtol 1e-9: {dist_tight:.2e}")
    report["trace_distance_tight_2ns"] = dist_tight

    # batch throughput on the shortest window
    report["batch"] = {}
    labels = ["e", "g", "f", "e+0.1f"]
    for b in args.batches:
        init = [labels[k % len(labels)] for k in range(b)]
        ours_run(model, w, init)
        times = [ours_run(model, w, init)[0] for _ in range(args.repeats)]
        med = statistics.median(times)
        print(f"batch {b:3d}: median {med:.3f} s for {w} ns -> {b * w / med:.2f} state-ns per s "
              f"({med / (b * w):.4f} s per state-ns)")
        report["batch"][str(b)] = {"median_s": med, "state_ns_per_s": b * w / med}
    report["loadavg_end"] = os.getloadavg()
    print(f"load average (1 min) at start {report['loadavg_start'][0]:.2f}, at end {report['loadavg_end'][0]:.2f}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
