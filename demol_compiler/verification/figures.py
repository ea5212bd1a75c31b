"""Write the verification figures (PNG) and one self-contained HTML page holding them."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from ..physics.spectrum import transitions
from . import plots

__all__ = ["write_figures", "write_html"]


def write_figures(schedule, run, directory: Path) -> dict[str, Path]:
    """All figures of a VerifyRun into `directory`; returns name -> path (report.html too)."""
    directory.mkdir(parents=True, exist_ok=True)
    out: dict[str, Path] = {}
    out["envelopes"] = plots.plot_envelopes(schedule, directory / "envelopes.png")
    out["spectrum"] = plots.plot_spectrum(schedule, transitions(schedule.device, schedule.timed.qubit), directory / "spectrum.png")
    if run.stage1 is not None:
        s1 = run.stage1
        alpha = s1.alpha_re + 1j * s1.alpha_im
        sep = np.abs(alpha[0] - alpha[1])
        k = int(sep.argmax())
        out["iq_trajectories"] = plots.plot_iq_trajectories(s1.times, alpha[0], alpha[1], float(s1.times[k]), directory / "iq_trajectories.png")
        dists = {
            "g, max separation": s1.photon_distribution[0, k],
            "e, max separation": s1.photon_distribution[1, k],
            "g, end of Stage I": s1.photon_distribution[0, -1],
            "e, end of Stage I": s1.photon_distribution[1, -1],
        }
        out["photon_distributions"] = plots.plot_photon_distributions(dists, directory / "photon_distributions.png")
    full = run.full
    pops = {label: full.populations[k] for k, label in enumerate(full.labels)}
    bounds = [(b.name, b.start) for b in schedule.timed.blocks[1:]]
    out["populations"] = plots.plot_populations(full.times, pops, bounds, directory / "populations.png")
    if run.readout is not None:
        from ..readout import plot_readout

        plot_readout(run.readout, directory / "readout.png")
        out["readout"] = directory / "readout.png"
    out["html"] = write_html(run.report, out, directory / "report.html")
    return out


def _rows(node, prefix=""):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "definitions":
                continue
            yield from _rows(v, f"{prefix}{k}.")
    else:
        yield prefix[:-1], node


def write_html(report: dict, figures: dict[str, Path], path: Path) -> Path:
    """One HTML file with the report's numbers and every figure embedded (base64 PNG)."""
    rows = "\n".join(
        f"<tr><td>{html.escape(k)}</td><td>{html.escape(f'{v:.6g}' if isinstance(v, float) else json.dumps(v))}</td></tr>"
        for k, v in _rows(report)
    )
    imgs = []
    for name, fig in figures.items():
        if fig.suffix != ".png":
            continue
        data = base64.b64encode(fig.read_bytes()).decode("ascii")
        imgs.append(f'<h2>{html.escape(name.replace("_", " "))}</h2><img alt="{html.escape(name)}" src="data:image/png;base64,{data}">')
    defs = "\n".join(f"<li><b>{html.escape(k)}</b>: {html.escape(v)}</li>" for k, v in report.get("definitions", {}).items())
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>demol verify: {html.escape(str(report.get('device')))}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto}}table{{border-collapse:collapse}}
td{{border:1px solid #ccc;padding:2px 8px;font-family:monospace}}img{{max-width:100%}}</style></head>
<body><h1>Verification report</h1><p>Mode: {html.escape(str(report.get('mode')))}. Model: {html.escape(str(report.get('model')))}.</p>
<table>{rows}</table><ul>{defs}</ul>
{''.join(imgs)}
</body></html>
"""
    path.write_text(page, encoding="utf-8")
    return path
