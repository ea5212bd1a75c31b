"""The robust calibration's trade-off in the sideband chain model (docs/calibration.md "Robust
calibration"): for drift windows of growing width, the couplings `demol calibrate --robust` picks
for Stages II and III, their chain residual on the nominal chip (what the window costs) and the
chain model's drift budget (the drift at which the stage's figure 1 - residual loses 0.5 %) in
the qubit frequency, the transmon line's amplitude and kappa_r, against the nominal design's.
A model: the lab-frame budgets of two robust schedules are in the same doc section.

    python benchmarks/robust_tradeoff.py --out benchmarks/results/robust_tradeoff.json

About 2 min on 2 cores (the nominal designs' Floquet searches; the chain model is milliseconds).
"""

from __future__ import annotations

import argparse
import json
import math
import time

from scipy.optimize import brentq

from demol_compiler.calibration.budget import DEFAULT_T_RISE
from demol_compiler.calibration.chain_model import member_residuals, robust_couplings
from demol_compiler.calibration.design import (
    G_MAX_FRACTION,
    chain_member,
    design_leakage_removal,
    design_qubit_reset,
    effective_length,
    sideband_stark,
)
from demol_compiler.calibration.ensemble import DriftWindow, Member
from demol_compiler.physics.fit import load_any_device
from demol_compiler.physics.linewidths import resonator_linewidth
from demol_compiler.physics.spectrum import transitions

THRESHOLD = 0.005  # the drift budget's relative loss (verification.robustness.THRESHOLD)
WINDOWS = [
    {"qubit_frequency": 0.1, "amplitude": 2.0},
    {"qubit_frequency": 0.5, "amplitude": 3.0},
    {"qubit_frequency": 1.0, "amplitude": 5.0},
    {"qubit_frequency": 2.0, "amplitude": 8.0},
    {"qubit_frequency": 0.1, "amplitude": 2.0, "resonator_linewidth": 10.0},
    {"qubit_frequency": 0.1, "amplitude": 2.0, "resonator_linewidth": 30.0},
]
AXES = {"qubit_frequency": ("drifts", -20.0), "amplitude": ("gains", -50.0), "resonator_linewidth": ("drifts", -80.0)}


def _member(axis: str, x: float, line: str) -> Member:
    if axis == "amplitude":
        return Member(gains=((line, x / 100.0),))
    return Member(drifts=((axis, x),))


