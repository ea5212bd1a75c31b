"""The figures `demol verify` judges, each against the paper's number and our goal.

Paper: Mishra, Wilhelm, Machnes (2025), ../shared/reference/demolition_measurement_paper.tex:
SNR 4.45 and F_r 99.8 % from 600 SME shots (Appendix, Eq. A6 and the text after it); resonator
reset to |0> with 91 % (qubit in g) and 74 % (qubit in e) fidelity (Sec. on Stage I);
P(g) 96.2 / 97.1 / 96.3 % from g / e / e + 10 % f at the end of the protocol (Fig. "Combining
the three stages"). Our goal (the project's): SNR >= 5.2 (assignment fidelity >= 99 %) and
P(g) >= 99.5 % from all three states, in one schedule of <= 1 us.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Target", "TARGETS", "judge", "format_value", "mark", "judgement_lines"]


@dataclass(frozen=True)
class Target:
    path: tuple[str, ...]  # keys into the verify report
    label: str
    paper: float | None  # the paper's number (None: the paper gives none)
    goal: float | None  # ours
    higher_is_better: bool = True
    unit: str = ""  # '%' shows fractions as percent


TARGETS = (
    Target(("readout", "snr"), "readout SNR (eta = 1)", 4.45, 5.2),
    Target(("readout", "fidelity"), "readout fidelity F_r", 0.998, 0.998, unit="%"),
    Target(("readout", "assignment_fidelity"), "assignment fidelity F_a", None, 0.99, unit="%"),
    Target(("stages", "readout_reset", "resonator_reset_fidelity", "g"), "resonator reset, qubit in g", 0.91, 0.91, unit="%"),
    Target(("stages", "readout_reset", "resonator_reset_fidelity", "e"), "resonator reset, qubit in e", 0.74, 0.74, unit="%"),
    Target(("reset_fidelity", "g"), "P(g) at the end, from g", 0.962, 0.995, unit="%"),
    Target(("reset_fidelity", "e"), "P(g) at the end, from e", 0.971, 0.995, unit="%"),
    Target(("reset_fidelity", "e+0.1f"), "P(g) at the end, from e + 0.1 f", 0.963, 0.995, unit="%"),
    Target(("duration_ns",), "schedule length (ns)", None, 1000.0, higher_is_better=False),
    Target(("truncation_check", "max_abs_change"), "P(g) change, one more transmon level", None, 0.002,
           higher_is_better=False, unit="%"),
)


def _lookup(report: dict, path: tuple[str, ...]):
    node = report
    for key in path:
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node if isinstance(node, (int, float)) and not isinstance(node, bool) else None


def _meets(value: float, bound: float | None, higher: bool) -> bool | None:
    if bound is None:
        return None
    return value >= bound if higher else value <= bound


def judge(report: dict) -> list[dict]:
    """One row per target present in the report, readout first: value, paper, goal and whether
    each is met (None where there is no number to meet)."""
    rows = []
    for t in TARGETS:
        value = _lookup(report, t.path)
        if value is None:
            continue
        rows.append({"figure": ".".join(t.path), "label": t.label, "value": float(value), "paper": t.paper,
                     "goal": t.goal, "meets_paper": _meets(value, t.paper, t.higher_is_better),
                     "meets_goal": _meets(value, t.goal, t.higher_is_better), "unit": t.unit,
                     "higher_is_better": t.higher_is_better})
    return rows


def format_value(value: float | None, unit: str) -> str:
    if value is None:
        return "-"
    return f"{100 * value:.2f} %" if unit == "%" else f"{value:.4g}"


def mark(ok: bool | None) -> str:
    return {True: "PASS", False: "FAIL", None: "-"}[ok]


def judgement_lines(rows: list[dict]) -> list[str]:
    """Plain-text table of `judge` rows: figure, value, paper (mark), goal (mark)."""
    width = max((len(r["label"]) for r in rows), default=10)
    out = [f"{'figure':<{width}}  {'measured':>10}  {'paper':>10}        {'goal':>10}"]
    for r in rows:
        out.append(f"{r['label']:<{width}}  {format_value(r['value'], r['unit']):>10}  "
                   f"{format_value(r['paper'], r['unit']):>10} {mark(r['meets_paper']):>4}  "
                   f"{format_value(r['goal'], r['unit']):>10} {mark(r['meets_goal']):>4}")
    return out
