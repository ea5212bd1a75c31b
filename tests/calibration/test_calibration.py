"""Calibration layer: Floquet resonances, effective-model couplings, parametrisation, store."""

import json

import numpy as np
import pytest

from demol_compiler.calibration.chain_model import lambda_couplings
from demol_compiler.calibration.parametrize import StageParametrization
from demol_compiler.calibration.store import SHIPPED_DIR, CalibrationRecord, CalibrationStore, calibration_key
from demol_compiler.errors import DemolError
from demol_compiler.model.instruction import DemolitionMeasure
from demol_compiler.physics.floquet import sideband_resonance, stark_shifted_transition
from demol_compiler.physics.spectrum import ac_stark_transitions, transitions
from demol_compiler.pipeline.compiler import compile_schedule


def test_floquet_sideband_matches_perturbation_theory(paper):
    """Weak drive: resonance -> dressed f0-g1 minus the second-order Stark shift; coupling
    -> the Schrieffer-Wolff g~ = g delta E / (sqrt2 D (D + delta))."""
    q = paper.qubit("q0")
    amp = 0.6
    res = sideband_resonance(paper, "q0", (2, 0), (0, 1), amp, levels=(4, 6), steps=800)
    base = transitions(paper, "q0", levels=(4, 6))
    assert res.bare_frequency == pytest.approx(base.f0_g1, abs=1e-9)
    shifted = ac_stark_transitions(paper, "q0", [("transmon", amp, base.f0_g1)], levels=(4, 6)).f0_g1
    assert res.frequency == pytest.approx(shifted, abs=3e-4)  # GHz
    d, delta = q.transmon.omega - q.resonator.omega, q.transmon.delta
    sw = abs(q.g * delta * amp / (np.sqrt(2) * d * (d + delta)))
    assert res.coupling == pytest.approx(sw, rel=0.1)


def test_floquet_coupling_is_linear_in_amplitude(paper):
    a = sideband_resonance(paper, "q0", (2, 0), (0, 1), 0.5, levels=(4, 6), steps=800).coupling
    b = sideband_resonance(paper, "q0", (2, 0), (0, 1), 1.0, levels=(4, 6), steps=800).coupling
    assert b / a == pytest.approx(2.0, rel=0.03)


def test_undriven_floquet_transition_is_the_dressed_one(paper):
    base = transitions(paper, "q0", levels=(4, 6))
    f = stark_shifted_transition(paper, "q0", (2, 0), (1, 0), 1e-6, 9.3, levels=(4, 6), steps=600)
    assert f == pytest.approx(base.ef, abs=1e-6)


def test_lambda_couplings_beat_a_naive_choice():
    kappa = 2 * np.pi * 0.01
    c1, g, residual = lambda_couplings(kappa, 260.0, 0.5 * kappa)
    assert 0 < residual < 5e-3 and 0 < g <= 0.5 * kappa + 1e-12 and c1 > 0
    _, _, slow = lambda_couplings(kappa, 80.0, 0.5 * kappa)
    assert slow > residual  # less time, more left behind


def test_parametrisation_round_trip(paper):
    s = compile_schedule(paper, DemolitionMeasure(qubit="q0"), created="x")
    for block in s.timed.blocks:
        if not block.pulses:
            continue
        p = StageParametrization(block.pulses, block.duration, paper.qubit("q0"))
        events = p.events(p.x0())
        for a, b in zip(events, block.pulses):
            assert a.envelope.amplitude == pytest.approx(b.envelope.amplitude, abs=1e-12)
            assert a.envelope.t0 == pytest.approx(b.envelope.t0, abs=1e-9)
            assert a.envelope.t1 == pytest.approx(b.envelope.t1, abs=1e-9)
            assert a.frequency == pytest.approx(b.frequency, abs=1e-12)
        # every point of the box is a legal tone inside the window
        for x in (np.zeros(p.size), np.ones(p.size), np.full(p.size, 0.37)):
            for e in p.events(x):
                assert 3 * e.envelope.t_rise <= e.envelope.t0 + 1e-9
                assert e.envelope.t0 < e.envelope.t1 <= block.duration - 3 * e.envelope.t_rise + 1e-9


def test_store_round_trip_and_key(tmp_path, paper):
    s = compile_schedule(paper, DemolitionMeasure(qubit="q0"), created="x")
    pulses = s.timed.blocks[-1].pulses
    key = calibration_key(paper.spec_hash(), "q0", "qubit_reset", {})
    assert key != calibration_key(paper.spec_hash(), "q0", "qubit_reset", {"duration": 200.0})
    store = CalibrationStore([tmp_path])
    record = CalibrationRecord(key, paper.spec_hash(), "q0", "qubit_reset", 300.0, pulses, {"c1": 0.01})
    store.save(record)
    again = store.load(key)
    assert again.pulses == pulses and again.figures == {"c1": 0.01}
    assert store.load("0" * 64) is None
    (tmp_path / ("1" * 64 + ".json")).write_text(json.dumps({"key": "x"}))
    with pytest.raises(DemolError, match="corrupt calibration record"):
        store.load("1" * 64)


def test_paper_compiles_from_the_shipped_calibration(paper):
    s = compile_schedule(paper, DemolitionMeasure(qubit="q0"), created="x")
    assert "qubit_reset=" in s.provenance.calibration and "leakage_removal=" in s.provenance.calibration
    windows = {b.name: b.duration for b in s.timed.blocks}
    for stage in ("qubit_reset", "leakage_removal"):
        key = calibration_key(paper.physics_hash(), "q0", stage, {"t_rise": 4.0, "window_ns": windows[stage]})
        assert (SHIPPED_DIR / f"{key}.json").exists()


