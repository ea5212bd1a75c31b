"""The three-mode model (Purcell filter) and low-frequency dephasing: against an independent
QuTiP model built from the spec's numbers, the general right-hand side against the structured
one on the paper model, and the physics the noise kinds promise."""

import math

import numpy as np
import pytest

from demol_compiler.model.device import load_device
from demol_compiler.physics.linewidths import decay_rates
from demol_compiler.physics.operators import build_model, collapse_operators, lab_hamiltonian_parts
from demol_compiler.simulation import parse_initial, simulate, trace_distance
from demol_compiler.simulation.backends import numba_available, resolve_backend

qutip = pytest.importorskip("qutip")

from test_sim_qutip import packed_coefficient  # noqa: E402  (plain-math tone envelopes; tests/simulation is on the path)

TWO_PI = 2.0 * math.pi
LEVELS = (3, 5, 3)
# rows: start, duration, amplitude, t0, t1, t_rise, omega, phase, drag (rad/ns, ns)
READOUT_ON_FILTER = np.array([[0.0, 1e3, 0.4, 0.2, 900.0, 0.2, TWO_PI * 6.008, 0.0, 0.0]])
CD_TONE = np.array([[0.0, 1e3, 0.6, 0.2, 900.0, 0.2, TWO_PI * 6.0, 0.4, 0.0]])
SIDEBAND = np.array([[0.0, 1e3, 3.0, 0.3, 900.0, 0.2, TWO_PI * 9.4, 0.3, 0.05]])


def independent_qutip_model(device, qubit, levels, nth):
    """H_drift, X_q, X_f and collapse operators from the spec alone (QuTiP's own operators)."""
    q = device.qubit(qubit)
    nq, nr, nf = levels
    aq = qutip.tensor(qutip.destroy(nq), qutip.qeye(nr), qutip.qeye(nf))
    ar = qutip.tensor(qutip.qeye(nq), qutip.destroy(nr), qutip.qeye(nf))
    af = qutip.tensor(qutip.qeye(nq), qutip.qeye(nr), qutip.destroy(nf))
    wq, delta, wr = TWO_PI * q.transmon.frequency, TWO_PI * q.transmon.anharmonicity, TWO_PI * q.resonator.frequency
    g, filt = TWO_PI * q.coupling, q.purcell_filter
    wf, kf, j = TWO_PI * filt.frequency, TWO_PI * filt.decay_rate, TWO_PI * filt.coupling
    h = (wq * aq.dag() * aq + 0.5 * delta * aq.dag() * aq.dag() * aq * aq + wr * ar.dag() * ar
         + g * (aq + aq.dag()) * (ar + ar.dag()) + wf * af.dag() * af + j * (ar + ar.dag()) * (af + af.dag()))
    # low-frequency resonator dephasing: diagonal in the dressed basis of the transmon-resonator pair
    bq, br = qutip.tensor(qutip.destroy(nq), qutip.qeye(nr)), qutip.tensor(qutip.qeye(nq), qutip.destroy(nr))
    pair = (wq * bq.dag() * bq + 0.5 * delta * bq.dag() * bq.dag() * bq * bq + wr * br.dag() * br
            + g * (bq + bq.dag()) * (br + br.dag()))
    _, states = pair.eigenstates()
    number = br.dag() * br
    lf = sum(qutip.expect(number, k) * k * k.dag() for k in states)
    kq, gq = TWO_PI * q.transmon.decay_rate, TWO_PI * q.transmon.dephasing_rate
    gr = TWO_PI * q.resonator.dephasing_rate
    nth_q, nth_r, nth_f = nth
    c_ops = [math.sqrt(kq * (1 + nth_q)) * aq, math.sqrt(0.5 * gq) * aq.dag() * aq, math.sqrt(kq * nth_q) * aq.dag(),
             math.sqrt(0.5 * gr) * qutip.tensor(lf, qutip.qeye(nf)),
             math.sqrt(kf * (1 + nth_f)) * af, math.sqrt(kf * nth_f) * af.dag()]
    return h, aq + aq.dag(), af + af.dag(), c_ops


@pytest.fixture(scope="module")
def purcell():
    return load_device("paper_purcell")


