"""Determinism: the same scenario and seed give bit-identical results, in one process and across.

Uses fault-compass-noise: every random stream of the system is live in it (plant
sensor noise, the estimators' excitation periods, the fault injector's burst),
each seeded from the scenario seed by component name (scenario.component_seed).
"""

import subprocess
import sys

import numpy as np
import pytest

from seasquirt.scenario import load_scenario
from tests.support import copy_built_fmus, fly

pytestmark = pytest.mark.integration

SEASQUIRT = [sys.executable, "-c", "import sys; from seasquirt.cli import main; sys.exit(main())"]
STOP = "100"  # [s]


@pytest.fixture(scope="module")
def fmu_dir(built_fmus, tmp_path_factory):
    """A private copy of the built FMUs (other sessions may rebuild build/fmus mid-test)."""
    return copy_built_fmus(built_fmus, tmp_path_factory.mktemp("fmus"))


def _scenario(seed=None):
    scenario = load_scenario("fault-compass-noise").with_experiment(stop_time=float(STOP))
    return scenario if seed is None else scenario.with_experiment(seed=seed)


def test_same_seed_same_bits_in_one_process(fmu_dir):
    first = fly(_scenario(), fmu_dir=fmu_dir)
    second = fly(_scenario(), fmu_dir=fmu_dir)
    assert np.isfinite(first.data).all()
    assert first.data.tobytes() == second.data.tobytes()


def test_other_seed_other_noise(fmu_dir):
    first = fly(_scenario(), fmu_dir=fmu_dir)
    other = fly(_scenario(seed=2), fmu_dir=fmu_dir)
    # The noise differs from the first sample on: the sensed heading is not the same.
    assert not np.array_equal(first["plant.heading_measured"], other["plant.heading_measured"])
    assert not np.array_equal(first["faults_heading.signal_out"],
                              other["faults_heading.signal_out"])


def test_same_seed_same_csv_across_processes(fmu_dir, tmp_path):
    for out in ("a", "b"):
        done = subprocess.run(SEASQUIRT + ["--fmu-dir", str(fmu_dir), "run",
                                           "fault-compass-noise", "--stop-time", STOP,
                                           "--no-plot", "--quiet", "--out", out],
                              cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    a = (tmp_path / "a" / "fault-compass-noise.csv").read_bytes()
    b = (tmp_path / "b" / "fault-compass-noise.csv").read_bytes()
    assert a == b
    # ... and equal to this process's run (the CSV round-trips repr floats).
    from seasquirt.results import read_csv
    here = fly(_scenario(), fmu_dir=fmu_dir)
    assert read_csv(tmp_path / "a" / "fault-compass-noise.csv").data.tobytes() == \
        here.data.tobytes()
