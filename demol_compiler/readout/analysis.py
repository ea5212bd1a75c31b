"""Single-shot analysis of demodulated records (Appendix A; Bultink et al. 2018).

Records are per-bin integrals r_k = int_bin dJ of the complex record I + iQ (bins of
width tau). Optimal weights w(t) = <I_e - I_g> + i <Q_e - Q_g> (trajectory means);
integrated signal S(t_k) = sum_{j <= k} Re(conj(w_j) r_j) = sum (w_I dI + w_Q dQ).
Weights are estimated with 2-fold cross-fitting: the shots of each state are split into
two halves and every shot is integrated with the weights estimated from the other half,
so no shot's noise enters its own weights (using the same shots biases the SNR upward).
`weights="signal"` (default) estimates the trajectory mean from the noise-free part of
the simulated records, sqrt(eta kappa) <a_r> (its expectation is the same mean record,
with far less variance than the white-noise records; only a simulation has it);
`weights="records"` uses the noisy records like an experiment would.
SNR = |<S_e> - <S_g>| / ((sd S_e + sd S_g) / 2) (the noise is the average of the two
states' standard deviations, ddof=1, as the paper states); F_r = 1 - erfc(SNR / 2)
(paper Eq. A6). The assignment fidelity from the histograms is
F_a = 1 - P(e|g) - P(g|e) at the threshold that maximises it (Gambetta et al. 2007).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import erfc

__all__ = ["ReadoutStatistics", "optimal_weights", "integrate", "analyse", "best_threshold", "snr_of"]

WEIGHT_MODES = ("signal", "records")


def optimal_weights(mean_e: np.ndarray, mean_g: np.ndarray) -> np.ndarray:
    """w = <e> - <g> per bin (complex: w_I + i w_Q), from per-bin means."""
    return np.asarray(mean_e) - np.asarray(mean_g)


def integrate(records: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """S(t_k) for records (shots, bins) and weights (bins,) or (shots, bins)."""
    return np.cumsum(np.real(np.conj(weights) * records), axis=-1)


def snr_of(s_g: np.ndarray, s_e: np.ndarray) -> float:
    noise = 0.5 * (np.std(s_g, ddof=1) + np.std(s_e, ddof=1))
    return float(abs(np.mean(s_e) - np.mean(s_g)) / noise)


def best_threshold(s_g: np.ndarray, s_e: np.ndarray) -> tuple[float, float, float, float]:
    """(threshold, F_a, P(e|g), P(g|e)) maximising F_a = 1 - P(e|g) - P(g|e), with
    'e' assigned above the threshold when <S_e> > <S_g> (below otherwise)."""
    sign = 1.0 if np.mean(s_e) >= np.mean(s_g) else -1.0
    g, e = np.sort(sign * s_g), np.sort(sign * s_e)
    cand = np.concatenate([g, e])
    cand = np.unique(cand)
    mids = np.concatenate([[cand[0] - 1.0], 0.5 * (cand[1:] + cand[:-1]), [cand[-1] + 1.0]])
    p_eg = 1.0 - np.searchsorted(g, mids, side="right") / g.size  # g shots above threshold
    p_ge = np.searchsorted(e, mids, side="right") / e.size  # e shots at or below
    fa = 1.0 - p_eg - p_ge
    k = int(np.argmax(fa))
    return float(sign * mids[k]), float(fa[k]), float(p_eg[k]), float(p_ge[k])


@dataclass(frozen=True, eq=False)
class ReadoutStatistics:
    """S_g, S_e: (shots, bins) integrated signals; weights: (2, bins) complex weights of
    the two folds; the scalar figures at the end of the window."""

    s_g: np.ndarray
    s_e: np.ndarray
    weights: np.ndarray
    snr: float
    fidelity: float
    assignment_fidelity: float
    threshold: float
    p_e_given_g: float
    p_g_given_e: float
    snr_trace: np.ndarray


def analyse(
    rec_g: np.ndarray,
    rec_e: np.ndarray,
    sig_g: np.ndarray | None = None,
    sig_e: np.ndarray | None = None,
    *,
    weights: str = "signal",
    cross_fit: bool = True,
) -> ReadoutStatistics:
    """Integrated signals, SNR, F_r and assignment fidelity from per-bin record integrals
    rec_* (shots, bins) and, for weights="signal", their noise-free parts sig_*."""
    if weights not in WEIGHT_MODES:
        raise ValueError(f"weights must be one of {WEIGHT_MODES}, got {weights!r}")
    src_g, src_e = (sig_g, sig_e) if weights == "signal" else (rec_g, rec_e)
    if src_g is None or src_e is None:
        raise ValueError("weights='signal' needs the noise-free signals sig_g, sig_e")
    ng, ne = rec_g.shape[0], rec_e.shape[0]
    if cross_fit:
        if min(ng, ne) < 4:
            raise ValueError("cross-fitting needs at least 4 shots per state")
        fold_g = np.arange(ng) % 2
        fold_e = np.arange(ne) % 2
        w = np.stack(
            [
                optimal_weights(src_e[fold_e != f].mean(0), src_g[fold_g != f].mean(0))
                for f in (0, 1)
            ]
        )
        s_g = integrate(rec_g, w[fold_g])
        s_e = integrate(rec_e, w[fold_e])
    else:
        w1 = optimal_weights(src_e.mean(0), src_g.mean(0))
        w = np.stack([w1, w1])
        s_g, s_e = integrate(rec_g, w1), integrate(rec_e, w1)
    snr = snr_of(s_g[:, -1], s_e[:, -1])
    trace = np.array([snr_of(s_g[:, k], s_e[:, k]) for k in range(s_g.shape[1])])
    thr, fa, peg, pge = best_threshold(s_g[:, -1], s_e[:, -1])
    return ReadoutStatistics(
        s_g=s_g,
        s_e=s_e,
        weights=w,
        snr=snr,
        fidelity=float(1.0 - erfc(snr / 2.0)),
        assignment_fidelity=fa,
        threshold=thr,
        p_e_given_g=peg,
        p_g_given_e=pge,
        snr_trace=trace,
    )
