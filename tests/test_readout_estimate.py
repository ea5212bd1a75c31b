"""The linear-response SNR estimate (readout/estimate.py): exact limits, its moments against
QuTiP, and the SME checker on a linear cavity with the resonator dephasing on."""

from __future__ import annotations

import numpy as np
import pytest

from demol_compiler.readout.estimate import Branch, pointer_moments, snr_estimate
from demol_compiler.readout.analysis import analyse
from demol_compiler.readout.sse import Measurement, SSEIntegrator, TimeGrid, trajectory_keys
from test_readout_helpers import TWO_PI, basis_state, small_model

KAPPA, CHI = 1.0, 0.6
DT = 0.05


def _drive(n: int, amplitude: float = 0.6) -> np.ndarray:
    t = (np.arange(n) + 0.5) * DT
    return amplitude * np.where(t < 2.0, np.sin(0.25 * np.pi * t) ** 2, 1.0) + 0j


def _branches(n: int):
    return [Branch(1.0, np.full(n, -CHI))], [Branch(1.0, np.full(n, CHI))]


def test_without_dephasing_the_estimate_is_the_white_noise_matched_filter():
    """gamma = 0: coherent pointer states, no excess noise; SNR = sqrt(2 eta kappa int |dA|^2)."""
    import jax

    jax.config.update("jax_enable_x64", True)
    n = 200
    eps = _drive(n)
    bg, be = _branches(n)
    for eta in (1.0, 0.5):
        out = snr_estimate(eps, bg, be, DT, KAPPA, 0.0, eta)
        a_g = np.asarray(pointer_moments(eps, bg[0].detuning, DT, KAPPA, 0.0)[0])
        a_e = np.asarray(pointer_moments(eps, be[0].detuning, DT, KAPPA, 0.0)[0])
        expected = np.sqrt(2.0 * eta * KAPPA * np.sum(np.abs(a_e - a_g) ** 2) * DT)
        # midpoint averaging leaves n - |A|^2 = |A_{k+1} - A_k|^2 / 4 = O(dt^2) per step
        assert float(out["snr"]) == pytest.approx(expected, rel=1e-4)
        assert float(out["white_fraction"]) == pytest.approx(1.0, abs=1e-4)
        assert expected > 1.0


def test_dephasing_lowers_the_snr_and_identical_branches_mix_to_one():
    import jax

    jax.config.update("jax_enable_x64", True)
    n = 200
    eps = _drive(n)
    bg, be = _branches(n)
    clean = float(snr_estimate(eps, bg, be, DT, KAPPA, 0.0)["snr"])
    noisy = snr_estimate(eps, bg, be, DT, KAPPA, 0.8)
    assert float(noisy["snr"]) < 0.8 * clean and float(noisy["white_fraction"]) < 0.9
    halves = [Branch(0.5, be[0].detuning), Branch(0.5, be[0].detuning)]
    assert float(snr_estimate(eps, bg, halves, DT, KAPPA, 0.8)["snr"]) == pytest.approx(float(noisy["snr"]), rel=1e-12)
    # a branch that never leaves g carries no information: the mixture's SNR drops
    mixed = [Branch(0.7, be[0].detuning), Branch(0.3, bg[0].detuning)]
    assert float(snr_estimate(eps, bg, mixed, DT, KAPPA, 0.8)["snr"]) < float(noisy["snr"])


