"""The exported autonomous mission in OpenModelica's OMSimulator, compared with our master.

OMSimulator's fixed-step master ("oms-ma") steps every FMU with the previous step's
outputs, the first step with the outputs after initialization: our Jacobi mode. So
over the whole mission (480 s, 2400 steps) it must agree with ``seasquirt run
--mode jacobi`` to rounding: its time is a float sum of h (t_3 = 0.6000000000000001),
which the FMUs' 1e-6 T sample tolerance keeps from changing any sample decision, and
the plant integrates from that time. Allowed: 1e-9 ft in depth, 1e-7 deg in heading
(measured 6.9e-12 ft and 4.1e-10 deg; the controls to the last bit).

The SSP checks (annotation, refused inputs) need no OMSimulator; the runs skip
without its Python package, the command-line run without its binary.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from seasquirt.export import build_plan
from seasquirt.omsimulator import (OMSIMULATOR_INSTALL_HINT, OMSimulatorInputError,
                                   check_ssp_for_omsimulator, read_result_mat,
                                   rows_after_each_step)
from seasquirt.scenario import load_scenario
from seasquirt.ssp import OMS_SSP, SSC, SSD, SSV, run_omsimulator, write_ssp
from tests.support import fly

from .test_hosts import RECORD, T, _difference, _from_after_step, _from_master

pytestmark = pytest.mark.integration

DEPTH_EXACT = 1e-9  # [ft]
HEADING_EXACT = 1e-7  # [deg]
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "oms": OMS_SSP}


def _need_omsimulator():
    pytest.importorskip("OMSimulator", reason=OMSIMULATOR_INSTALL_HINT)


def _omsimulator_binary() -> Path | None:
    """OMSimulator's command-line tool: on PATH, or in the bin/ of its Python package's prefix."""
    found = shutil.which("OMSimulator")
    if found:
        return Path(found)
    try:
        import OMSimulator
    except ImportError:
        return None
    # <prefix>/lib/<arch>/OMSimulator/__init__.py -> <prefix>/bin/OMSimulator
    candidate = Path(OMSimulator.__file__).resolve().parents[3] / "bin" / "OMSimulator"
    return candidate if candidate.exists() else None


@pytest.fixture(scope="module")
def mission(built_fmus, tmp_path_factory):
    """The whole autonomous mission: its SSP and our Jacobi run of it."""
    scenario = load_scenario("autonomous")
    ssp = write_ssp(build_plan(scenario), tmp_path_factory.mktemp("oms") / "autonomous.ssp")
    result = fly(scenario, mode="jacobi")
    return {"ssp": ssp, "stop": scenario.experiment.stop_time,
            "jacobi": _from_master(result, "jacobi", T)}


def _ssd(ssp):
    with zipfile.ZipFile(ssp) as archive:
        return archive.read("SystemStructure.ssd").decode()


@pytest.mark.parametrize("step", [T, T / 4])
def test_export_annotates_the_system_as_omsimulators_fixed_step_master(built_fmus, tmp_path,
                                                                       step):
    scenario = load_scenario("autonomous").with_experiment(stop_time=2.0,
                                                           communication_step=step)
    text = _ssd(write_ssp(build_plan(scenario), tmp_path / "a.ssp"))
    # OMSimulator reads tags by their literal prefixes (no namespace resolution).
    assert "<oms:FixedStepMaster " in text and "<ssc:Annotation type=\"org.openmodelica\">" in text
    system = ET.fromstring(text).find("ssd:System", NS)
    (master,) = system.findall("ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/"
                               "oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    assert master.get("description") == "oms-ma"
    assert float(master.get("stepSize")) == step
    # oms.xsd types it xs:decimal: no exponent.
    assert "e" not in master.get("stepSize").lower()


def _with_parameter(ssp: Path, out: Path, component: str, name: str, type_: str, value: str):
    """A copy of ``ssp`` whose ``component``.ssv also sets ``name`` (of SSV type ``type_``)."""
    resource = f"resources/{component}.ssv"
    with zipfile.ZipFile(ssp) as source, zipfile.ZipFile(out, "w") as target:
        for info in source.infolist():
            data = source.read(info)
            if info.filename == resource:
                ET.register_namespace("ssv", SSV)
                root = ET.fromstring(data)
                parameter = ET.SubElement(root.find("ssv:Parameters", NS),
                                          f"{{{SSV}}}Parameter", name=name)
                ET.SubElement(parameter, f"{{{SSV}}}{type_}", value=value)
                data = ET.tostring(root, xml_declaration=True, encoding="UTF-8")
            target.writestr(info, data)
    return out


def test_the_exported_mission_sets_nothing_omsimulator_would_drop(mission):
    check_ssp_for_omsimulator(mission["ssp"])


def test_a_string_start_is_refused_naming_the_parameter(mission, tmp_path):
    ssp = _with_parameter(mission["ssp"], tmp_path / "s.ssp", "estimator_depth",
                          "parameter_file", "String", "estimates.txt")
    with pytest.raises(OMSimulatorInputError,
                       match=r"estimator_depth\.parameter_file is a String; OMSimulator ignores"):
        run_omsimulator(ssp, 1.0, ["plant.depth"])


def test_a_name_omsimulator_drops_from_the_path_is_refused(mission, tmp_path):
    ssp = _with_parameter(mission["ssp"], tmp_path / "m.ssp", "plant", "model", "Integer", "1")
    with pytest.raises(OMSimulatorInputError, match=r"plant\.model: .*segment 'model'"):
        run_omsimulator(ssp, 1.0, ["plant.depth"])


def test_omsimulator_matches_our_jacobi_master_over_the_mission(mission):
    _need_omsimulator()
    time, values = run_omsimulator(mission["ssp"], mission["stop"], RECORD)
    assert len(time) == round(mission["stop"] / T) and time[-1] == pytest.approx(mission["stop"])
    oms = _from_after_step("omsimulator", T, values)
    for key, bound in (("plant.depth", DEPTH_EXACT), ("plant.heading", HEADING_EXACT),
                       ("controller_depth.control", DEPTH_EXACT),
                       ("controller_heading.control", DEPTH_EXACT),
                       ("mission.heading_command", 0.0)):
        d = _difference(oms, mission["jacobi"], key)
        print(f"omsimulator vs our jacobi, {key}: max |diff| = {np.max(np.abs(d)):.3g}")
        assert len(d) >= mission["stop"] / T - 1
        assert np.max(np.abs(d)) <= bound, key


def test_a_run_leaves_no_temporary_folder(mission, tmp_path):
    _need_omsimulator()
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    script = textwrap.dedent(f"""
        from seasquirt.ssp import run_omsimulator
        time, values = run_omsimulator({str(mission['ssp'])!r}, 1.0, ["plant.depth"])
        assert len(time) == 5, time
    """)
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                               timeout=300, env={**os.environ, "TMPDIR": str(scratch)})
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert list(scratch.iterdir()) == []


def test_the_command_line_tool_runs_the_exported_mission(mission, tmp_path):
    binary = _omsimulator_binary()
    if binary is None:
        pytest.skip("OMSimulator's command-line tool is not installed (docs/hosts.md, OMSimulator)")
    result = tmp_path / "result.mat"
    # A non-Python host: no LD_PRELOAD, no PYTHONPATH (the FMUs find their interpreter).
    environment = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    # For an .ssp the tool applies its own --stopTime (default 1 s) over the SSD's
    # DefaultExperiment; the step comes from the FixedStepMaster annotation.
    completed = subprocess.run([str(binary), f"--tempDir={tmp_path}", f"--resultFile={result}",
                                f"--stopTime={mission['stop']!r}", str(mission["ssp"])],
                               capture_output=True, text=True, timeout=600, env=environment,
                               cwd=tmp_path)
    log = completed.stdout + completed.stderr
    assert completed.returncode == 0, log[-3000:]
    assert "info:    0 errors" in log, log[-3000:]
    steps = round(mission["stop"] / T)
    # Its tool names the signals "<model>.<system>.component.variable", model = system.
    _, values = rows_after_each_step(read_result_mat(result), RECORD,
                                     prefix="autonomous.autonomous", step_size=T, steps=steps)
    cli = _from_after_step("omsimulator cli", T, values)
    for key, bound in (("plant.depth", DEPTH_EXACT), ("plant.heading", HEADING_EXACT)):
        d = _difference(cli, mission["jacobi"], key)
        print(f"omsimulator cli vs our jacobi, {key}: max |diff| = {np.max(np.abs(d)):.3g}")
        assert np.max(np.abs(d)) <= bound, key
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.mat"]
