"""docs/schedule-format.md is a spec a reader can implement alone: its "Reading without
demol-compiler" JSON example, run as written, reproduces demol's played drive, and its stated
sample and hash rules hold for the shipped schedule."""

import hashlib
import json
import re
from pathlib import Path

import numpy as np

from demol_compiler.pulses.reconstruction import evaluate_drive, reconstruct_line
from demol_compiler.schedule import load_schedule, save_schedule

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "schedule-format.md").read_text()
SCHEDULE = ROOT / "schedules" / "paper_q0.h5"


def test_the_documented_json_reader_gives_the_played_drive(tmp_path, monkeypatch):
    section = DOC[DOC.index("## Reading without demol-compiler"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    schedule = load_schedule(SCHEDULE)
    save_schedule(schedule, tmp_path / "s.json")
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(code, "schedule-format.md", "exec"), scope)  # the example, as a reader copies it
    line = schedule.line_for(scope["line"]["target"])  # the example's last line
    assert line.name == scope["line"]["name"]
    ours = evaluate_drive(reconstruct_line(line, schedule.reconstruction), scope["t"])
    assert np.max(np.abs(scope["omega"] - ours)) < 1e-9 * line.scale
    assert np.max(np.abs(ours)) > 1e-3  # a line that plays


def test_samples_are_dac_codes_and_the_hash_is_the_documented_canonical_json():
    schedule = load_schedule(SCHEDULE)
    for line in schedule.lines:
        levels = 2 ** (line.dac_bits - 1) - 1
        for x in (line.i, line.q):
            codes = x * levels
            assert np.max(np.abs(codes - np.round(codes))) < 1e-9 and np.max(np.abs(codes)) <= levels
    doc = schedule.device.model_dump(mode="json")
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    assert hashlib.sha256(text.encode("utf-8")).hexdigest() == schedule.provenance.device_spec_hash
