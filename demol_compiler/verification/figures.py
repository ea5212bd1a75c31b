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
            if k in ("definitions", "judgement"):
                continue
            yield from _rows(v, f"{prefix}{k}.")
    else:
        yield prefix[:-1], node


_MARK_STYLE = {True: ("PASS", "#1a7f37", "#dafbe1"), False: ("FAIL", "#cf222e", "#ffebe9"), None: ("-", "#57606a", "#ffffff")}


def _judgement_table(rows: list[dict]) -> str:
    """The figures that matter, readout first, each with the paper's number and our goal and a
    coloured PASS / FAIL mark."""
    from .targets import format_value

    def cell(ok):
        text, fg, bg = _MARK_STYLE[ok]
        return f'<td style="color:{fg};background:{bg};font-weight:bold">{text}</td>'

    body = "\n".join(
        f"<tr><td>{html.escape(r['label'])}</td><td><b>{html.escape(format_value(r['value'], r['unit']))}</b></td>"
        f"<td>{html.escape(format_value(r['paper'], r['unit']))}</td>{cell(r['meets_paper'])}"
        f"<td>{html.escape(format_value(r['goal'], r['unit']))}</td>{cell(r['meets_goal'])}</tr>"
        for r in rows)
    verdict_ok = all(r["meets_paper"] is not False for r in rows)
    verdict = ("every figure reaches the paper's number" if verdict_ok else
               "FAILS the paper's number on: " + ", ".join(r["label"] for r in rows if r["meets_paper"] is False))
    return (f'<p class="verdict" style="font-size:1.2em"><b>Verdict:</b> {html.escape(verdict)}.</p>'
            "<table><tr><th>figure</th><th>measured</th><th>paper</th><th></th><th>our goal</th><th></th></tr>"
            f"{body}</table>")


def write_html(report: dict, figures: dict[str, Path], path: Path) -> Path:
    """One HTML file: the judged figures first (targets and marks), then every number of the
    report and every figure embedded (base64 PNG)."""
    judged = _judgement_table(report.get("judgement", []))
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
td,th{{border:1px solid #ccc;padding:2px 8px;font-family:monospace}}img{{max-width:100%}}</style></head>
<body><h1>Verification report</h1><p>Mode: {html.escape(str(report.get('mode')))}. Model: {html.escape(str(report.get('model')))}.</p>
{judged}
<h2>All numbers</h2>
<table>{rows}</table><ul>{defs}</ul>
{''.join(imgs)}
</body></html>
"""
    path.write_text(page, encoding="utf-8")
    return path
