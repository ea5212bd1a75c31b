"""CLI fuzz test: every command, run with generated arguments of which at least one is bad
(a refused value, a missing or corrupt input file, an unwritable output), ends with one
`demol: error:` line and exit 2: never a traceback, never a file written, never long work."""

import contextlib
import io
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from demol_compiler.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCHEDULE = str(ROOT / "schedules" / "paper_q0.h5")

POSITIVE = ["-5", "0", "nan", "inf", "abc", "", "1e999", "-inf"]
NON_NEGATIVE = ["-1", "nan", "abc", "", "-inf"]
LEVELS = ["a,b", "2,25", "5", "5,25,3", "0,0", "5,x"]
EFFICIENCY = ["2", "0", "-0.5", "abc", "nan"]
INTEGER = ["abc", "1.5", ""]
MISSING = "missing_dir/file"  # inside the fuzz test's own folder, which has no missing_dir


def _out(suffix):
    return [f"{MISSING}{suffix}", "bad.txt", ".", ""]


#: refused drift windows of --robust-window (calibration.ensemble.DriftWindow.parse)
ROBUST_WINDOWS = ["bogus=1", "amplitude=-2", "qubit_frequency=x", "amplitude", "amplitude=inf", "=1",
                  "amplitude=1,amplitude=2"]

#: per command: positional candidates (good and bad), then flag -> bad values
COMMANDS = {
    "compile": (["paper", "missing.yaml", "corrupt.yaml"],
                {"--max-duration": POSITIVE, "--out": _out(".h5"), "--replace": ["nonsense", "=x"],
                 "--qubit": ["q9", ""], "--qubits": ["q9", "q0,q0", "", ",", "all,q9"],
                 "--option": ["bad", "gap2=1", "nostage.x=1", "gap2.duration=abc", "gap2.duration=nan"],
                 "--robust-window": ROBUST_WINDOWS}),
    "calibrate": (["missing.yaml", "corrupt.yaml"], {"--qubit": ["q9"], "--store": ["corrupt.yaml/sub"],
                                                     "--robust-window": ROBUST_WINDOWS}),
    "device": (["no_such_device", "missing.yaml", "corrupt.yaml"], {"--out": _out(".yaml")}),
    "show": (["missing.h5", "corrupt.h5", "corrupt.json"], {}),
    "simulate": ([SCHEDULE, "missing.h5", "corrupt.h5"],
                 {"--levels": LEVELS, "--t-start": NON_NEGATIVE, "--t-stop": POSITIVE, "--observe-every": POSITIVE,
                  "--error": ["bogus"], "--out": _out(".json"), "--initial": ["xyz", "g+", "2*q"],
                  "--backend": ["gpu", ""]}),
    "readout": ([SCHEDULE, "missing.h5", "corrupt.h5"],
                {"--shots": ["4", "-1", "abc", "1.5", "0"], "--eta": EFFICIENCY, "--seed": INTEGER,
                 "--scheme": ["bogus"], "--levels": LEVELS, "--plot": ["ro.txt", f"{MISSING}.png"],
                 "--out": _out(".json"), "--backend": ["gpu"]}),
    "verify": ([SCHEDULE, "missing.h5", "corrupt.h5"],
               {"--levels": LEVELS, "--shots": ["-1", "abc", "3"], "--eta": EFFICIENCY, "--also-eta": EFFICIENCY,
                "--seed": INTEGER, "--plots": [MISSING, "corrupt.yaml"], "--out": _out(".json"),
                "--device": ["missing.yaml"], "--backend": ["gpu"]}),
}


@st.composite
def bad_invocation(draw):
    """(argv, reason): a command, a positional, flags with refused values; the first item named
    in `bad` is guaranteed to make the call fail before any work."""
    command = draw(st.sampled_from(sorted(COMMANDS)))
    positionals, flags = COMMANDS[command]
    positional = draw(st.sampled_from(positionals))
    chosen = draw(st.lists(st.sampled_from(sorted(flags)), unique=True, max_size=3)) if flags else []
    argv = [command, positional]
    if command == "device" and positional != "no_such_device":
        argv = [command, "fit", positional]
    bad_positional = positional not in ("paper", SCHEDULE)
    if not bad_positional and not chosen:  # make sure something is refused
        chosen = [draw(st.sampled_from(sorted(flags)))]
    for flag in chosen:
        argv += [flag, draw(st.sampled_from(flags[flag]))]
    for needed in ("--qubit", "--out"):  # required options, given good values unless fuzzed
        if needed in flags and needed not in chosen and command not in ("device",):
            argv += [needed, "q0" if needed == "--qubit" else "never_written" + {
                "compile": ".h5", "calibrate": "", "simulate": ".json", "readout": ".json", "verify": ".json"}[command]]
    return [a for a in argv if a != ""] if draw(st.booleans()) else argv


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz")
    (d / "corrupt.yaml").write_text("name: [unclosed\n")
    (d / "corrupt.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)
    (d / "corrupt.json").write_text('{"schema_version": ')
    return d


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(argv=bad_invocation())
def test_bad_arguments_give_one_error_line_and_exit_2(argv, workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    before = set(p.name for p in workdir.iterdir())
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own exits go through the same error line
            code = exc.code
    lines = [line for line in err.getvalue().splitlines() if line.strip()]
    assert code == 2, (argv, err.getvalue())
    assert "Traceback" not in err.getvalue(), argv
    assert len(lines) == 1 and lines[0].startswith("demol: error:"), (argv, err.getvalue())
    assert set(p.name for p in workdir.iterdir()) == before, argv
