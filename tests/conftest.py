"""Shared fixtures."""

import copy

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
