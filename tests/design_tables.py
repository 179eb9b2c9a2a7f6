"""The generated tables of docs/design.md and of every FMU readme.

The port tables are rendered from ``fmus/common/ports.py`` (the tables the slave
classes register their variables from), the connection table from the built-in
``autonomous`` scenario (the connections the master wires), the estimator's
parameter table from the declarations of ``fmus/estimator/config.py``, every
other FMU readme's from its slave class's ``parameters`` and ``tables``
(``tests/parameter_tables.py``). tests/unit/test_design.py,
tests/unit/test_estimator_config.py and tests/unit/test_readme_tables.py check
that the documents hold exactly these blocks; after changing a port, the
scenario or a parameter, regenerate them with::

    .venv/bin/python -m tests.design_tables
"""

from __future__ import annotations

from dataclasses import fields
from functools import partial
import re
import sys
from pathlib import Path

from seasquirt.scenario import load_scenario
from seasquirt_fmus.common import ports
from seasquirt_fmus.estimator.config import (CHANNEL_DEFAULTS, ESTIMATOR_TABLES,
                                             EstimatorConfig, channel_default, fmi_type)
from seasquirt_fmus.estimator.declarations import declared_fields
from seasquirt_fmus.estimator.parts import PARTS

from tests.parameter_tables import block_pattern, readme_parameters, readmes

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "docs" / "design.md"
ESTIMATOR_README = ROOT / "fmus" / "estimator" / "readme.md"

# (heading, inputs, outputs) in the order of the data flow
PORT_TABLES = (
    ("MissionSchedule", (), ports.MISSION_OUTPUTS),
    ("SeaSquirtPlant", ports.PLANT_INPUTS, ports.PLANT_OUTPUTS),
    ("SeaSquirtEstimator (one instance per channel, parameter `channel` = `depth` | `heading`)",
     ports.ESTIMATOR_INPUTS, ports.ESTIMATOR_OUTPUTS),
    ("PolePlacementController, LQGController, SlidingModeController, RobustController "
     "(identical ports, parameter `channel`)", ports.CONTROLLER_INPUTS, ports.CONTROLLER_OUTPUTS),
)


def _rows(kind, table):
    lines = [f"| {kind} | unit | type | meaning |", "|---|---|---|---|"]
    for port in table:
        lines.append(f"| `{port.name}` | {port.unit or '-'} | {port.type} | {port.description} |")
    return lines


def port_tables() -> str:
    """Markdown tables of every FMU kind's inputs and outputs, from ports.py."""
    lines = []
    for heading, inputs, outputs in PORT_TABLES:
        lines += [f"**{heading}**", ""]
        if inputs:
            lines += _rows("input", inputs) + [""]
        lines += _rows("output", outputs) + [""]
    return "\n".join(lines).rstrip("\n")


def connection_table(scenario_name: str = "autonomous") -> str:
    """Markdown table of a scenario's connections, wildcards expanded over ports.py."""
    scenario = load_scenario(scenario_name)
    estimator_outputs = {p.name for p in ports.ESTIMATOR_OUTPUTS}
    lines = [f"| from (output) | to (input) | step of `{scenario_name}`'s order |",
             "|---|---|---|"]
    position = {name: index + 1 for index, name in enumerate(scenario.order)}
    for connection in scenario.connections:
        target = connection.target_component
        if connection.source_variable == "*":
            shared = [p.name for p in ports.CONTROLLER_INPUTS if p.name in estimator_outputs]
            source = f"`{connection.source_component}.*` ({len(shared)} ports: " + \
                ", ".join(f"`{n}`" for n in shared) + ")"
            destination = f"`{target}.*` (the same names)"
        else:
            source, destination = f"`{connection.source}`", f"`{connection.target}`"
        lines.append(f"| {source} | {destination} | {position[target]}. {target} |")
    return "\n".join(lines)


def _number(value) -> str:
    # three significant digits, without the exponent .3g gives 3240
    return f"{float(f'{value:.3g}'):g}"


