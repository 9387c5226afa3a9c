"""Shared test helpers."""

import os
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests explore new random cases on every local run; under CI (CI=true)
# they replay a fixed sequence, so that a landing never depends on the draw.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"


@pytest.fixture
def models_dir() -> Path:
    return MODELS


def in_some_box(point, boxes, tol=0.0) -> bool:
    """True when ``point`` lies in one of the boxes ``[[lo, hi], ...]`` (JSON form)."""
    for box in boxes:
        if all(lo - tol <= p <= hi + tol for p, (lo, hi) in zip(point, box)):
            return True
    return False
