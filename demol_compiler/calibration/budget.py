"""The duration budget: the windows of the protocol's slots (Stage I, gap1, Stage II, gap2,
Stage III), chosen before any stage is designed, so that the whole protocol fits the budget.

Unconstrained, every window is a multiple of the device's tau_r = 2 pi / kappa_r (kappa_r the
dressed resonator linewidth, `physics.linewidths`): `DEFAULT_TAU_R`, 10 tau_r in all (1000 ns on
the paper device). A slower resonator, or a weaker coupling that caps the sideband couplings,
makes these windows too long or too slow. When the free windows (those the user did not set)
would exceed the budget, `plan_windows` re-optimises the sideband part under the budget:

- Stage I and gap1 keep their windows: they are the readout and its ring-down, whose trade
  against the reset the chain models below cannot see (the readout front is docs/readout.md);
- Stage II, gap2 and Stage III share what is left, minimising the predicted residual
      r_II(T_II) + r_III(T_III) + exp(-kappa_r t_gap2) r_III,g1(T_III)
  from the effective chain models of `design` (the same models that choose the couplings):
  r_II the |f,0> population Stage II leaves, r_III the |e,0> population Stage III leaves, and
  r_III,g1 what Stage III leaves of the photon Stage II emitted that gap2 did not let decay (the
  swap tone pulls |g,1> back into the chain). The couplings are capped as the designs cap them:
  G_MAX_FRACTION x kappa_r, and the Schrieffer-Wolff coupling of the strongest converged tone
  E_MAX_CONVERGED. No window grows beyond its unconstrained value.

The plan keeps the unconstrained windows bit for bit when they fit (the paper device), reports
each slot's predicted figure at the budget against unconstrained, and raises a PipelineError,
before any calibration, when even the shortest windows (the ramps of a flat-top tone, empty gaps)
cannot fit. Units: ns, rad/ns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..conventions import TWO_PI
from ..errors import PipelineError
from ..model.device import DeviceSpec
from ..physics.linewidths import resonator_linewidth
from ..physics.sideband import effective_sideband_coupling
from ..pulses.builders import EDGE_RISES
from .chain_model import chain_residual, lambda_couplings, swap_coupling
from .design import E_MAX_CONVERGED, G_MAX_FRACTION, effective_length

__all__ = ["SLOTS", "STAGE_SLOTS", "DEFAULT_TAU_R", "DEFAULT_BUDGET", "DEFAULT_T_RISE", "WindowPlan", "plan_windows",
           "sideband_coupling_cap", "slot_figures", "slot_windows", "gap_window"]

#: The protocol's slots in schedule order; the stages among them (the others are gaps).
SLOTS = ("readout_reset", "gap1", "leakage_removal", "gap2", "qubit_reset")
STAGE_SLOTS = ("readout_reset", "leakage_removal", "qubit_reset")
#: Unconstrained windows in units of tau_r = 2 pi / kappa_r: Stage I 2 (1 for the dispersive
#: readout), the paper's 0.5 for gap1, 2 for Stage II, 1 for gap2 (the paper: 2) and 4.5 for Stage
#: III (the paper: 4). Stage III: 500 ns measured better from |e> than 400 ns (98.8 -> 99.1 %,
#: 5 x 10) at equal protocol length (gap2 100 ns instead of 200 ns); 450 ns since Stage I grew to
#: 200 ns for its conditional-displacement readout, so that the protocol stays 1.0 us (5 x 25
#: verify: P(g) from e 98.68 % with that Stage I). docs/calibration.md.
DEFAULT_TAU_R = {"readout_reset": 2.0, "gap1": 0.5, "leakage_removal": 2.0, "gap2": 1.0, "qubit_reset": 4.5}
DISPERSIVE_READOUT_TAU_R = 1.0
#: The design's budget (ns) when the spec and the command line give none: the goal of one
#: schedule of at most 1 us. The instruction's max_duration (default 1100 ns) stays the hard
#: bound of the legalised schedule; the budget used is the smaller of the two.
DEFAULT_BUDGET = 1000.0
DEFAULT_T_RISE = 4.0  # ns, the stages' default erf ramp
#: Planned windows are whole multiples of this (ns).
WINDOW_STEP = 1.0
#: Windows at which each sideband stage's chain model is solved; log-linear in between.
GRID_POINTS = 9
PLAN_XATOL = 1e-5  # rad/ns: the couplings the plan's chain models find (the designs refine them)
_FREE = ("leakage_removal", "gap2", "qubit_reset")


@dataclass(frozen=True)
class WindowPlan:
    """The slots' windows (ns) and what the budget cost. `unconstrained`: the windows without a
    budget; `fixed`: the slots whose window the user set (or that the plan does not move);
    figures / figures_unconstrained: each re-planned slot's predicted residual (population) at the
    plan and unconstrained (`slot_figures`); empty when the plan kept the unconstrained windows."""

    windows: dict[str, float]
    unconstrained: dict[str, float]
    budget: float
    fixed: tuple[str, ...] = ()
    replanned: bool = False
    figures: dict[str, float] = field(default_factory=dict)
    figures_unconstrained: dict[str, float] = field(default_factory=dict)

    @property
    def total(self) -> float:
        return float(sum(self.windows.values()))

    def summary(self) -> str:
        """Lines saying what the budget changed (empty when nothing)."""
        if not self.replanned:
            return ""
        unc = sum(self.unconstrained.values())
        lines = [f"the unconstrained windows take {unc:.6g} ns, more than the {self.budget:.6g} ns budget: "
                 "Stage II, gap2 and Stage III re-planned (predicted residual from the chain models, at the budget "
                 "vs unconstrained):"]
        for slot in SLOTS:
            if slot not in self.windows:
                continue
            text = f"  {slot:16s} {self.windows[slot]:8.6g} ns (unconstrained {self.unconstrained[slot]:.6g} ns)"
            if slot in self.figures:
                text += f"  residual {self.figures[slot]:.3e} (unconstrained {self.figures_unconstrained[slot]:.3e})"
            lines.append(text)
        return "\n".join(lines)


def sideband_coupling_cap(device: DeviceSpec, qubit: str) -> float:
    """The strongest f0-g1 sideband coupling (rad/ns) the designs use: G_MAX_FRACTION x kappa_r,
    or the Schrieffer-Wolff coupling of an E_MAX_CONVERGED tone where that is weaker."""
    q = device.qubit(qubit)
    tone = abs(effective_sideband_coupling(q.g, q.transmon.delta, q.transmon.omega - q.resonator.omega,
                                           E_MAX_CONVERGED))
    return min(G_MAX_FRACTION * resonator_linewidth(q), tone)


def slot_figures(device: DeviceSpec, qubit: str, windows: dict[str, float], t_rise: float = DEFAULT_T_RISE,
                 g_max: float | None = None) -> dict[str, float]:
    """Predicted residuals of the sideband slots at `windows` (ns): 'leakage_removal' r_II,
    'qubit_reset' r_III, 'gap2' exp(-kappa t_gap2) r_III,g1 (module docstring)."""
    q = device.qubit(qubit)
    kappa, gamma = resonator_linewidth(q), q.resonator.gamma
    g_max = sideband_coupling_cap(device, qubit) if g_max is None else g_max
    out = {}
    if "leakage_removal" in windows:
        out["leakage_removal"] = _chain_figures("leakage_removal", windows["leakage_removal"], kappa, gamma, g_max,
                                                t_rise)[0]
    if "qubit_reset" in windows:
        residual, from_g1, _ = _chain_figures("qubit_reset", windows["qubit_reset"], kappa, gamma, g_max, t_rise)
        out["qubit_reset"] = residual
        if "gap2" in windows:
            out["gap2"] = math.exp(-kappa * windows["gap2"]) * from_g1
    return out


def _chain_figures(slot: str, window: float, kappa: float, gamma: float, g_max: float, t_rise: float,
                   starts=None, xatol: float = 1e-7) -> tuple[float, float, tuple[float, float] | None]:
    """(residual, residual from |g,1>, couplings) of a sideband slot's chain model at `window` (ns):
    Stage II's |f,0> left (no |g,1> term, no couplings returned), or Stage III's |e,0> left and
    what it leaves of a photon at its start, with its (c1, g~). starts, xatol: of Stage III's
    coupling search (`design.lambda_couplings`)."""
    flat = effective_length(window, t_rise)
    if slot == "leakage_removal":
        return swap_coupling(kappa, flat, g_max, gamma)[1], 0.0, None
    c1, g, residual = lambda_couplings(kappa, flat, g_max, gamma, starts=starts, xatol=xatol)
    return residual, chain_residual([c1, g], kappa, 0.5 * gamma, flat, start=2), (c1, g)


def _floor(slot: str, t_rise: float) -> float:
    """The shortest window of a slot (ns): a flat-top tone's two ramps, or an empty gap."""
    return 0.0 if slot.startswith("gap") else 2.0 * EDGE_RISES * t_rise


