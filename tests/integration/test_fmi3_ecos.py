"""The FMI 3.0 twins in Ecos (ecospy), against the FMI 2.0 FMUs in the same host.

Ecos loads FMI 3.0 FMUs but registers no Enumeration variable, so a choice
cannot be set there (the test pins that); with every choice at its default the
autonomous scenario (its other parameters, seeds and connections, read from the
scenario file) must fly the same in Ecos from either generation, bit for bit:
the twins run the same code through the same FMI 2.0 runtime. Skipped where
ecospy is not installed.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from seasquirt.fmi3_build import fmi3_dir
from seasquirt.scenario import component_seed
from tests.fmi3_harness import SCENARIO, twins

pytestmark = pytest.mark.integration

STOP, T = 120.0, 0.2  # [s]
KEYS = ("plant.depth", "plant.heading", "controller_depth.control",
        "controller_heading.control", "estimator_depth.b2", "estimator_heading.b2")
_CONNECT = {"Float64": "make_real_connection", "Real": "make_real_connection",
            "Boolean": "make_bool_connection", "Int32": "make_int_connection",
            "Integer": "make_int_connection"}


@pytest.fixture(scope="module")
def ecospy():
    from seasquirt.ecos import load_ecospy
    try:
        return load_ecospy()
    except (ImportError, OSError) as missing:
        pytest.skip(f"ecospy does not load ({missing}): pip install 'seasquirt-fmi[hosts]'")


@pytest.fixture(scope="module")
def folders(built_fmus):
    """(FMI 2.0 folder, FMI 3.0 folder) of the session's FMUs and their twins."""
    twins(built_fmus)
    fmi2 = next(iter(built_fmus.values())).parent
    return fmi2, fmi3_dir(fmi2)


def _fly(ecospy, folder: Path, *, choices: bool) -> dict:
    """{key: value after each step} of KEYS, autonomous flown in Ecos from ``folder``."""
    from ecospy.EcosSimulationStructure import EcosSimulationStructure

    scenario = tomllib.loads(SCENARIO.read_text())
    structure = EcosSimulationStructure()
    variables, parameters = {}, {}
    for name in scenario["order"]:
        component = scenario["components"][name]
        path = folder / f"{component['fmu']}.fmu"
        structure.add_model(name, str(path))
        declared = {v.name: v for v in read_model_description(str(path)).modelVariables}
        variables[name] = declared
        values = dict(component.get("parameters", {}))
        if "seed" in declared:
            values.setdefault("seed", component_seed(scenario["experiment"]["seed"], name))
        for key, value in values.items():
            if isinstance(value, str) and f"{key}_text" in declared:
                key = f"{key}_text"  # FMI 3.0: the table's array has its name
            variable = declared[key]
            if variable.type in ("Enumeration", "Integer") and isinstance(value, str):
                if not choices:
                    continue
                value = next(int(i.value) for i in variable.declaredType.items
                             if i.name == value)
            parameters[f"{name}::{key}"] = (float(value) if variable.type in ("Real", "Float64")
                                            else value)
    structure.add_parameter_set("initial", parameters)
    explicit = [(c["from"], c["to"]) for c in scenario["connections"]
                if not c["from"].endswith(".*")]
    targets = {target for _, target in explicit}
    pairs = []
    for c in scenario["connections"]:
        if c["from"].endswith(".*"):
            source, target = c["from"][:-2], c["to"][:-2]
            pairs += [(f"{source}.{n}", f"{target}.{n}") for n, v in variables[source].items()
                      if v.causality == "output" and n in variables[target]
                      and variables[target][n].causality == "input"
                      and f"{target}.{n}" not in targets]
    for source, target in pairs + explicit:
        component, name = source.split(".")
        getattr(structure, _CONNECT[variables[component][name].type])(
            source.replace(".", "::"), target.replace(".", "::"))
    simulation = ecospy.EcosSimulation(structure=structure, step_size=T)
    try:
        assert simulation.init(parameter_set="initial"), ecospy.EcosLib.get_last_error()
        steps = round(STOP / T)
        values = {k: np.zeros(steps) for k in KEYS}
        for n in range(steps):
            simulation.step()
            for key in KEYS:
                values[key][n] = simulation.get_real(key.replace(".", "::"))
        simulation.terminate()
    finally:
        simulation.free()
    return values


def test_ecos_flies_the_fmi3_twins_as_the_fmi2_fmus_bit_for_bit(ecospy, folders):
    ecospy.EcosLib.set_log_level("err")
    fmi2 = _fly(ecospy, folders[0], choices=False)
    fmi3 = _fly(ecospy, folders[1], choices=False)
    for key in KEYS:
        assert np.array_equal(fmi2[key], fmi3[key]), (key, np.max(np.abs(fmi2[key] - fmi3[key])))
    # the loop flew: the depth went from 5 ft to the mission's 6 ft step at 20 s and back
    assert abs(fmi3["plant.depth"][round(100.0 / T)] - 4.0) < 0.5  # [ft] the 4 ft row at 80 s


def test_ecos_cannot_set_an_fmi3_enumeration(ecospy, folders):
    """The reason the hosts.md tells Ecos users to take the FMI 2.0 FMUs for choices."""
    ecospy.EcosLib.set_log_level("err")
    with_choices = _fly(ecospy, folders[1], choices=True)
    defaults = _fly(ecospy, folders[1], choices=False)
    # channel = "heading" never reaches the heading estimator and controller: the same run
    for key in KEYS:
        assert np.array_equal(with_choices[key], defaults[key]), key
    assert not np.any(with_choices["plant.heading"])  # [deg] never turns from 0