def test_moments_match_qutip_for_a_driven_dephased_oscillator():
    """A = <a>, n = <a^dag a>, M = <a^2> of H = D n + eps a + eps* a^dag, kappa D[a],
    (gamma/2) D[n] (frame of the drive, constant eps): the closed moment equations."""
    qt = pytest.importorskip("qutip")
    detuning, gamma, eps, t_end = 0.4, 0.7, 0.5 + 0.2j, 6.0
    n_steps = int(t_end / DT)
    a_est, n_est, m_est = (np.asarray(x) for x in pointer_moments(np.full(n_steps, eps), np.full(n_steps, detuning),
                                                                  DT, KAPPA, gamma))
    a = qt.destroy(20)
    # d<a>/dt = -i D <a> - i eps* ... in our convention eps multiplies a^dag in d alpha = -i eps dt
    h = detuning * a.dag() * a + np.conj(eps) * a + eps * a.dag()
    times = np.arange(n_steps + 1) * DT
    res = qt.mesolve(h, qt.basis(20, 0), times,
                     c_ops=[np.sqrt(KAPPA) * a, np.sqrt(0.5 * gamma) * a.dag() * a], e_ops=[a, a.dag() * a, a * a],
                     options={"atol": 1e-10, "rtol": 1e-10})
    # the estimate reports each step's mean of its end points (the trapezoid of the step)
    ea, en, em = (0.5 * (np.asarray(res.expect[k])[1:] + np.asarray(res.expect[k])[:-1]) for k in range(3))
    np.testing.assert_allclose(a_est, ea, atol=2e-6)
    np.testing.assert_allclose(n_est, en.real, atol=2e-6)
    np.testing.assert_allclose(m_est, em, atol=2e-6)
    assert np.abs(en.real - np.abs(ea) ** 2).max() > 0.1  # dephasing made incoherent photons


def test_estimate_agrees_with_the_sme_on_a_dephased_linear_cavity():
    """g = 0, cavity frequency w_r + chi_s by the static qubit, resonator dephasing on: the
    SME checker's SNR (300 trajectories per state, signal weights) within its statistical
    error of the estimate. The excess noise is large here (white noise < 60 % of Var S)."""
    w_r, gamma, t_end, tau = TWO_PI * 2.0, 1.2, 8.0, 0.5
    w_d = w_r  # drive at the bare frequency, qubit shifts the cavity by -chi / +chi
    amp = 1.2

    def lab_drive(t):
        t = np.asarray(t, dtype=float)
        env = np.where(t < 2.0, np.sin(0.25 * np.pi * t) ** 2, 1.0)
        return 2.0 * amp * env * np.cos(w_d * t)

    m = small_model(n_q=2, n_r=18, omega_r=w_r, g=0.0, kappa_q=0.0, gamma_q=0.0, gamma_r=gamma, nth_q=0.0,
                    nth_r=0.0, kappa_r=KAPPA)
    extra = np.array([-CHI, CHI])[:, None] * np.arange(18)[None, :]
    grid = TimeGrid.for_window(0.0, t_end, tau, 1 / 64)
    integ = SSEIntegrator(m, grid, Measurement(eta=1.0, scheme="heterodyne"), drive_r=lab_drive, extra_diag=extra)
    n = 300
    out_g = integ.run(np.stack([basis_state(m, 0)] * n), trajectory_keys(3, np.arange(n)))
    out_e = integ.run(np.stack([basis_state(m, 1)] * n), trajectory_keys(3, np.arange(n, 2 * n)))
    st = analyse(out_g.records, out_e.records, out_g.signal, out_e.signal, weights="signal")

    n_est = int(round(t_end / DT))
    eps = _drive(n_est, amp)  # c = 2 amp env, eps = c*/2 in the frame of w_d = w_r
    bg, be = [Branch(1.0, np.full(n_est, -CHI))], [Branch(1.0, np.full(n_est, CHI))]
    est = snr_estimate(eps, bg, be, DT, KAPPA, gamma)
    snr_est = float(est["snr"])
    err = snr_est * np.sqrt(2.0 / (n * snr_est**2) + 1.0 / (4.0 * (n - 1)))
    assert float(est["white_fraction"]) < 0.6
    assert abs(st.snr - snr_est) < 3.5 * err, (st.snr, snr_est, err)
    assert abs(st.snr - snr_est) < 0.15 * snr_est