def plan_windows(device: DeviceSpec, qubit: str, defaults: dict[str, float], fixed: dict[str, float],
                 budget: float, t_rise: float = DEFAULT_T_RISE) -> WindowPlan:
    """Windows (ns) for the active slots: `defaults` the unconstrained window of every active
    slot the user left free, `fixed` those the user set. Keeps the defaults when everything fits
    `budget`; else re-plans the free sideband slots (module docstring)."""
    unconstrained = {s: (fixed[s] if s in fixed else defaults[s]) for s in SLOTS if s in fixed or s in defaults}
    total = sum(unconstrained.values())
    if total <= budget * (1.0 + 1e-12):
        return WindowPlan(windows=dict(unconstrained), unconstrained=unconstrained, budget=budget,
                          fixed=tuple(s for s in SLOTS if s in fixed))
    free = [s for s in _FREE if s in defaults]
    held = {s: w for s, w in unconstrained.items() if s not in free}
    room = budget - sum(held.values())
    floors = {s: _floor(s, t_rise) for s in free}
    if room < sum(floors.values()) - 1e-9 or not free:
        parts = ", ".join(f"{s} {w:.6g} ns" for s, w in unconstrained.items())
        raise PipelineError(
            f"no design fits the {budget:.6g} ns budget: the windows the plan cannot shorten take "
            f"{sum(held.values()):.6g} ns ({', '.join(held) or 'none'}) and the shortest sideband stages "
            f"{sum(floors.values()):.6g} ns (unconstrained: {parts}). Raise the budget (--budget, at most "
            "--max-duration), or shorten the stages you set (--option STAGE.duration=NS)")
    plan = _optimise(device, qubit, free, floors, {s: defaults[s] for s in free}, room, t_rise,
                     held.get("gap2", 0.0))
    windows = {s: plan.get(s, unconstrained[s]) for s in unconstrained}
    g_max = sideband_coupling_cap(device, qubit)
    return WindowPlan(windows=windows, unconstrained=unconstrained, budget=budget,
                      fixed=tuple(s for s in SLOTS if s in held), replanned=True,
                      figures=slot_figures(device, qubit, windows, t_rise, g_max),
                      figures_unconstrained=slot_figures(device, qubit, unconstrained, t_rise, g_max))


