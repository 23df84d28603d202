"""Shared test settings: where the real models are."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


def real_model(name: str) -> Path:
    """Return the path of a real model in ``../shared/data``; skip (fail on CI) without it."""
    path = SHARED_DATA / name
    if not path.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"real model {path} is missing on CI")
        pytest.skip(f"real model {path} not present")
    return path
