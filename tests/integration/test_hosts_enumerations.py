"""What libcosim and Ecos apply to a choice parameter: the measurement behind writing Integers.

One pythonfmu FMU copies its parameter ``pick`` (start 1) to its output ``y``
at every step; a second copy declares ``pick`` an FMI 2.0 Enumeration (items
1, 2, 3) instead of an Integer, with the same binary. An SSP sets ``pick`` to 3
through a component-level parameter set, as ``seasquirt export ssp`` does, once
as ``ssv:Integer`` and once as ``ssv:Enumeration``. Each run is a child
process: libcosim aborts its process on an ``ssv:Enumeration``.

Measured (libcosimpy 0.0.6, ecospy 0.7.2): only an Integer variable set by
``ssv:Integer`` reaches the FMU, in both hosts; an Enumeration variable keeps its
start whatever the file says (both hosts drop FMI 2.0 Enumeration variables),
and an ``ssv:Enumeration`` element stops both hosts. So the export writes a
choice as the Integer of its item (:mod:`seasquirt.export_plan`), and a host
flies the scenario only when the FMU declares its choices as Integers.
"""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import textwrap
import zipfile

import pytest
from fmpy import read_model_description

from tests.own_fmus import pythonfmu_build

pytestmark = pytest.mark.integration

HOSTS = {"libcosim": "libcosimpy", "ecos": "ecospy"}
SET_TO = 3  # the value the SSP gives pick; its start is 1

SLAVE = textwrap.dedent("""
    from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


    class Pick(Fmi2Slave):
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.pick = 1
            self.y = 0.0
            self.register_variable(Integer("pick", causality=Fmi2Causality.parameter,
                                           variability=Fmi2Variability.fixed))
            self.register_variable(Real("y", causality=Fmi2Causality.output))

        def do_step(self, current_time, step_size):
            self.y = float(self.pick)
            return True
""")

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="probe"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
 <ssd:System name="probe"><ssd:Elements>
  <ssd:Component name="pick" type="application/x-fmu-sharedlibrary"
                 source="resources/Pick.fmu">
   <ssd:Connectors>
    <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
   </ssd:Connectors>
   <ssd:ParameterBindings>
    <ssd:ParameterBinding source="resources/pick.ssv"/>
   </ssd:ParameterBindings>
  </ssd:Component>
 </ssd:Elements></ssd:System>
 <ssd:DefaultExperiment startTime="0.0" stopTime="1.0"><ssd:Annotations>
  <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>
   <osp:FixedStepAlgorithm baseStepSize="0.2"/></osp:Algorithm></ssc:Annotation>
 </ssd:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""

SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="probe"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
 <ssv:Parameters><ssv:Parameter name="pick"><ssv:{element} value="{value}"/></ssv:Parameter>
 </ssv:Parameters>
</ssv:ParameterSet>
"""

RUN = textwrap.dedent("""
    import sys
    from seasquirt.ecos import run_ecos
    from seasquirt.ssp import run_libcosim
    host, ssp = sys.argv[1], sys.argv[2]
    run = run_libcosim if host == "libcosim" else run_ecos
    _, values = run(ssp, 1.0, ["pick.y"])
    print("y =", values["pick.y"][-1])
""")


@pytest.fixture(scope="module")
def probes(tmp_path_factory):
    """{"Integer": FMU, "Enumeration": FMU}: one binary, two declarations of ``pick``."""
    folder = tmp_path_factory.mktemp("pick")
    (folder / "pick.py").write_text(SLAVE)
    integer = pythonfmu_build(folder / "pick.py", folder / "integer" / "Pick.fmu")
    with zipfile.ZipFile(integer) as archive:
        entries = {info.filename: archive.read(info.filename) for info in archive.infolist()}
    xml = entries["modelDescription.xml"].decode()
    xml = xml.replace('<Integer start="1"/>', '<Enumeration declaredType="Pick" start="1"/>')
    items = "".join(f'<Item name="item{n}" value="{n}"/>' for n in (1, 2, 3))
    types = (f'<TypeDefinitions><SimpleType name="Pick"><Enumeration>{items}</Enumeration>'
             "</SimpleType></TypeDefinitions>")
    xml = re.sub(r"<CoSimulation[^>]*/>", lambda match: match.group(0) + types, xml)
    entries["modelDescription.xml"] = xml.encode()
    enumeration = folder / "enumeration" / "Pick.fmu"
    enumeration.parent.mkdir()
    with zipfile.ZipFile(enumeration, "w") as archive:
        for name, data in entries.items():
            archive.writestr(name, data)
    (pick,) = [v for v in read_model_description(str(enumeration)).modelVariables
               if v.name == "pick"]
    assert pick.type == "Enumeration" and len(pick.declaredType.items) == 3
    return {"Integer": integer, "Enumeration": enumeration}


def _fly(host, fmu, element, value, tmp_path):
    """(return code, y after the run or None, stderr) of ``host`` on a one-FMU SSP."""
    if importlib.util.find_spec(HOSTS[host]) is None:
        pytest.skip(f"{host} ({HOSTS[host]}) is in the hosts extra: "
                    "pip install 'seasquirt-fmi[hosts]'")
    ssp = tmp_path / f"{host}-{element}.ssp"
    with zipfile.ZipFile(ssp, "w") as archive:
        archive.writestr("SystemStructure.ssd", SSD)
        archive.writestr("resources/pick.ssv", SSV.format(element=element, value=value))
        archive.write(fmu, "resources/Pick.fmu")
    done = subprocess.run([sys.executable, "-c", RUN, host, str(ssp)], capture_output=True,
                          text=True, timeout=120)
    found = re.search(r"^y = (\S+)$", done.stdout, re.M)
    return done.returncode, float(found.group(1)) if found else None, done.stderr


@pytest.mark.parametrize("host", list(HOSTS))
def test_an_integer_variable_takes_an_ssv_integer(host, probes, tmp_path):
    code, y, stderr = _fly(host, probes["Integer"], "Integer", SET_TO, tmp_path)
    assert (code, y) == (0, float(SET_TO)), stderr[-2000:]


@pytest.mark.parametrize("host", list(HOSTS))
def test_an_enumeration_variable_keeps_its_start_under_an_ssv_integer(host, probes, tmp_path):
    code, y, stderr = _fly(host, probes["Enumeration"], "Integer", SET_TO, tmp_path)
    # The host flies, warning that it has no such variable, and the FMU keeps pick = 1.
    assert (code, y) == (0, 1.0), stderr[-2000:]


@pytest.mark.parametrize("host", list(HOSTS))
@pytest.mark.parametrize("value", ["item3", str(SET_TO)])
def test_an_ssv_enumeration_stops_the_host(host, value, probes, tmp_path):
    code, y, _ = _fly(host, probes["Enumeration"], "Enumeration", value, tmp_path)
    assert code != 0 and y is None
