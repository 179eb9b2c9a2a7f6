"""The README's port tables are the port contract of fmus/common/ports.py."""

from pathlib import Path

from seasquirt_fmus.common import ports

README = Path(__file__).resolve().parents[2] / "README.md"


def test_every_port_is_documented_with_its_unit():
    text = README.read_text()
    for table in (ports.PLANT_INPUTS, ports.PLANT_OUTPUTS, ports.ESTIMATOR_INPUTS,
                  ports.ESTIMATOR_OUTPUTS, ports.CONTROLLER_INPUTS, ports.CONTROLLER_OUTPUTS,
                  ports.MISSION_OUTPUTS):
        for port in table:
            row = f"| `{port.name}` | {port.unit or '-'} | {port.type} | {port.description} |"
            assert row in text, f"README lacks the row of port {port.name!r}"
