"""Stage I single-shot readout check on the compiled paper schedule (docs/readout.md).

    python benchmarks/bench_readout.py SCHEDULE --shots 600 --eta 1.0 --seed 0 --out r.json [--plot r.png]
"""

from __future__ import annotations

import argparse
import json
import os
import time


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("schedule")
    p.add_argument("--shots", type=int, default=600)
    p.add_argument("--eta", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scheme", default="heterodyne")
    p.add_argument("--levels", type=int, nargs=2, default=None)
    p.add_argument("--batch-size", type=int, default=100)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--max-dt", type=float, default=1.0 / 128)
    p.add_argument("--out", default=None)
    p.add_argument("--plot", default=None)
    a = p.parse_args()
    from demol_compiler.readout import plot_readout, run_readout
    from demol_compiler.schedule import load_schedule

    sched = load_schedule(a.schedule)
    t = time.perf_counter()
    res = run_readout(
        sched, shots=a.shots, eta=a.eta, seed=a.seed, scheme=a.scheme,
        levels=tuple(a.levels) if a.levels else None, batch_size=a.batch_size,
        workers=a.workers, max_dt=a.max_dt,
    )
    d = res.to_dict()
    d["schedule"] = os.path.abspath(a.schedule)
    d["loadavg_after"] = os.getloadavg()
    d["bench_wall_s"] = time.perf_counter() - t
    print(json.dumps({k: v for k, v in d.items() if k not in ("snr_trace", "times")}, indent=1))
    if a.out:
        with open(a.out, "w") as fh:
            json.dump(d, fh, indent=1)
    if a.plot:
        plot_readout(res, a.plot)


if __name__ == "__main__":
    main()
