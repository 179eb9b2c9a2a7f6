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


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """End the test process without interpreter finalization, keeping pytest's exit code.

    pythonfmu 0.7's binary (the fallback where seasquirt's runtime cannot be
    compiled) occasionally corrupts the heap during finalization after FMUs
    have run in the process ("corrupted double-linked list" after the summary
    line, a handful of times in hundreds of runs), which would turn a green
    run into exit code 134. Everything pytest reports is written by now; see
    seasquirt.cli.entry for the same workaround.
    """
    import os
    status = getattr(config, "_seasquirt_exit_status", None)
    if status is None:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(int(status))


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    session.config._seasquirt_exit_status = exitstatus