def _optimise(device, qubit, free, floors, ceilings, room, t_rise, gap2_held: float) -> dict[str, float]:
    """The free slots' windows (whole WINDOW_STEP ns) that minimise the predicted residual with
    sum <= room: each stage's residual on a grid of its own window, interpolated in log, then an
    exhaustive search over the stage windows (gap2 takes the rest, up to its ceiling, when it is
    free; else its held window, 0 when it is disabled)."""
    q = device.qubit(qubit)
    kappa, gamma = resonator_linewidth(q), q.resonator.gamma
    g_max = sideband_coupling_cap(device, qubit)
    stages = [s for s in free if s != "gap2"]
    grids = {}
    for s in stages:
        lo, hi = floors[s], min(ceilings[s], room)
        coarse = np.linspace(lo, hi, GRID_POINTS) if hi > lo else np.array([lo])
        values = []
        start = None  # each window's optimum starts the next one's search (longest first)
        for w in coarse[::-1]:
            r, from_g1, couplings = _chain_figures(s, w, kappa, gamma, g_max, t_rise, starts=start, xatol=PLAN_XATOL)
            start = None if couplings is None else [couplings]
            values.append((r, from_g1))
        grids[s] = (coarse, np.log(np.maximum(np.array(values[::-1]), 1e-300)))

    def residual(s, w):
        x, logs = grids[s]
        if x.size == 1:
            return np.exp(logs[0])
        return np.exp([np.interp(w, x, logs[:, k]) for k in range(2)])

    def steps(s):
        lo, hi = floors[s], min(ceilings[s], room)
        start = math.ceil(lo / WINDOW_STEP) * WINDOW_STEP
        return np.arange(start, hi + 1e-9, WINDOW_STEP) if hi >= start else np.array([lo])

    best, best_cost = None, math.inf
    choices_ii = steps("leakage_removal") if "leakage_removal" in stages else [0.0]
    choices_iii = steps("qubit_reset") if "qubit_reset" in stages else [0.0]
    r_ii = {w: residual("leakage_removal", w)[0] for w in choices_ii} if "leakage_removal" in stages else {0.0: 0.0}
    r_iii = {w: residual("qubit_reset", w) for w in choices_iii} if "qubit_reset" in stages else {0.0: (0.0, 0.0)}
    for w2 in choices_ii:
        for w3 in choices_iii:
            rest = room - w2 - w3
            if rest < -1e-9:
                break
            gap = min(math.floor(rest / WINDOW_STEP + 1e-9) * WINDOW_STEP, ceilings.get("gap2", 0.0)) \
                if "gap2" in free else gap2_held
            cost = r_ii[w2] + r_iii[w3][0] + math.exp(-kappa * gap) * r_iii[w3][1]
            if cost < best_cost:
                best_cost, best = cost, (w2, gap, w3)
    plan = {}
    for s, w in zip(("leakage_removal", "gap2", "qubit_reset"), best):
        if s in free:
            plan[s] = float(w)
    return plan


