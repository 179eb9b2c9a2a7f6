"""A non-editable install runs a scenario from an empty folder, building its FMUs on first use.

The package is installed with pip (no dependencies: those come from this test
environment through a .pth file, which does not carry the editable install
along) into a fresh virtual environment; ``seasquirt run`` then starts in an
empty folder with nothing but that environment and a cache folder.
"""

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("install")
    # pip builds in the source folder: build from a copy, leaving the checkout untouched.
    source = folder / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".venv", "build", "results", ".git", "__pycache__", "*.egg-info", ".pytest_cache",
        ".hypothesis"))
    venv = folder / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = next((venv / "lib").glob("python3*/site-packages"))
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    completed = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install",
         "--quiet", "--no-deps", "--disable-pip-version-check",
         str(source)], capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr[-3000:]
    return venv, folder


def _seasquirt(venv, folder, *args):
    empty = folder / "work"
    empty.mkdir(exist_ok=True)
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("SEASQUIRT_FMU_DIR", "PYTHONPATH")}
    environment["SEASQUIRT_CACHE_DIR"] = str(folder / "cache")
    return subprocess.run([str(venv / "bin" / "seasquirt"), *args], cwd=empty,
                          capture_output=True, text=True, env=environment, timeout=600)


def test_installed_package_runs_from_an_empty_folder(installed):
    venv, folder = installed
    package = subprocess.run([str(venv / "bin" / "python"), "-c",
                              "import seasquirt; print(seasquirt.__file__)"],
                             capture_output=True, text=True, cwd=folder).stdout
    assert str(venv) in package and str(ROOT) not in package  # not the editable checkout
    first = _seasquirt(venv, folder, "run", "depth-step", "--stop-time", "2", "--quiet",
                       "--no-plot")
    assert first.returncode == 0, first.stderr[-3000:]
    assert "building the FMUs into" in first.stderr
    built = list((folder / "cache" / "build").glob("*/SeaSquirtPlant.fmu"))
    assert len(built) == 1  # one folder, named after the sources' hash
    assert (folder / "work" / "results" / "depth-step" / "depth-step.csv").stat().st_size > 0
    second = _seasquirt(venv, folder, "run", "depth-step", "--stop-time", "2", "--quiet",
                        "--no-plot")
    assert second.returncode == 0, second.stderr[-3000:]
    assert "building" not in second.stderr  # built once
    listed = _seasquirt(venv, folder, "fmus")
    assert listed.returncode == 0 and str(built[0].parent) in listed.stdout