def test_stage_one_shelving_option_and_pulse():
    """Dispersive design (conditional_drive 0): shelve = 1 (default) puts an ef pi pulse of
    area pi / <f|X_q|e> on the transmon line and tunes the reset tones to the f-dressed
    resonator; shelve = 0 leaves g/e dispersive; any other value is a clear error. The pulse
    alone moves e to f (5 x 4 model). The default (conditional) design shelves too."""
    from demol_compiler.errors import PipelineError
    from demol_compiler.model.device import load_device
    from demol_compiler.model.instruction import DemolitionMeasure
    from demol_compiler.physics.spectrum import transitions
    from demol_compiler.pipeline.compiler import compile_schedule
    from demol_compiler.pulses.tones import pack_pulses
    from demol_compiler.simulation import build_model, simulate
    from demol_compiler.stages.readout_reset import shelve_tone

    dev = load_device("paper")
    tr = transitions(dev, "q0")

    def stage1(**opts):
        d = dev.model_copy(update={"pipeline": dev.pipeline.model_copy(update={"options": {"readout_reset": opts}})})
        s = compile_schedule(d, DemolitionMeasure(qubit="q0"))
        return {p.label: p for p in s.timed.blocks[0].pulses}

    on, off = stage1(conditional_drive=0.0), stage1(conditional_drive=0.0, shelve=0.0)
    assert set(stage1()) == {"shelve_ef", "CD", "CD_cancel"}
    assert on["shelve_ef"].line == "q0.xy" and on["shelve_ef"].frequency == pytest.approx(tr.ef)
    e = on["shelve_ef"].envelope
    assert e.amplitude * (e.t1 - e.t0) * tr.ef_element == pytest.approx(np.pi)
    assert on["RR_e"].frequency == pytest.approx(tr.resonator_f) and "shelve_ef" not in off
    assert off["RR_e"].frequency == pytest.approx(tr.resonator_e)
    with pytest.raises(PipelineError, match="shelve must be 0 or 1"):
        stage1(shelve=2.0)
    model = build_model(dev, "q0", (5, 4))
    pulse = shelve_tone("q0.xy", tr, 24.0)
    res = simulate(model, {"transmon": pack_pulses([(0.0, 24.0, pulse)]), "resonator": None}, "e", 24.0,
                   progress=False, observe_every=None, error_estimate=False)
    assert res.populations[0, -1, 2] > 0.94  # measured 0.948; the rest: 3.5 % e, 1.5 % g


def test_min_snr_knob_picks_measured_stage_one_designs(tmp_path):
    """Two stored Stage I records (SNR 0.5 with the better reset, 0.8 with the worse): the
    knob takes the best reset that meets min_snr, names the measured SNRs when none does,
    and says what to do when the store has no measured design."""
    from demol_compiler.calibration.store import CalibrationRecord, CalibrationStore, calibration_key
    from demol_compiler.errors import PipelineError
    from demol_compiler.model.device import load_device
    from demol_compiler.model.instruction import DemolitionMeasure
    from demol_compiler.pipeline.compiler import compile_schedule

    dev = load_device("paper")

    def with_options(**opts):
        return dev.model_copy(update={"pipeline": dev.pipeline.model_copy(update={"options": {"readout_reset": opts}})})

    store = CalibrationStore([tmp_path])
    keys = {}
    for name, opts, snr, reset in (("reset", {"shelve": 0.0}, 0.5, 0.95), ("read", {"shelve": 1.0}, 0.8, 0.90)):
        block = compile_schedule(with_options(**opts), DemolitionMeasure(qubit="q0")).timed.blocks[0]
        key = calibration_key(dev.physics_hash(), "q0", "readout_reset", {**opts, "test": name})
        store.save(CalibrationRecord(key, dev.physics_hash(), "q0", "readout_reset", block.duration, tuple(block.pulses),
                                     {"snr": snr, "resonator_reset_fidelity": {"g": reset, "e": reset}}))
        keys[name] = (key, {p.label for p in block.pulses})

    def pick(min_snr):
        s = compile_schedule(with_options(min_snr=min_snr), DemolitionMeasure(qubit="q0"), store=store)
        return s.provenance.calibration, {p.label for p in s.timed.blocks[0].pulses}

    low, high = pick(0.4), pick(0.7)
    assert f"readout_reset={keys['reset'][0][:16]}" in low[0] and low[1] == keys["reset"][1]
    assert f"readout_reset={keys['read'][0][:16]}" in high[0] and high[1] == keys["read"][1]
    assert low[1] != high[1]
    with pytest.raises(PipelineError, match=r"no measured design reaches it \(measured SNRs: 0.500, 0.800\)"):
        pick(2.0)
    with pytest.raises(PipelineError, match="no measured Stage I designs"):
        compile_schedule(with_options(min_snr=0.1), DemolitionMeasure(qubit="q0"), store=CalibrationStore([tmp_path / "none"]))