def gap_window(kappa: float, slot: str, opts: dict) -> tuple[float, bool]:
    """(window (ns), set by the user) of gap `slot` from its options: `duration`; else, with
    `residual_photons` and `target_photons`, the decay time ln(n_residual / n_target) / kappa_r;
    else `tau_r_multiple` (default DEFAULT_TAU_R) x tau_r (the only case the plan may move)."""
    if "duration" in opts:
        value = _number(opts, slot, "duration")
        if value < 0.0:
            raise _option_error(slot, f"option {slot}.duration must be >= 0 ns, got {value}")
        return round(value, 9), True
    if "residual_photons" in opts or "target_photons" in opts:
        n0, n1 = _number(opts, slot, "residual_photons", 0.0), _number(opts, slot, "target_photons", 0.0)
        if not (n0 > 0.0 and n1 > 0.0):
            raise _option_error(slot, f"option {slot}: residual_photons and target_photons must both be > 0")
        return round(max(0.0, math.log(n0 / n1) / kappa), 9), True
    value = _number(opts, slot, "tau_r_multiple", DEFAULT_TAU_R[slot]) * TWO_PI / kappa
    if value < 0.0:
        raise _option_error(slot, f"option {slot}.tau_r_multiple must be >= 0, got {value / TWO_PI * kappa:g}")
    return round(value, 9), False  # drop float noise of 2 pi / kappa (e.g. 49.99999999999999)


def _option_error(slot: str, text: str) -> PipelineError:
    """A PipelineError about an option of `slot`, which it carries as .slot (the host names the
    pass and its plugin in front)."""
    exc = PipelineError(text)
    exc.slot = slot
    return exc


def _number(opts: dict, slot: str, name: str, default: float | None = None) -> float:
    value = opts.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _option_error(slot, f"option {slot}.{name} must be a number, got {value!r}")
    return float(value)


def slot_windows(device: DeviceSpec, qubit: str, slots, options: dict[str, dict]) -> tuple[dict, dict]:
    """(defaults, fixed): the unconstrained window (ns) of every active slot in `slots` that the
    user left free, and the window of those the user set, from the stage options."""
    kappa = resonator_linewidth(device.qubit(qubit))
    defaults, fixed = {}, {}
    for slot in SLOTS:
        if slot not in slots:
            continue
        opts = options.get(slot, {})
        if slot.startswith("gap"):
            value, user = gap_window(kappa, slot, opts)
        elif "duration" in opts:
            value, user = _number(opts, slot, "duration"), True
        else:
            multiple = DEFAULT_TAU_R[slot]
            if slot == "readout_reset" and _number(opts, slot, "conditional_drive", 1.0) <= 0.0:
                multiple = DISPERSIVE_READOUT_TAU_R
            value, user = round(multiple * 2.0 * math.pi / kappa, 9), False
        (fixed if user else defaults)[slot] = value
    return defaults, fixed
