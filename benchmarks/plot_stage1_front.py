"""Figure of the measured Stage I front (schedules/stage1_front.jsonl): SME readout SNR
against the Stage I resonator reset, and against the full-protocol P(g) from e where a
verify report gave it.

    python benchmarks/plot_stage1_front.py schedules/stage1_front.jsonl docs/stage1_front.png
"""

from __future__ import annotations

import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def label(options: dict) -> str:
    if options.get("conditional_drive", 2.0) > 0:
        kind = "optimised" if options.get("optimise", 1.0) else "conditional"
        return f"{kind} {options.get('conditional_drive', 2.0):g} rad/ns, {options.get('duration', 200.0):g} ns"
    shelve = "shelved" if options.get("shelve", 1.0) else "g/e"
    return f"dispersive {shelve}, {options.get('photons', 6.0):g} photons"


def main() -> None:
    src, out = sys.argv[1], sys.argv[2]
    rows = [json.loads(line) for line in open(src) if line.strip()]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for row in rows:
        snr = row["sme"]["snr"]
        f = row["resonator_reset_fidelity"]
        axes[0].plot(0.5 * (f["g"] + f["e"]), snr, "o")
        axes[0].annotate(label(row["options"]), (0.5 * (f["g"] + f["e"]), snr), textcoords="offset points",
                         xytext=(5, 5), fontsize=8)
        full = row.get("full_protocol_reset_fidelity")
        if full:
            axes[1].plot(100 * full["e"], snr, "s")
            axes[1].annotate(label(row["options"]), (100 * full["e"], snr), textcoords="offset points",
                             xytext=(5, 5), fontsize=8)
    for ax in axes:
        ax.axhline(4.45, color="grey", ls="--", lw=1)
        ax.text(ax.get_xlim()[0], 4.5, "paper: SNR 4.45", fontsize=8, color="grey")
        ax.set_ylabel("readout SNR (SME, 600 shots, η = 1)")
        ax.set_ylim(0, 5)
    axes[0].set_xlabel("Stage I resonator reset, mean of g, e: sqrt P(n_r=0)")
    axes[1].set_xlabel("full protocol P(g) from e (%)")
    fig.suptitle("Stage I designs on the paper device (lab frame, 5 × 25)")
    fig.savefig(out, dpi=120)
    print("wrote", out)


if __name__ == "__main__":
    main()
