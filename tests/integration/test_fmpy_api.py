"""fmpy's private API that seasquirt uses is still there (seasquirt.fmpy_api).

A failure here means the installed fmpy changed what the master's step loop or
the SSP runner wrapper rely on: fix seasquirt.fmpy_api (and the version bound in
pyproject.toml) before anything else.
"""

import importlib.metadata

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from seasquirt.fmpy_api import RAW_FUNCTIONS, problems, raw_functions

pytestmark = pytest.mark.integration


def test_fmpy_is_a_tested_version():
    version = importlib.metadata.version("fmpy")
    assert (0, 3, 20) <= tuple(int(part) for part in version.split(".")[:3]) < (0, 4), version


def test_private_api_in_use_is_present(built_fmus, tmp_path):
    path = str(built_fmus["MissionSchedule"])
    description = read_model_description(path)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path)),
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="api")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    try:
        assert problems(fmu) == []
        functions = raw_functions(fmu)
        assert all(callable(functions[name]) for name in RAW_FUNCTIONS)
        assert functions["fmi2DoStep"](fmu.component, 0.0, 0.2, 1) == 0  # the FMI call itself
    finally:
        fmu.fmi2FreeInstance(fmu.component)


def test_problems_names_what_is_gone(monkeypatch):
    from fmpy.ssp import simulation

    monkeypatch.delattr(simulation, "do_step")
    monkeypatch.setattr(simulation, "get_value", lambda fmu, variable: None)
    found = problems(object())
    assert "fmpy.ssp.simulation.do_step is gone" in found
    assert any(p.startswith("fmpy.ssp.simulation.get_value('fmu', 'variable')") for p in found)
    assert "FMU2Slave._functions is gone" in found
