"""Shared fixtures: the built FMUs (incremental build, once per session)."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import build_fmus  # noqa: E402  (repository script, not an installed module)


@pytest.fixture(scope="session")
def built_fmus():
    """{model_name: Path} of every registered FMU, built if out of date."""
    return build_fmus.build_all()