def test_changed_device_is_not_calibrated_silently(paper):
    other = paper.model_copy(update={"bath_temperature": 0.06})
    s = compile_schedule(other, DemolitionMeasure(qubit="q0"), created="x")
    assert s.provenance.calibration == ("readout_reset=uncalibrated,leakage_removal=uncalibrated,"
                                        "qubit_reset=uncalibrated")


def test_lbfgs_lowers_a_stage_cost_and_resumes(tmp_path, paper):
    """The gradient machinery end to end on a tiny problem: a 20 ns swap-only stage at 3 x 4
    levels, two free coordinates; L-BFGS-B lowers the cost, checkpoints, and resumes."""
    import jax.numpy as jnp
    from swap_stage import swap_population_cost

    from demol_compiler.calibration.optimize import optimise

    param, cost = swap_population_cost(paper, 20.0, 1.0)
    x0 = param.x0()
    assert cost.describe(x0)["cost"] == pytest.approx(float(cost.fn(jnp.asarray(x0))), abs=1e-12)
    checkpoint = tmp_path / "ck.json"
    first = optimise(cost, maxiter=3, checkpoint=checkpoint, progress=False)
    assert first.cost < first.initial_cost and checkpoint.exists()
    again = optimise(cost, maxiter=1, checkpoint=checkpoint, progress=False)
    assert again.initial_cost == pytest.approx(first.cost, rel=1e-9)  # resumed from the checkpoint


def test_readout_reset_cost_is_the_papers_c_one(paper):
    """C_I = 1 - Phi_readout (w_g F_g + w_e F_e), with F the root fidelity to |s,0>."""
    import jax.numpy as jnp

    from demol_compiler.calibration.costs import readout_reset_cost
    from demol_compiler.pulses.builders import flat_top_tone
    from demol_compiler.simulation import build_model

    model = build_model(paper, "q0", (3, 5))
    tr = transitions(paper, "q0", levels=(3, 5))
    tone = flat_top_tone("q0.ro", "QR", 0.3, 12.0, tr.readout, 1.0)
    param = StageParametrization((tone,), 12.0, paper.qubit("q0"))
    cost = readout_reset_cost(param, model, {"resonator": "q0.ro"}, dt=0.01, d0=0.5, w_g=0.7)
    d = cost.describe(param.x0())
    expected = 1 - d["phi_readout"] * (0.7 * d["resonator_reset_fidelity_g"] + 0.3 * d["resonator_reset_fidelity_e"])
    assert d["cost"] == pytest.approx(expected, abs=1e-12)
    assert float(cost.fn(jnp.asarray(param.x0()))) == pytest.approx(d["cost"], abs=1e-10)
    assert 0 < d["phi_readout"] < 1 and d["max_iq_separation"] > 0
    assert 0.5 < d["resonator_reset_fidelity_g"] < 1.0  # a drive that ends mid-ring-down leaves photons


def test_renaming_the_device_or_another_stages_options_keeps_the_calibration(paper):
    """The calibration key uses the physics hash: a renamed copy of the paper device with a
    Stage I option set still finds the shipped Stage II / III calibrations."""
    from demol_compiler.model.instruction import DemolitionMeasure
    from demol_compiler.pipeline.compiler import compile_schedule

    mine = paper.model_copy(update={
        "name": "my_chip",
        "pipeline": paper.pipeline.model_copy(update={"options": {"readout_reset": {"photons": 4.0}}}),
    })
    assert mine.spec_hash() != paper.spec_hash() and mine.physics_hash() == paper.physics_hash()
    ref = compile_schedule(paper, DemolitionMeasure(qubit="q0"))
    got = compile_schedule(mine, DemolitionMeasure(qubit="q0"))
    def sidebands(s):
        return {x for x in s.provenance.calibration.split(",") if x.split("=")[0] in ("leakage_removal", "qubit_reset")
                and not x.endswith("=uncalibrated")}

    assert len(sidebands(ref)) == 2 and sidebands(got) == sidebands(ref)
    # Stage I's own option changed, so its calibration (keyed by its options) is not reused
    assert "readout_reset=" in ref.provenance.calibration and "=uncalibrated" not in ref.provenance.calibration
    assert "readout_reset=uncalibrated" in got.provenance.calibration
    changed = paper.model_copy(update={"bath_temperature": 0.06})
    assert changed.physics_hash() != paper.physics_hash()


def test_a_sideband_beyond_the_converged_range_is_capped_and_said(paper):
    """A coupling that would need a tone above E_MAX_CONVERGED gets the E_MAX_CONVERGED tone instead,
    with a notice; every design reports its resonance at one more transmon level."""
    from demol_compiler.calibration.design import E_MAX_CONVERGED, converged_sideband

    amp, res, info = converged_sideband(paper, "q0", (2, 0), (0, 1), 0.08)
    assert amp == E_MAX_CONVERGED and res.coupling < 0.08 and "above the 5 rad/ns" in info["notice"]
    assert info["floquet_levels"] == [5, 8] and info["check_levels"] == [6, 8]
    assert info["converged"] == (info["resonance_shift_ghz"] <= info["shift_tolerance_ghz"])
    assert ("warning" in info) == (not info["converged"])
    # the shipped Stage II design is inside the range and converged (0.14 MHz, docs/calibration.md)
    amp, res, info = converged_sideband(paper, "q0", (2, 0), (0, 1), 0.6 * paper.qubit("q0").resonator.kappa)
    assert amp < E_MAX_CONVERGED and "notice" not in info and info["converged"]
    assert info["resonance_shift_ghz"] < 3e-4