@pytest.mark.parametrize("window", ["readout", "sideband"])
def test_filter_model_matches_an_independent_qutip_model(purcell, window):
    nth = (0.01, 0.02, 0.03)  # thermal partners switched on, so every channel is compared
    model = build_model(purcell, "q0", LEVELS).replace(nth_q=nth[0], nth_r=nth[1], nth_f=nth[2])
    drive_q, drive_ro = (CD_TONE, READOUT_ON_FILTER) if window == "readout" else (SIDEBAND, READOUT_ON_FILTER)
    t_stop = 2.0
    ours = simulate(model, {"transmon": drive_q, "resonator": drive_ro}, "e+0.1f", t_stop, observe_every=None,
                    progress=False, backend="jax")
    h, xq, xf, c_ops = independent_qutip_model(purcell, "q0", LEVELS, nth)
    rho0 = qutip.Qobj(parse_initial("e+0.1f", model), dims=h.dims)
    opts = {"method": "vern7", "rtol": 1e-9, "atol": 1e-11, "nsteps": 10**7, "progress_bar": False}
    ref = qutip.mesolve([h, [xq, packed_coefficient(drive_q)], [xf, packed_coefficient(drive_ro)]], rho0,
                        [0.0, t_stop], c_ops, options=opts).final_state.full()
    dist = trace_distance(ours.final_rho[0], ref)
    assert dist <= 1e-5, dist
    # teeth: without the filter drive the state is visibly different
    alone = simulate(model, {"transmon": drive_q}, "e+0.1f", t_stop, observe_every=None, progress=False, backend="jax")
    assert trace_distance(alone.final_rho[0], ref) > 100 * max(dist, 1e-9)


def test_general_rhs_equals_the_structured_one_on_the_paper_model():
    from demol_compiler.simulation.rhs import make_rhs
    from demol_compiler.simulation.rhs_modes import make_rhs_modes

    model = build_model(load_device("paper"), levels=(4, 6)).replace(nth_q=0.01, nth_r=0.02)
    rng = np.random.default_rng(3)
    x = rng.normal(size=(24, 24)) + 1j * rng.normal(size=(24, 24))
    rho = (x @ x.conj().T).reshape(4, 6, 4, 6)
    a = np.asarray(make_rhs(model)(0.37, rho, 0.8, -0.3))
    b = np.asarray(make_rhs_modes(model)(0.37, rho, 0.8, -0.3))
    assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(a))


def _dressed_transition_rate(model) -> float:
    """Largest rate (1/ns) of the dephasing jumps between different dressed states of H_drift."""
    _, vecs = np.linalg.eigh(lab_hamiltonian_parts(model)[0])
    worst = 0.0
    jumps = [c for c in collapse_operators(model) if np.allclose(c, c.T)]  # the Hermitian (dephasing) jumps
    for c in jumps:
        m = vecs.T @ c @ vecs
        worst = max(worst, float(np.max(np.abs(m - np.diag(np.diag(m))) ** 2)))
    return worst


def _with_resonator_noise(noise: str):
    from demol_compiler.model.device import device_from_data

    data = load_device("paper").model_dump(mode="json")
    data["qubits"]["q0"]["resonator"]["noise"] = noise
    return device_from_data(data, "test")


def test_low_frequency_dephasing_makes_no_dressed_transitions():
    # the transmon's own (white) dephasing off, so only the resonator's channel is looked at
    white = build_model(_with_resonator_noise("white"), levels=(4, 8)).replace(gamma_q=0.0)
    low = build_model(_with_resonator_noise("low_frequency"), levels=(4, 8)).replace(gamma_q=0.0)
    assert _dressed_transition_rate(low) <= 1e-9
    assert _dressed_transition_rate(white) >= 1e-5  # the white channel does make them


