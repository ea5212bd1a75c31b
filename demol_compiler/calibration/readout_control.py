"""Stage I optimal control: L-BFGS-B on the linear-response SNR estimate.

The cost (paper Eq. 7 in spirit, with the readout term replaced by one that sees the
dephasing noise) is

    C_I = erfc(SNR / 2) + reset_weight * [w_g (1 - F_g) + (1 - w_g) (1 - F_e)],

SNR from `readout.estimate` (optimal filter, white + pointer noise, qubit decay as a branch
mixture, transmon-line tones through the polarisability), F_s = exp(-n_s(T) / 2) the
resonator reset of a coherent state with the branch-mean photon number n_s left at the end
of the window (sqrt(P(n_r = 0)), the figure `demol verify` reports). erfc(SNR/2) = 1 - F_r
(Eq. A6). The estimate is a linear-response model: it does not know the transmon's
nonlinear response to strong tones, so the transmon tone is bounded by `drive_max` (the
largest tone whose lab-frame response stays linear on the paper device, 2 rad/ns;
docs/readout.md), and every reported number is re-measured by the SME at 5 x 25.

Ansatz: the conditional-displacement Stage I (calibration/conditional.py: shelving pulse,
transmon tone 'CD', resonator tone 'CD_cancel') plus two active-reset tones on the
resonator line at the dressed resonator frequencies with the transmon in g and in the bright
level ('RR_g', 'RR_f'); all flat-top erf tones of Eq. (4). Free: CD amplitude, stop time and
frequency (+-5 MHz), the cancel tone's amplitude, phase and stop, and the reset tones'
amplitudes, phases, start and stop. Units: ns, GHz, rad/ns.
"""

from __future__ import annotations

from pathlib import Path

from ..conventions import TWO_PI
from ..pulses.builders import EDGE_RISES, flat_top_tone
from .costs import StageCost
from .parametrize import StageParametrization, ToneBounds

__all__ = ["DRIVE_MAX", "RESET_TONE_MAX", "initial_tones", "stage1_parametrization", "readout_estimate_cost",
           "optimise_readout"]

#: Bound (rad/ns) of the transmon tone: the estimate is linear response, valid up to here on
#: the paper device (5 x 15 scan in docs/readout.md).
DRIVE_MAX = 2.0
#: Bound (rad/ns) of the resonator reset tones (about 10x what empties a few photons in 30 ns).
RESET_TONE_MAX = 0.5
_INITIAL_RESET = 0.01  # rad/ns: small but nonzero, so the phases have a gradient


def initial_tones(conditional_pulses, transitions, resonator_line: str, window: float, *, t_rise: float,
                  reset_length: float = 40.0):
    """The conditional design's tones with CD and its cancel tone stopped `reset_length` ns
    before the end, and two weak reset tones RR_g / RR_f (at the dressed resonator frequency
    with the transmon in g / f) over the last `reset_length` ns."""
    out = []
    stop = window - reset_length
    for p in conditional_pulses:
        if p.label in ("CD", "CD_cancel"):
            start = p.envelope.t0 - EDGE_RISES * p.envelope.t_rise
            p = flat_top_tone(p.line, p.label, p.envelope.amplitude, window, p.frequency, p.envelope.t_rise,
                              start=start, stop=stop, phase=p.phase)
        out.append(p)
    start = stop - 2 * EDGE_RISES * t_rise
    for label, f in (("RR_g", transitions.resonator_g), ("RR_f", transitions.resonator_f)):
        out.append(flat_top_tone(resonator_line, label, _INITIAL_RESET, window, f, t_rise, start=start))
    return tuple(out)


def stage1_parametrization(pulses, window: float, qubit, *, drive_max: float = DRIVE_MAX) -> StageParametrization:
    """Box bounds of the ansatz (module docstring); the shelving pulse is fixed. Through a
    Purcell filter the reset tones' bound is RESET_TONE_MAX at the resonator, i.e. divided
    by |T| of each tone (`physics.filter_response`: 2.7x on paper_purcell)."""
    from ..physics.filter_response import readout_transfer

    ro = qubit.line_for("readout")[0]
    reset_max = {"RR_g": RESET_TONE_MAX, "RR_f": RESET_TONE_MAX}
    if qubit.purcell_filter is not None and qubit.readout_target == "filter":
        for p in pulses:
            if p.label in reset_max:
                reset_max[p.label] = RESET_TONE_MAX / abs(readout_transfer(qubit, p.frequency))
    bounds = {
        "shelve_ef": ToneBounds(a_max=1.0, free=()),
        "CD": ToneBounds(a_max=drive_max, df=0.005, free=("amplitude", "length", "detuning")),
        "CD_cancel": ToneBounds(a_max=0.5 * qubit.lines[ro].full_scale, free=("amplitude", "phase", "length")),
        "RR_g": ToneBounds(a_max=reset_max["RR_g"], free=("amplitude", "phase", "start", "length")),
        "RR_f": ToneBounds(a_max=reset_max["RR_f"], free=("amplitude", "phase", "start", "length")),
    }
    return StageParametrization(pulses, window, qubit, bounds)


