"""Shared fixtures. Tests never read the user's calibration store: DEMOL_CALIBRATION_DIR
points at an empty per-session directory (the calibrations shipped in the package are used)."""

import copy
import os
import tempfile

os.environ["DEMOL_CALIBRATION_DIR"] = tempfile.mkdtemp(prefix="demol-test-calibrations-")

import pytest
import yaml

from demol_compiler.model.device import _BUILTIN_DIR, load_device


@pytest.fixture(scope="session")
def paper():
    return load_device("paper")


@pytest.fixture()
def paper_data():
    """The paper spec as a fresh plain dict (safe to mutate)."""
    return copy.deepcopy(yaml.safe_load((_BUILTIN_DIR / "paper.yaml").read_text()))
