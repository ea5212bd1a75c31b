"""run_readout on a real compiled schedule at reduced truncation and shots (API shape,
JSON, plot, seed reproducibility)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demol_compiler.readout import ReadoutResult, plot_readout, run_readout


@pytest.fixture(scope="module")
def schedule(tmp_path_factory):
    from demol_compiler.cli import main
    from demol_compiler.schedule import load_schedule

    out = tmp_path_factory.mktemp("s") / "s.json"
    assert main(["compile", "paper", "--qubit", "q0", "--out", str(out)]) == 0
    return load_schedule(out)


def test_run_readout_api_json_plot_and_seed(schedule, tmp_path):
    kw = dict(shots=16, eta=0.8, levels=(3, 8), progress=False, batch_size=8, max_dt=1 / 64, record_dt=4.0)
    r = run_readout(schedule, seed=3, **kw)
    assert isinstance(r, ReadoutResult)
    d = json.loads(json.dumps(r.to_dict()))
    for key in ("snr", "fidelity", "assignment_fidelity", "threshold", "shots", "eta", "seed", "scheme", "levels",
                "wall_time", "t_integration"):
        assert key in d
    assert d["shots"] == 16 and r.shots_per_state == 8 and d["levels"] == [3, 8] and d["eta"] == 0.8
    assert d["t_integration"] == pytest.approx(schedule.timed.blocks[0].duration) == pytest.approx(200.0)
    assert 0.0 <= d["assignment_fidelity"] <= 1.0 and d["fidelity"] <= 1.0
    r2 = run_readout(schedule, seed=3, **dict(kw, batch_size=16))
    assert r2.snr == pytest.approx(r.snr, rel=1e-9)  # batch-size independent (up to rounding)
    np.testing.assert_allclose(r2.stats.s_g, r.stats.s_g, rtol=1e-9, atol=1e-12)
    r3 = run_readout(schedule, seed=4, **kw)
    assert r3.snr != r.snr
    png = tmp_path / "r.png"
    plot_readout(r, png)
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(KeyError):
        run_readout(schedule, stage="nope", **kw)
