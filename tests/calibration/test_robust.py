"""Robust calibration (`demol calibrate --robust`): the drift window, its ensemble, the
ensemble-mean costs and the chain model's robust couplings."""

import math
from pathlib import Path

import numpy as np
import pytest

from demol_compiler.calibration.chain_model import ChainMember, chain_residual, member_residuals, robust_couplings
from demol_compiler.calibration.costs import StageCost, ensemble_cost
from demol_compiler.calibration.ensemble import DriftWindow
from demol_compiler.errors import SpecError
from demol_compiler.jax64 import jnp

KAPPA = 2 * math.pi / 100.0  # the paper's kappa_r (1/ns)


def test_the_window_parses_and_its_star_has_each_drift_alone():
    w = DriftWindow.parse("amplitude=2,qubit_frequency=0.1")
    assert w == DriftWindow.default() and w.key() == {"amplitude": 2.0, "qubit_frequency": 0.1}
    assert DriftWindow.parse(w.text()) == w
    members = w.members(("xy", "ro"))
    assert [m.label for m in members] == [
        "nominal", "xy amplitude -2 %", "ro amplitude -2 %", "xy amplitude +2 %", "ro amplitude +2 %",
        "qubit frequency -0.1 MHz", "qubit frequency +0.1 MHz"]
    assert members[1].gain("xy") == pytest.approx(0.98) and members[1].gain("ro") == 1.0
    for bad, says in (("bogus=1", "no drift 'bogus'"), ("amplitude=-2", "positive"), ("amplitude", "positive"),
                      ("qubit_frequency=x", "positive")):
        with pytest.raises(SpecError, match=says):
            DriftWindow.parse(bad)


def test_a_member_chip_carries_its_drift(paper):
    window = DriftWindow.of({"qubit_frequency": 0.5, "resonator_linewidth": 10.0})
    members = {m.label: m for m in window.members(("xy",))}
    up = members["qubit frequency +0.5 MHz"].device(paper, "q0")
    assert up.qubit("q0").transmon.frequency - paper.qubit("q0").transmon.frequency == pytest.approx(5e-4, abs=1e-12)
    wide = members["kappa_r +10 %"].device(paper, "q0")
    assert wide.qubit("q0").resonator.kappa / paper.qubit("q0").resonator.kappa == pytest.approx(1.1, rel=1e-12)
    assert members["nominal"].device(paper, "q0") is paper


def _quadratic(centre):
    """A StageCost (x) -> sum (x - centre)^2 with its describe."""
    def fn(x):
        return jnp.sum((x - centre) ** 2)

    return StageCost(fn, None, None, 1.0, lambda x: {"cost": float(fn(jnp.asarray(x)))})


def test_the_ensemble_cost_is_the_mean_of_its_members():
    centres = [jnp.array([0.1, 0.2]), jnp.array([0.5, -0.3]), jnp.array([0.9, 0.4])]
    members = [_quadratic(c) for c in centres]
    mean = ensemble_cost(members, ["a", "b", "c"])
    x = np.array([0.3, 0.7])
    value, grad = mean.value_and_grad("jax")(x)
    each = [m.value_and_grad("jax")(x) for m in members]
    assert value == pytest.approx(np.mean([v for v, _ in each]), rel=1e-14)
    np.testing.assert_allclose(grad, np.mean([g for _, g in each], axis=0), rtol=1e-14)
    figures = mean.describe(x)
    assert figures["cost"] == pytest.approx(value, rel=1e-14)
    assert figures["members"]["b"]["cost"] == pytest.approx(each[1][0], rel=1e-14)


def test_a_nominal_chain_member_is_the_nominal_chain_and_a_drift_costs():
    nominal = ChainMember("nominal", 1.0, 0.0, 0.0, KAPPA)
    couplings, stark = [0.3 * KAPPA, 0.5 * KAPPA], (-2.0, 5.0)  # GHz per (rad/ns)^2
    assert nominal.residual(couplings, stark, 0.0, 300.0) == chain_residual(couplings, KAPPA, 0.0, 300.0)
    detuned = ChainMember("+1 MHz", 1.0, 1e-3, 2e-3, KAPPA)
    weaker = ChainMember("-5 %", 0.95, 0.0, 0.0, KAPPA)
    base = nominal.residual(couplings, stark, 0.0, 300.0)
    assert detuned.residual(couplings, stark, 0.0, 300.0) > base
    assert weaker.residual(couplings, stark, 0.0, 300.0) > base
    # the gain's Stark term alone detunes: without it, a 5 % weaker swap tone is only a weaker coupling
    no_stark = weaker.residual(couplings, (0.0, 0.0), 0.0, 300.0)
    assert no_stark == pytest.approx(chain_residual([0.95 * c for c in couplings], KAPPA, 0.0, 300.0), rel=1e-12)
    assert weaker.energies(couplings, stark)[2] != 0.0


def test_robust_couplings_trade_the_nominal_chip_for_the_window():
    """Stage II's one link over a +-1.5 MHz window: the robust coupling's mean residual is no worse
    than the nominal optimum's, and its residual on the nominal chip no better."""
    members = [ChainMember(str(d), 1.0, 0.0, d, KAPPA) for d in (0.0, -1.5e-3, 1.5e-3)]
    from demol_compiler.calibration.chain_model import swap_coupling

    g0, nominal_residual = swap_coupling(KAPPA, 190.0, 0.6 * KAPPA)
    (g,), mean = robust_couplings(members, [g0], 0.6 * KAPPA, (0.0,), 0.0, 190.0)
    assert mean == pytest.approx(np.mean(member_residuals(members, [g], (0.0,), 0.0, 190.0)), rel=1e-9)
    assert mean <= np.mean(member_residuals(members, [g0], (0.0,), 0.0, 190.0)) * (1 + 1e-9)
    assert members[0].residual([g], (0.0,), 0.0, 190.0) >= nominal_residual * (1 - 1e-6)
    assert g <= 0.6 * KAPPA


def test_the_shipped_robust_calibration_compiles_and_keeps_its_window(paper):
    """`demol compile paper --robust` finds the shipped robust records (made by `demol calibrate
    paper --robust`), under keys of their own; the Stage II/III records carry the window, the
    members and the chain model's front point."""
    from demol_compiler.calibration.store import CalibrationStore
    from demol_compiler.model.instruction import DemolitionMeasure
    from demol_compiler.pipeline.compiler import compile_schedule
    from demol_compiler.schedule import load_schedule

    store = CalibrationStore()
    robust = compile_schedule(paper, DemolitionMeasure(qubit="q0"), calibrate=False, store=store,
                              drift_window=DriftWindow.default())
    nominal = load_schedule(Path(__file__).resolve().parents[2] / "schedules" / "paper_q0.h5")
    assert [u.source for u in robust.provenance.calibrations] == ["stored"] * 3
    assert {u.key for u in robust.provenance.calibrations}.isdisjoint(u.key for u in nominal.provenance.calibrations)
    for use in robust.provenance.calibrations:
        record = store.load(use.key)
        assert "--robust-window amplitude=2,qubit_frequency=0.1" in record.command
        robust_info = record.figures.get("robust") or record.figures["control"]["robust"]
        assert robust_info["window"] == {"amplitude": 2.0, "qubit_frequency": 0.1}
        if use.stage != "readout_reset":
            front = robust_info["front_point"]
            assert front["ensemble_residual"] <= front["nominal_design_ensemble_residual"] * (1 + 1e-9)
            assert len(robust_info["member_residuals"]) == 5
