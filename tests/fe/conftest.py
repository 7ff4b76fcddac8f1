"""Shared fixtures of the FE tests: the spec's example bridge model and its variants."""

from pathlib import Path

import pytest

from fe_update.model import load_model

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def example():
    """``models/example_bridge.toml``, the spec's example."""
    return load_model(ROOT / "models" / "example_bridge.toml")