def test_conditional_displacement_cancel_tone_makes_pointers_antipodal():
    """calibration/conditional.py at 4 x 6 on a 60 ns window: with the calibrated cancel tone
    the g and f pointer states are near antipodal (mean below 15 % of their separation, and
    5x smaller than with the transmon tone alone); the cancel tone changes the
    separation (which comes from the transmon tone) by less than 10 %."""
    from demol_compiler.calibration.conditional import _pointer_mid, analytic_cancel, cancel_tone, conditional_tones
    from demol_compiler.model.device import load_device
    from demol_compiler.physics.spectrum import transitions
    from demol_compiler.simulation import build_model

    dev = load_device("paper")
    tr = transitions(dev, "q0")
    f_d, window, levels = 0.5 * (tr.resonator_g + tr.resonator_f), 60.0, (4, 6)
    kw = dict(window=window, start=0.0, amplitude=1.0, frequency=f_d, t_rise=2.0)
    amp, phase = cancel_tone(dev, "q0", 2, levels=levels, **kw)
    quick = analytic_cancel(dev, "q0", 2, amplitude=1.0, frequency=f_d)  # the uncalibrated design's tone
    assert quick[0] == pytest.approx(amp, rel=0.15) and abs(phase - quick[1]) < 0.1  # 0.110 vs 0.101, -0.015 rad
    model = build_model(dev, "q0", levels)
    cd, cc = conditional_tones("q0.xy", "q0.ro", cancel=(amp, phase), **{k: kw[k] for k in ("window", "start", "amplitude", "frequency", "t_rise")})
    t_cal = cd.envelope.t0 + 1.5 / (0.5 * dev.qubit("q0").resonator.kappa + 0.25 * dev.qubit("q0").resonator.gamma)
    bare = _pointer_mid(model, dev, "q0", [cd], [], ("g", "f"), window, f_d, t_cal)
    both = _pointer_mid(model, dev, "q0", [cd], [cc], ("g", "f"), window, f_d, t_cal)
    assert abs(both.mean()) < 0.2 * abs(bare.mean())
    assert abs(both.mean()) < 0.15 * abs(both[1] - both[0])  # 0.11 here: the two tones are not quite additive
    assert abs(both[1] - both[0]) == pytest.approx(abs(bare[1] - bare[0]), rel=0.1)  # 6 % here: nearly state-independent


def test_min_snr_knob_on_the_shipped_front():
    """The paper device's measured Stage I designs ship in the calibration store: min_snr 2
    takes the conditional-displacement readout (SNR 2.43, 200 ns), min_snr 0.6 the shelved
    dispersive one with the better resonator reset (SNR 0.71, 100 ns)."""
    from demol_compiler.calibration.store import SHIPPED_DIR, CalibrationStore
    from demol_compiler.model.device import load_device
    from demol_compiler.model.instruction import DemolitionMeasure
    from demol_compiler.pipeline.compiler import compile_schedule

    dev = load_device("paper")
    store = CalibrationStore([SHIPPED_DIR])

    def stage1(min_snr):
        d = dev.model_copy(update={"pipeline": dev.pipeline.model_copy(update={"options": {"readout_reset": {"min_snr": min_snr}}})})
        s = compile_schedule(d, DemolitionMeasure(qubit="q0"), store=store)
        return s.provenance.calibration.split(",")[0], s.timed.blocks[0]

    (key_hi, hi), (key_lo, lo) = stage1(2.0), stage1(0.6)
    assert key_hi != key_lo and key_hi.startswith("readout_reset=")
    assert hi.duration == 200.0 and {p.label for p in hi.pulses} == {"shelve_ef", "CD", "CD_cancel"}
    assert lo.duration == 100.0 and {p.label for p in lo.pulses} == {"shelve_ef", "QR", "RR_g", "RR_e"}