def readout_estimate_cost(param: StageParametrization, phys, *, transmon_line: str, resonator_line: str,
                          dt: float = 0.5, w_g: float = 0.5, reset_weight: float = 1.0, eta: float = 1.0,
                          decay_bins: int = 12, gains: dict[str, float] | None = None) -> StageCost:
    """C_I of the module docstring as a function of the coordinates x (jax-differentiable), on the
    chip `phys`; `gains`: factors on the lines' amplitudes (a robust ensemble's member, default 1)."""
    from jax.scipy.special import erfc

    from ..jax64 import jax, jnp
    from ..readout.estimate import midpoint_grid, readout_branches, resonator_frame_drive, shelve_time, snr_estimate

    tau = midpoint_grid(param.duration, dt)
    t_switch = shelve_time(param.initial)
    on_xy = [p for p in param.initial if p.line == transmon_line]  # the rows of param.packed(x, transmon_line)
    transmon_rows = [k for k, p in enumerate(on_xy) if p.label != "shelve_ef"]

    gains = {line: g for line, g in (gains or {}).items() if g != 1.0}
    amplitude_column = jnp.zeros(9).at[2].set(1.0)  # pulses.tones.PACKED_FIELDS: the amplitude

    def packed(x, line):
        rows = param.packed(x, line, xp=jnp)
        if line not in gains:  # the nominal chip's lines: no scaling in the traced cost
            return rows
        return rows * (1.0 + (gains[line] - 1.0) * amplitude_column)

    def figures(x):
        eps = resonator_frame_drive(tau, packed(x, resonator_line), phys.w_r, xp=jnp)
        xy = packed(x, transmon_line)
        # (frequency GHz from the packed omega column, its drive): polarisability at the moving frequency
        transmon = [(xy[k, 6] / TWO_PI, resonator_frame_drive(tau, xy[k:k + 1], phys.w_r, xp=jnp))
                    for k in transmon_rows]
        bg, be = readout_branches(phys, tau, eps, transmon, t_switch, decay_bins=decay_bins)
        out = snr_estimate(eps, bg, be, dt, phys.kappa, phys.gamma, eta, filter=phys.link)
        f_g = jnp.exp(-0.5 * out["mean_final_photons_g"])
        f_e = jnp.exp(-0.5 * out["mean_final_photons_e"])
        cost = erfc(0.5 * out["snr"]) + reset_weight * (w_g * (1.0 - f_g) + (1.0 - w_g) * (1.0 - f_e))
        return cost, out["snr"], f_g, f_e, out["peak_photons"]

    def fn(x):
        return figures(x)[0]

    figures_jit = jax.jit(figures)  # traced once for every describe() call

    def describe(x):
        cost, snr, f_g, f_e, peak = (float(v) for v in figures_jit(jnp.asarray(x)))
        return {"cost": cost, "snr_estimate": snr, "resonator_reset_estimate_g": f_g,
                "resonator_reset_estimate_e": f_e, "peak_photons_estimate": peak}

    return StageCost(fn, param, None, dt, describe)


def optimise_readout(device, qubit: str, pulses, window: float, *, w_g: float = 0.5, reset_weight: float = 1.0,
                     drive_max: float = DRIVE_MAX, maxiter: int = 80, seed: int = 0, jitter: float = 0.0,
                     checkpoint: Path | None = None, progress: bool = True, dt: float = 0.5, decay_bins: int = 12,
                     drift_window=None):
    """L-BFGS-B of C_I from the tones `pulses` (e.g. `initial_tones`): (pulses, figures). With a
    `drift_window` (`ensemble.DriftWindow`), of the mean C_I over its members (`costs.ensemble_cost`:
    each member's chip and line gains); the figures then hold each member's."""
    from ..jax64 import jax
    from ..readout.estimate import ReadoutPhysics
    from .costs import ensemble_cost
    from .optimize import optimise

    jax.config.update("jax_enable_x64", True)
    q = device.qubit(qubit)
    param = stage1_parametrization(pulses, window, q, drive_max=drive_max)
    lines = {"transmon_line": q.line_for("transmon")[0], "resonator_line": q.line_for("readout")[0]}
    options = dict(dt=dt, w_g=w_g, reset_weight=reset_weight, decay_bins=decay_bins, **lines)
    if drift_window is None:
        cost = readout_estimate_cost(param, ReadoutPhysics.of(device, qubit), **options)
    else:
        members = drift_window.members(tuple(lines.values()))
        cost = ensemble_cost([readout_estimate_cost(param, ReadoutPhysics.of(m.device(device, qubit), qubit),
                                                    gains={ln: m.gain(ln) for ln in lines.values()}, **options)
                              for m in members], [m.label for m in members])
    start = cost.describe(param.x0())
    res = optimise(cost, maxiter=maxiter, seed=seed, jitter=jitter, checkpoint=checkpoint, progress=progress,
                   name="readout_reset")
    end = cost.describe(res.x)
    info = {"optimiser": "L-BFGS-B on the SNR estimate (calibration/readout_control.py)", "initial": start,
            "start_cost": res.initial_cost, "final": end, "iterations": res.iterations, "evaluations": res.evaluations,
            "wall_time_s": res.wall_time, "message": res.message, "w_g": w_g, "reset_weight": reset_weight,
            "drive_max": drive_max, "seed": seed, "jitter": jitter, "dt": dt, "decay_bins": decay_bins,
            "history": res.history}
    if drift_window is not None:
        info["robust"] = {"window": drift_window.key(), "window_text": drift_window.describe(),
                          "members": [m.label for m in members]}
    return param.events(res.x), info