def test_low_frequency_dephasing_keeps_the_pointer_phase_diffusion():
    """<a_r> of the dressed |g> (|0> + |1>)/sqrt 2 with only resonator dephasing decays at
    gamma_r / 4 for either noise kind (the 0-1 coherence); the two kinds agree to 1 %."""
    rates = {}
    for noise in ("white", "low_frequency"):
        model = build_model(_with_resonator_noise(noise), levels=(3, 6)).replace(
            kappa_q=0.0, gamma_q=0.0, kappa_r=0.0, nth_q=0.0, nth_r=0.0)
        _, vecs = np.linalg.eigh(lab_hamiltonian_parts(model)[0])
        g0 = vecs[:, np.argmax(np.abs(vecs[0, :]))]
        g1 = vecs[:, np.argmax(np.abs(vecs[1, :]))]
        psi = (g0 + np.sign(g0[0] * g1[1]) * g1) / math.sqrt(2.0)
        run = simulate(model, None, np.outer(psi, psi.conj()), 20.0, observe_every=20.0, progress=False, backend="jax")
        amp = np.abs(run.alpha_re + 1j * run.alpha_im)[0]
        rates[noise] = -math.log(amp[-1] / amp[0]) / 20.0
    gamma_r = build_model(load_device("paper")).gamma_r
    assert rates["low_frequency"] == pytest.approx(0.25 * gamma_r, rel=0.02)
    assert rates["low_frequency"] == pytest.approx(rates["white"], rel=0.01)


def test_paper_purcell_has_table_1_linewidth_and_a_filtered_t1(purcell):
    rates = decay_rates(purcell, "q0")
    mean = 0.5 * (rates.linewidth_ghz("g") + rates.linewidth_ghz("e"))
    assert mean == pytest.approx(0.010, rel=1e-3)
    assert rates.t1 > 2.0 * rates.t1_without_filter
    kappa_q = purcell.qubit("q0").transmon.kappa
    assert rates.t1 == pytest.approx(1.0 / kappa_q, rel=0.01)  # the filter leaves almost only kappa_q


def test_the_fused_backend_solves_the_filter_model_and_auto_takes_it(purcell):
    """The fused kernels cover the filter and low-frequency models (`fused_modes`): 'numba' is
    accepted and 'auto' takes it where jax runs on CPU (tests/simulation/test_fused_modes.py
    compares the two)."""
    from demol_compiler.jax64 import jax

    model = build_model(purcell, "q0", LEVELS)
    fused = numba_available() and jax.default_backend() == "cpu"
    assert resolve_backend("auto", model) == ("numba" if fused else "jax")
    if numba_available():
        assert resolve_backend("numba", model) == "numba"


def test_paper_purcell_compiles_and_its_readout_line_drives_the_filter(purcell, tmp_path):
    """Uncalibrated, the stages design from the dressed linewidth (kappa_r itself is 0) and the
    schedule's readout line targets the filter; simulate() applies it to X_f."""
    import demol_compiler as demol
    from demol_compiler.schedule import load_schedule
    from demol_compiler.simulation.drives import drives_from_schedule

    schedule = demol.compile_schedule(purcell, demol.DemolitionMeasure(qubit="q0"), calibrate=False)
    path = tmp_path / "pp.h5"
    demol.save_schedule(schedule, path)
    loaded = load_schedule(path)
    assert [line.target for line in loaded.lines] == ["transmon", "filter"]
    assert loaded.duration <= 1000.0 + 1e-9
    drives = drives_from_schedule(loaded)
    assert drives["resonator"] is not None  # the readout drive, applied to the filter by the model


def test_the_cli_on_a_filter_schedule(purcell, tmp_path, capsys):
    """demol simulate runs it at N_Q,N_R,N_F (auto resolved with the model: the fused kernels where
    numba is installed and jax runs on CPU); demol readout monitors the filter output at N_Q,N_R,N_F
    (tests/readout/test_readout_sse_filter.py checks the physics)."""
    import json

    import demol_compiler as demol
    from demol_compiler.cli import main
    from demol_compiler.jax64 import jax

    path = tmp_path / "pp.h5"
    demol.save_schedule(demol.compile_schedule(purcell, demol.DemolitionMeasure(qubit="q0"), calibrate=False), path)
    out = tmp_path / "sim.json"
    assert main(["simulate", str(path), "--levels", "3,5,3", "--t-stop", "0.5", "--quiet", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    fused = numba_available() and jax.default_backend() == "cpu"
    assert result["backend"] == ("numba" if fused else "jax") and result["levels"] == [3, 5, 3]
    target = tmp_path / "readout.json"
    assert main(["readout", str(path), "--shots", "8", "--levels", "3,5,3", "--quiet", "--out", str(target)]) == 0
    readout = json.loads(target.read_text())
    assert readout["levels"] == [3, 5, 3] and readout["shots"] == 8 and np.isfinite(readout["snr"])