def chain_budget(device, qubit, line, couplings, stark, dephasing, flat, axis, nominal) -> float | None:
    """The drift (axis unit, negative side) at which 1 - residual loses THRESHOLD relative."""
    base = chain_member(device, qubit, Member(), line, nominal).residual(couplings, stark, dephasing, flat)

    def loss(x):
        r = chain_member(device, qubit, _member(axis, x, line), line, nominal).residual(couplings, stark, dephasing,
                                                                                       flat)
        return (r - base) / (1.0 - base) - THRESHOLD

    limit = AXES[axis][1]
    grid = [limit * f for f in (0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 0.95)]
    prev = 0.0
    for x in grid:
        if loss(x) > 0:
            return brentq(loss, prev, x, xtol=1e-6 * abs(limit))
        prev = x
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--device", default="paper")
    ap.add_argument("--qubit", default="q0")
    ap.add_argument("--out", default=None)
    ap.add_argument("--plot", default=None, metavar="PNG", help="draw the trade-off of --out's (or this run's) rows")
    ap.add_argument("--from", dest="source", default=None, metavar="JSON", help="plot a saved result, run nothing")
    args = ap.parse_args()
    if args.source:
        with open(args.source, encoding="utf-8") as f:
            plot(json.load(f), args.plot)
        return
    device, _ = load_any_device(args.device)
    q = device.qubit(args.qubit)
    line, kappa, dephasing = q.line_for("transmon")[0], resonator_linewidth(q), 0.5 * q.resonator.gamma
    nominal = transitions(device, args.qubit)
    t0 = time.perf_counter()
    stages = {}
    for stage, design, window in (("leakage_removal", design_leakage_removal, 200.0),
                                  ("qubit_reset", design_qubit_reset, 450.0)):
        _, info = design(device, args.qubit, duration=window, t_rise=DEFAULT_T_RISE)
        couplings = [info["c1"], info["requested_coupling"]] if "c1" in info else [info["requested_coupling"]]
        stages[stage] = (couplings, sideband_stark(device, args.qubit, info), effective_length(window, DEFAULT_T_RISE))
    rows = []
    for widths in WINDOWS:
        window = DriftWindow.of(widths)
        members = [chain_member(device, args.qubit, m, line, nominal) for m in window.members((line,))]
        for stage, (couplings, stark, flat) in stages.items():
            robust, _ = robust_couplings(members, couplings, G_MAX_FRACTION * kappa, stark, dephasing, flat)
            row = {"window": window.key(), "stage": stage, "nominal_couplings": couplings, "robust_couplings": robust}
            for name, c in (("nominal", couplings), ("robust", robust)):
                each = member_residuals(members, c, stark, dephasing, flat)
                row[name] = {"nominal_residual": each[0], "ensemble_residual": sum(each) / len(each),
                             "budgets": {axis: chain_budget(device, args.qubit, line, c, stark, dephasing, flat, axis,
                                                            nominal) for axis in AXES}}
            rows.append(row)
            widen = {a: (row["robust"]["budgets"][a] / row["nominal"]["budgets"][a]
                         if row["nominal"]["budgets"][a] else math.nan) for a in AXES}
            cost = row["robust"]["nominal_residual"] - row["nominal"]["nominal_residual"]
            print(f"{window.text():55s} {stage:16s} cost {cost:+.2e}  widening "
                  + " ".join(f"{a} x{v:.2f}" for a, v in widen.items()), flush=True)
    result = {"device": args.device, "qubit": args.qubit, "threshold": THRESHOLD, "rows": rows,
              "wall_s": time.perf_counter() - t0,
              "command": "python benchmarks/robust_tradeoff.py --out benchmarks/results/robust_tradeoff.json"}
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)
    if args.plot:
        plot(result, args.plot)


def plot(result: dict, path: str) -> None:
    """Budget (qubit frequency, amplitude) of each stage's nominal and robust design against the
    window's qubit-frequency half-width (the windows without kappa_r), and what each costs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in result["rows"] if "resonator_linewidth" not in r["window"]]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for stage, colour in (("leakage_removal", "C0"), ("qubit_reset", "C1")):
        mine = sorted((r for r in rows if r["stage"] == stage), key=lambda r: r["window"]["qubit_frequency"])
        x = [r["window"]["qubit_frequency"] for r in mine]
        for ax, axis in zip(axes[:2], ("qubit_frequency", "amplitude")):
            ax.plot(x, [-r["robust"]["budgets"][axis] for r in mine], "o-", color=colour, label=f"{stage} robust")
            ax.plot(x, [-r["nominal"]["budgets"][axis] for r in mine], "--", color=colour, label=f"{stage} nominal")
        axes[2].plot(x, [100 * (r["robust"]["nominal_residual"] - r["nominal"]["nominal_residual"]) for r in mine],
                     "o-", color=colour, label=stage)
    axes[0].set_ylabel("budget, qubit frequency (-MHz)")
    axes[1].set_ylabel("budget, xy amplitude (-%)")
    axes[2].set_ylabel("cost on the nominal chip (% population)")
    for ax in axes:
        ax.set_xlabel("window: qubit frequency +-MHz (with amplitude +-2/3/5/8 %)", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=7)
    fig.suptitle(f"robust calibration, chain model ({result['device']} {result['qubit']}): budget = drift at "
                 f"{100 * result['threshold']:g} % loss of the stage's figure", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
