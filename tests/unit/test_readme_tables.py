"""Every FMU readme's parameter table is the one its slave class's declarations render.

The tables are generated (tests/parameter_tables.py, the estimator's by
tests/design_tables.py); these tests fail when a declaration changed and the
readme was not regenerated, and check the renderer against the declarations
themselves, so a row cannot go missing or show another default.
"""

import re

import pytest

from seasquirt.build import discover
from seasquirt_fmus.common.parameters import Choice, Column, Parameter, Table
from seasquirt_fmus.mission.slave import DEFAULT_ROWS, MissionScheduleSlave
from seasquirt_fmus.plant.slave import SeaSquirtPlant

from tests.parameter_tables import (OWN_RENDERER, block_pattern, default_cell, numeric_form,
                                    parameter_row, readme_parameters, readmes, slave_classes,
                                    valid_cell)

ROW_NAME = re.compile(r"^\| `([^`]+)` \|", re.M)


def _block(readme):
    match = block_pattern("parameters").search(readme.read_text())
    assert match is not None, f"{readme} lacks its generated:parameters block"
    return match.group(2).rstrip("\n")


def test_every_registered_readme_has_a_generated_parameter_block():
    # the estimator's is rendered and checked by tests/unit/test_estimator_config.py
    rendered = {path.resolve() for path in readmes() + list(OWN_RENDERER)}
    for spec in discover():
        readme = (spec.source_dir / spec.readme).resolve()
        assert readme in rendered, f"{spec.model_name}: {readme} gets no parameter table"
        _block(readme)


@pytest.mark.parametrize("readme", readmes(), ids=lambda path: path.parent.name)
def test_the_block_is_current(readme):
    assert _block(readme) == readme_parameters(readme), (
        f"{readme}'s parameter table is stale: run `python -m tests.design_tables`")


@pytest.mark.parametrize("readme", readmes(), ids=lambda path: path.parent.name)
def test_every_declared_parameter_and_table_has_a_row(readme):
    named = set(ROW_NAME.findall(_block(readme)))
    for model_name, slave in slave_classes(readme):
        declared = {p.name for p in slave.parameters} | {t.name for t in slave.tables}
        assert declared <= named, f"{model_name}: no row for {sorted(declared - named)}"


def test_the_controller_readme_has_the_shared_table_then_one_per_law():
    readme = next(path for path in readmes() if path.parent.name == "controller")
    block = _block(readme)
    classes = slave_classes(readme)
    headings = re.findall(r"^\*\*(.+)\*\*$", block, re.M)
    assert headings == [f"Common to all {len(classes)}"] + [name for name, _ in classes]
    shared, *own = re.split(r"^\*\*.+\*\*$", block, flags=re.M)[1:]
    common = set.intersection(*({p.name for p in slave.parameters} for _, slave in classes))
    assert "channel" in common and set(ROW_NAME.findall(shared)) == common
    for (model_name, slave), section in zip(classes, own):
        rows = set(ROW_NAME.findall(section))
        assert rows == {p.name for p in slave.parameters} - common, model_name
        assert rows or section.strip() == "None of its own.", model_name


def test_a_choice_shows_its_item_and_value_and_the_legend():
    dynamics = next(p for p in SeaSquirtPlant.parameters if p.name == "dynamics")
    assert default_cell(dynamics) == "sixdof (1)"
    assert valid_cell(dynamics) == "1 = sixdof, 2 = reduced"
    choice = Parameter("side", "port", "Which side", choices=Choice("Side", ("bow", "port")))
    assert parameter_row(choice) == "| `side` | Integer | port (2) | - | 1 = bow, 2 = port | " \
        "Which side |"


def test_a_range_and_the_set_bounds_are_both_shown():
    sample_time = next(p for p in SeaSquirtPlant.parameters if p.name == "sample_time")
    assert valid_cell(sample_time) == "> 0; set: [0.001, 10]"
    open_ended = Parameter("delay", 1.5, "Delay", unit="s", bounds=(0.0, None))
    assert parameter_row(open_ended) == "| `delay` | Real | 1.5 | s | set: [0, ...] | Delay |"


def test_a_table_names_its_numeric_variables_and_its_text_form():
    (schedule,) = MissionScheduleSlave.tables
    assert numeric_form(schedule) == (
        "`schedule_rows` (Integer, the rows used) and `schedule[i,j]` (Real, i = 1..64, "
        "j = 1..4: time, depth, heading, speed)")
    # the names the FMU declares are the ones the readme gives
    declared = {p.name for p in schedule.parameters()}
    assert {"schedule", "schedule_rows", "schedule[1,1]", "schedule[64,4]"} <= declared
    row = next(line for line in _block(next(p for p in readmes() if p.parent.name == "mission"))
               .splitlines() if line.startswith("| `schedule` |"))
    assert f"{len(DEFAULT_ROWS)} rows: 0 5 0 0; 20 6 0 0; 60 4 0 0; 100 5 0 0" in row
    assert schedule.text_form in row and "replaces the numbers" in row


def test_a_table_of_vectors_and_a_one_row_table():
    kind = Choice("Kind", ("a", "b"))
    columns = Table("pairs", "Pairs", columns=(Column("kind", choices=kind), Column("value")),
                    parse=None, max_rows=3)
    assert numeric_form(columns) == ("`pairs_rows` (Integer, the rows used) and "
                                     "`pairs_kind[i]` (Integer) and `pairs_value[i]` (Real), "
                                     "i = 1..3")
    assert {p.name for p in columns.parameters()} >= {"pairs_kind[3]", "pairs_value[1]"}
    vector = Table("gains", "Gains", columns=(Column("k1"), Column("k2")), parse=None)
    assert numeric_form(vector) == "`gains[j]` (Real, j = 1..2: k1, k2)"
    assert {p.name for p in vector.parameters()} == {"gains", "gains[1]", "gains[2]"}


def test_the_plants_coefficient_names_are_listed_with_their_values():
    block = _block(next(path for path in readmes() if path.parent.name == "plant"))
    (overrides,) = [t for t in SeaSquirtPlant.tables if t.name == "coefficient_overrides"]
    names = overrides.columns[0].choices
    assert f"{names.value('Z_ww')} = Z_ww" in block
    assert f"1 = {names.items[0]}, 2 = {names.items[1]}," in block
