"""FMUs built from different sources load side by side in one process, each running its own code.

pythonfmu issue 228: two FMUs bundling a module of the same name share the first
one's copy. build_fmus.py vendors each FMU's code under a content-hashed package
name; here two variants of one FMU that differ only in a constant are built and
run in one process, through fmpy, in the same co-simulation.
"""

import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu

import build_fmus
from seasquirt.scenario import Component, Connection, Experiment, Scenario
from tests.probe import build_probe
from tests.support import fly_master

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def probe_variants(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("probe")
    return {gain: build_probe(tmp, gain) for gain in (1.0, 2.0)}


def _packages(fmu: Path) -> set:
    with zipfile.ZipFile(fmu) as archive:
        return {name.split("/")[1] for name in archive.namelist()
                if name.startswith("resources/ssq_") and name.count("/") >= 2}


def test_variants_get_different_package_names(probe_variants):
    one, two = (_packages(probe_variants[g]) for g in (1.0, 2.0))
    assert len(one) == len(two) == 1
    assert one != two


def test_variants_validate_clean(probe_variants):
    for path in probe_variants.values():
        assert validate_fmu(str(path)) == []


def _run_probes(probe_variants, built_fmus, schedule, second_input, stop_time, mode="gauss-seidel"):
    """mission -> probe(GAIN 1) and probe(GAIN 2), the latter fed by ``second_input``."""
    scenario = Scenario(
        name="probes", description="", source="test",
        experiment=Experiment(stop_time=stop_time, mode=mode),
        components={
            "mission": Component("mission", str(built_fmus["MissionSchedule"]),
                                 {"schedule": schedule}),
            "one": Component("one", str(probe_variants[1.0])),
            "two": Component("two", str(probe_variants[2.0])),
        },
        connections=(Connection("mission.depth_command", "one.u"),
                     Connection(second_input, "two.u")),
        order=("mission", "one", "two"), record=None)
    return fly_master(scenario)[0]


def test_both_variants_run_their_own_code_in_one_process(probe_variants, built_fmus):
    result = _run_probes(probe_variants, built_fmus, "0 3 0 0; 1 5 0 0",
                         "mission.depth_command", 2.0)
    assert np.all(result["one.gain"] == 1.0)
    assert np.all(result["two.gain"] == 2.0)
    np.testing.assert_array_equal(result["two.y"], 2.0 * result["mission.depth_command"])
    np.testing.assert_array_equal(result["one.y"], result["mission.depth_command"])


def test_rebuild_is_skipped_when_sources_are_unchanged(probe_variants, tmp_path):
    path = probe_variants[1.0]
    before = path.stat().st_mtime_ns
    source = Path(str(path.parent).replace("out_", "src_")) / "fmus"
    build_fmus.build_all(dest_dir=path.parent, source_dir=source)
    assert path.stat().st_mtime_ns == before


def test_registered_fmus_validate_clean(built_fmus):
    for name, path in built_fmus.items():
        assert validate_fmu(str(path)) == [], name


def _chain(probe_variants, built_fmus, mode):
    return _run_probes(probe_variants, built_fmus, "0 0 0 0; 1 1 0 0; 2 3 0 0", "one.y", 3.0, mode)


def test_jacobi_delays_every_connection_by_one_step(probe_variants, built_fmus):
    gauss_seidel = _chain(probe_variants, built_fmus, "gauss-seidel")
    jacobi = _chain(probe_variants, built_fmus, "jacobi")
    command = gauss_seidel["mission.depth_command"]
    # Gauss-Seidel: each FMU sees its predecessor's output of the same step.
    np.testing.assert_array_equal(gauss_seidel["two.y"], 2.0 * command)
    # Jacobi: the mission has no inputs, so its outputs are not delayed; each of
    # the two connections in series adds one step (0.2 s).
    np.testing.assert_array_equal(jacobi["mission.depth_command"], command)
    np.testing.assert_array_equal(jacobi["one.y"][1:], command[:-1])
    np.testing.assert_array_equal(jacobi["two.y"][2:], 2.0 * command[:-2])
    first_change = np.flatnonzero(command > 0)[0]
    assert np.flatnonzero(jacobi["two.y"] > 0)[0] - first_change == 2

