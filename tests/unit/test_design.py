"""docs/design.md states the design as the code implements it: its generated tables are current."""

from seasquirt.scenario import load_scenario
from seasquirt_fmus.common import ports
from seasquirt_fmus.common.fmi import DEFAULT_STEP_SIZE, SAMPLE_TOLERANCE

from tests.design_tables import BLOCKS, DESIGN, block_pattern


def _block(name):
    match = block_pattern(name).search(DESIGN.read_text())
    assert match is not None, f"docs/design.md lacks its generated:{name} block"
    return match.group(2).rstrip("\n")


def test_generated_blocks_are_current():
    for name, render in BLOCKS.items():
        assert _block(name) == render(), (
            f"docs/design.md's {name} table is stale: run `python -m tests.design_tables`")


def test_every_port_has_its_row_with_unit_and_type():
    text = _block("ports")
    tables = (ports.PLANT_INPUTS, ports.PLANT_OUTPUTS, ports.ESTIMATOR_INPUTS,
              ports.ESTIMATOR_OUTPUTS, ports.CONTROLLER_INPUTS, ports.CONTROLLER_OUTPUTS,
              ports.MISSION_OUTPUTS)
    for port in (p for table in tables for p in table):
        assert f"| `{port.name}` | {port.unit or '-'} | {port.type} | {port.description} |" in text


def test_the_picture_names_the_echo_the_estimators_identify_from():
    # The data-flow section's claim: the estimator's control input is the plant's held
    # thrust, never the controller's output, in the scenario the design describes.
    scenario = load_scenario("autonomous")
    sources = {c.target: c.source for c in scenario.connections}
    assert sources["estimator_depth.control"] == "plant.thrust_vertical_held"
    assert sources["estimator_heading.control"] == "plant.thrust_differential_held"
    table = _block("connections")
    assert "| `plant.thrust_vertical_held` | `estimator_depth.control` |" in table
    assert "| `plant.thrust_differential_held` | `estimator_heading.control` |" in table


def test_stated_timing_constants_are_the_codes():
    text = DESIGN.read_text()
    assert DEFAULT_STEP_SIZE == 0.2 and "T = 0.2 s" in text
    assert SAMPLE_TOLERANCE == 1e-6 and "10^-6 T" in text
    assert 'stepSize="0.2"' in text


def test_design_never_points_outside_the_repository():
    text = DESIGN.read_text()
    # the team's folder beside the checkout, spelled so that this file does not name it
    outside = "/".join(("..", "shared"))
    assert outside not in text and "DESIGN.md" not in text


def test_eq_2_2_2_and_the_angle_wrap_are_written_once():
    """One implementation each: the reduced model's drag term and the fmod wrap
    live in fmus/common, and every user calls them."""
    import re
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    drag = re.compile(r"a2\s*\*\s*\w+\s*\*\s*(abs\(|abs_)")
    wrap = re.compile(r"math\.fmod\(")
    for path in sorted((root / "fmus").rglob("*.py")) + sorted((root / "orchestrator").rglob("*.py")):
        text = path.read_text()
        if path.name != "reduced_model.py":
            assert not drag.search(text), f"{path.relative_to(root)} writes eq. 2.2.2's drag term"
        if path.name != "angles.py":
            assert not wrap.search(text), f"{path.relative_to(root)} wraps an angle by hand"