def _default_cell(spec) -> str:
    if spec.metadata["channel_default"]:
        depth, heading = (channel_default(spec, channel) for channel in CHANNEL_DEFAULTS)
        return f"-1: {_number(depth)} / {_number(heading)}"
    value = spec.default
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return _number(value) if isinstance(value, float) else str(value)


def _unit_cell(spec) -> str:
    units = spec.metadata["channel_units"]
    if units:
        return " / ".join(units) if units[0] != units[1] else units[0]
    return spec.metadata["unit"] or "-"


def _valid_cell(spec) -> str:
    meta = spec.metadata
    parts = []
    if meta["choices"]:
        parts.append(meta["choices"].legend())
    if meta["valid"]:
        parts.append(meta["valid"] + (f" or {meta['also'][0]:g}" if meta["also"] else ""))
    if meta["bounds"]:
        low, high = meta["bounds"]
        parts.append(f"set: [{'...' if low is None else f'{low:g}'}, "
                     f"{'...' if high is None else f'{high:g}'}]")
    return "; ".join(parts) or "-"


def parameter_table() -> str:
    """fmus/estimator/readme.md's table of every parameter, from config.py's declarations."""
    lines = ["| parameter | type | default | unit | valid | meaning |",
             "|---|---|---|---|---|---|"]
    for spec in fields(EstimatorConfig):
        if spec.metadata["table"]:
            lines.append(_table_row(spec))
            continue
        meaning = spec.metadata["description"].replace("|", "\\|")
        lines.append(f"| `{spec.name}` | {fmi_type(spec)} | {_default_cell(spec)} | "
                     f"{_unit_cell(spec)} | {_valid_cell(spec)} | {meaning} |")
    return "\n".join(lines)


def parts_table() -> str:
    """fmus/estimator/readme.md's table of the options, from each part's declarations."""
    lines = ["| option | module | switch | parameters |", "|---|---|---|---|"]
    for part in PARTS:
        config_class = part.config_class
        module = config_class.__module__.split("seasquirt_fmus.estimator.", 1)[1]
        # the sub-config's first docstring line: "<what>; on while <rule>"
        summary = config_class.__doc__.strip().splitlines()[0].rstrip(".").replace("``", "`")
        switch = summary.split("; ", 1)[-1]
        names = " ".join(f"`{spec.name}`" for spec in declared_fields(config_class))
        lines.append(f"| {part.name} | `{module.replace('.', '/')}.py` | {switch} | {names} |")
    return "\n".join(lines)


def _table_row(spec) -> str:
    """A field filled by a table: its String and numeric variables in one row."""
    table = next(t for t in ESTIMATOR_TABLES if t.name == spec.name)
    numbers = f"`{table.cell_name(1, 1)}` ... `{table.cell_name(1, len(table.columns))}`"
    default = " ".join(_number(v) for v in spec.default)
    meaning = (f"{spec.metadata['description']}; as Reals {numbers}, or as the String "
               f"`{table.name}` {table.text_form} (non-empty replaces the Reals)")
    return f"| `{spec.name}` | Real table | {default} | - | - | {meaning} |"


BLOCKS = {"ports": port_tables, "connections": connection_table}
ESTIMATOR_BLOCKS = {"parameters": parameter_table, "parts": parts_table}
# document -> its generated blocks
DOCUMENTS = {DESIGN: BLOCKS, ESTIMATOR_README: ESTIMATOR_BLOCKS}
# every other FMU readme: its parameter table from its slave class (tests/parameter_tables.py)
DOCUMENTS.update({readme: {"parameters": partial(readme_parameters, readme)}
                  for readme in readmes()})


def regenerate(path: Path = DESIGN, blocks=None) -> bool:
    """Rewrite every generated block of ``path``; return whether anything changed."""
    text = path.read_text()
    new = text
    for name, render in (blocks or DOCUMENTS[path]).items():
        new, count = block_pattern(name).subn(
            lambda match: match.group(1) + render() + "\n" + match.group(3), new)
        if count != 1:
            raise SystemExit(f"{path}: expected one generated:{name} block, found {count}")
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":
    for document in DOCUMENTS:
        state = "updated" if regenerate(document) else "up to date"
        print(f"{document.relative_to(ROOT)}: {state}")
    sys.exit(0)
