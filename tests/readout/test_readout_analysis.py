"""Analytic matched-filter SNR of a linear cavity with a qubit-dependent frequency, and
the analysis helpers (threshold, F_r)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import erfc

from demol_compiler.readout.analysis import analyse, best_threshold
from demol_compiler.readout.sse import SSEIntegrator
from demol_compiler.readout.sse_problem import Measurement, TimeGrid, trajectory_keys
from test_readout_helpers import TWO_PI, basis_state, small_model

CHI, KAPPA, EPS, T, TAU = 1.0, 1.0, 1.4, 12.0, 0.5
W_R = TWO_PI * 0.5
W_D = W_R + 0.5 * CHI


def drive(t):
    t = np.asarray(t, dtype=float)
    env = np.where(t < 2.0, np.sin(0.25 * np.pi * t) ** 2, 1.0)
    return EPS * env * np.cos(W_D * t)


def linear_cavity():
    """g = 0 and H_I += chi n_q n_r: the cavity frequency is w_r + chi n_q, the qubit is
    static, the pointer states are coherent. Only kappa_r is on."""
    m = small_model(n_q=2, n_r=10, omega_r=W_R, g=0.0, kappa_q=0.0, gamma_q=0.0, gamma_r=0.0, nth_q=0.0,
                    nth_r=0.0, kappa_r=KAPPA)
    extra = CHI * np.arange(2)[:, None] * np.arange(10)[None, :]
    return m, extra


def pointer_integrals(n_q: int, grid: TimeGrid) -> np.ndarray:
    """int_bin alpha(t) dt of d alpha/dt = -(i chi n_q + kappa/2) alpha - i Omega(t) e^{i w_r t}
    (exact for the linear cavity in the interaction picture, no RWA)."""

    def f(t, y):
        a = y[0] + 1j * y[1]
        da = -(1j * CHI * n_q + 0.5 * KAPPA) * a - 1j * drive(t) * np.exp(1j * W_R * t)
        return [da.real, da.imag]

    edges = grid.bin_edges()
    fine = np.linspace(edges[0], edges[-1], grid.n_bins * 200 + 1)
    sol = solve_ivp(f, (edges[0], edges[-1]), [0.0, 0.0], t_eval=fine, rtol=1e-11, atol=1e-12, method="DOP853")
    a = (sol.y[0] + 1j * sol.y[1]).reshape(-1)
    out = []
    for k in range(grid.n_bins):
        seg = a[200 * k : 200 * (k + 1) + 1]
        h = fine[1] - fine[0]
        out.append(h / 3 * (seg[0] + seg[-1] + 4 * seg[1:-1:2].sum() + 2 * seg[2:-1:2].sum()))
    return np.array(out)


def snr_error(snr: float, n: int) -> float:
    return snr * np.sqrt(2.0 / (n * snr**2) + 1.0 / (4.0 * (n - 1)))


@pytest.mark.parametrize("scheme,eta,phase", [("heterodyne", 1.0, 0.0), ("heterodyne", 0.5, 0.0), ("homodyne", 1.0, 0.3)])
def test_snr_matches_analytic_matched_filter(scheme, eta, phase):
    m, extra = linear_cavity()
    grid = TimeGrid.for_window(0.0, T, TAU, 1 / 64)
    integ = SSEIntegrator(m, grid, Measurement(eta=eta, scheme=scheme, phase=phase), drive_r=drive, extra_diag=extra)
    n = 250
    out_g = integ.run(np.stack([basis_state(m, 0)] * n), trajectory_keys(1, np.arange(n)))
    out_e = integ.run(np.stack([basis_state(m, 1)] * n), trajectory_keys(1, np.arange(n, 2 * n)))
    assert out_g.jumps.sum() == 0
    diff = pointer_integrals(1, grid) - pointer_integrals(0, grid)
    s = np.sqrt(eta * KAPPA)
    if scheme == "heterodyne":
        snr_an = np.sqrt(2.0 * np.sum(np.abs(s * diff) ** 2) / TAU)
    else:
        snr_an = np.sqrt(np.sum((2.0 * s * np.real(np.exp(-1j * phase) * diff)) ** 2) / TAU)
    # the noise-free signal integrals are the coherent-state means (pointer states)
    np.testing.assert_allclose(out_e.signal.mean(0) - out_g.signal.mean(0),
                               s * diff if scheme == "heterodyne" else 2 * s * np.real(np.exp(-1j * phase) * diff),
                               rtol=0, atol=2e-3 * np.abs(s * diff).max())
    st = analyse(out_g.records, out_e.records, out_g.signal, out_e.signal, weights="signal")
    err = snr_error(snr_an, n)
    assert abs(st.snr - snr_an) < 3.5 * err, (st.snr, snr_an, err)
    assert 1.0 < snr_an < 6.0  # a regime where the check discriminates
    # experiment-style weights from the noisy records of the other half: only a small loss
    st_rec = analyse(out_g.records, out_e.records, weights="records")
    assert st_rec.snr < snr_an + 3.5 * err and st_rec.snr > 0.75 * snr_an
    # Gaussian statistics: the histogram assignment fidelity agrees with the overlap
    fa_gauss = 1.0 - erfc(st.snr / (2.0 * np.sqrt(2.0)))
    assert abs(st.assignment_fidelity - fa_gauss) < 0.08


def test_heterodyne_snr_scales_with_sqrt_eta_analytically():
    m, extra = linear_cavity()
    grid = TimeGrid.for_window(0.0, T, TAU, 1 / 64)
    diff = pointer_integrals(1, grid) - pointer_integrals(0, grid)
    snr = [np.sqrt(2.0 * eta * KAPPA * np.sum(np.abs(diff) ** 2) / TAU) for eta in (1.0, 0.5)]
    np.testing.assert_allclose(snr[1] / snr[0], np.sqrt(0.5))


def test_best_threshold_and_fidelity_definitions():
    g = np.array([-3.0, -2.0, -1.0, 0.5])
    e = np.array([0.0, 1.0, 2.0, 3.0])
    thr, fa, peg, pge = best_threshold(g, e)
    # best cut between -1 and 0 (or 0.5 / 1): one error out of 8
    assert fa == pytest.approx(0.75) and peg + pge == pytest.approx(0.25)
    thr2, fa2, _, _ = best_threshold(-g, -e)  # e below g: orientation handled
    assert fa2 == pytest.approx(0.75)
    rng = np.random.default_rng(0)
    rec_g = rng.standard_normal((40, 5)) + 0j
    rec_e = rng.standard_normal((40, 5)) + 0j + 1.0
    st = analyse(rec_g, rec_e, weights="records")
    assert st.fidelity == pytest.approx(1.0 - erfc(st.snr / 2.0))
    assert st.s_g.shape == (40, 5) and st.weights.shape == (2, 5)
    with pytest.raises(ValueError):
        analyse(rec_g, rec_e, weights="signal")
