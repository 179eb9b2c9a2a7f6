"""Fixtures shared by the integration tests of a user's own controller FMUs."""

import pytest

from tests.own_fmus import OwnFmuCache


@pytest.fixture(scope="session")
def own_fmus(tmp_path_factory):
    """The PD controller FMUs of tests/own_fmus.py, each (form, flaw) built once per session."""
    return OwnFmuCache(tmp_path_factory.mktemp("own_fmus"))
