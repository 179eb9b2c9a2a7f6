"""Runs leave nothing in the temporary folder: each FMU build is extracted once, to a cache.

fmpy's extract() made a new temporary folder per FMU per process and never
removed it (3 per `seasquirt run depth-step`, 2,430 after a day of runs here).
"""

import os
import subprocess
import sys
import zipfile

import pytest

from seasquirt.extraction import cache_dir, extracted

pytestmark = pytest.mark.integration

RUNS = 3  # the property is per run; 20 runs were measured by hand (docs/hosts.md)


def test_runs_leave_nothing_in_the_temporary_folder(tmp_path, built_fmus):
    temporary, cache = tmp_path / "tmp", tmp_path / "cache"
    temporary.mkdir()
    environment = {**os.environ, "TMPDIR": str(temporary), "SEASQUIRT_CACHE_DIR": str(cache)}
    for run in range(RUNS):
        completed = subprocess.run(
            [sys.executable, "-m", "seasquirt.cli", "run", "depth-step", "--stop-time", "2",
             "--quiet", "--no-plot", "--out", str(tmp_path / f"run{run}")],
            capture_output=True, text=True, env=environment, timeout=300)
        assert completed.returncode == 0, completed.stderr
    assert list(temporary.iterdir()) == []
    # One extraction per FMU the scenario uses (mission, controller, plant), shared by all runs.
    folders = sorted(p.name.rsplit("-", 1)[0] for p in (cache / "fmus").iterdir())
    assert folders == ["MissionSchedule", "RobustController", "SeaSquirtPlant"]


def test_a_rebuilt_fmu_gets_its_own_folder(tmp_path, built_fmus):
    original = built_fmus["MissionSchedule"]
    first = extracted(original, tmp_path)
    assert extracted(original, tmp_path) == first
    changed = tmp_path / "MissionSchedule.fmu"
    with zipfile.ZipFile(original) as old, zipfile.ZipFile(changed, "w") as new:
        for item in old.infolist():
            new.writestr(item, old.read(item))
        new.writestr("documentation/extra.txt", "a different build")
    second = extracted(changed, tmp_path)
    assert second != first and (second / "documentation" / "extra.txt").exists()
    assert (first / "modelDescription.xml").exists()
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no partial left


def test_cache_location_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("SEASQUIRT_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "seasquirt" / "fmus"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "home" / ".cache" / "seasquirt" / "fmus"
    monkeypatch.setenv("SEASQUIRT_CACHE_DIR", str(tmp_path / "explicit"))
    assert cache_dir() == tmp_path / "explicit" / "fmus"
