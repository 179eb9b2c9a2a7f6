"""``seasquirt new controller NAME``: a pythonfmu controller to start from, and a scenario.

The controller's ports are generated from the port contract (``CONTROLLER_INPUTS`` and
``CONTROLLER_OUTPUTS`` of ``seasquirt_fmus/common/ports.py``), every input with its description
and its unit on the chosen channel, Booleans discrete (pythonfmu's default variability,
continuous, is invalid for a Boolean and fmpy refuses such an FMU). The thrust map and the
other helpers the built-in controllers call are copied in from their source with
:func:`inspect.getsource`, because a user's FMU cannot import ``seasquirt_fmus``. The law is a
fixed-gain PD on the estimator's state that flies the autonomous mission out of the box.

Every contract input is declared, also those the PD does not read: the scenarios feed the
controller through the wildcard ``estimator_<channel>.* -> controller_<channel>.*``, and the
master warns about a contract input the FMU lacks, so a template that declared only the PD's
inputs would start every user with warnings and hide what the estimator offers.

The file texts are in ``orchestrator/templates/`` (:class:`string.Template`).
"""

from __future__ import annotations

import argparse
import ast
import inspect
import keyword
import os
import shlex
import sys
import textwrap
from importlib.resources import files
from pathlib import Path
from string import Template

from seasquirt_fmus.common.angles import wrap_deg, wrap_period
from seasquirt_fmus.common.model_description import UNIT_DEFINITIONS
from seasquirt_fmus.common.ports import CONTROLLER_INPUTS, CONTROLLER_OUTPUTS
from seasquirt_fmus.common.thrust_map import delivered_thrust, thrust_command
from seasquirt_fmus.controller.law_common import saturate
from seasquirt_fmus.controller.mixing import mix_heading

__all__ = ["TemplateError", "write_controller", "render_controller", "render_scenario",
           "next_commands", "check_name", "CHANNELS", "CHANNEL_UNITS", "LAW_READS", "GAINS",
           "register"]

CHANNELS = ("depth", "heading")
LINE_LIMIT = 100  # [characters] the longest line the generated files may have

# The unit on each channel (depth, heading) of the contract inputs whose modelDescription unit
# is "-" (the channel decides it). b1 ... b2 are eq. 2.2.2's, hb1 ... hb2 on heading.
CHANNEL_UNITS = {
    "state_estimate": ("ft", "deg"), "rate_estimate": ("ft/s", "deg/s"),
    "b1": ("ft/lbf", "deg/lbf"), "a1": ("-", "-"), "a2": ("s/ft", "s/deg"),
    "b2": ("ft/s/lbf", "deg/s/lbf"), "reference": ("ft", "deg"), "desired": ("ft", "deg"),
    "desired_rate": ("ft/s", "deg/s"), "desired_next": ("ft", "deg"),
    "desired_rate_next": ("ft/s", "deg/s"), "measurement_rate": ("ft/s", "deg/s"),
    "measurement": ("ft", "deg"),
}

# The inputs the template's PD reads on each channel (the unit tests check the law against it).
_PD_INPUTS = {"state_estimate", "rate_estimate", "c", "desired", "desired_rate",
              "forward_setpoint_error", "reverse_setpoint_error"}
LAW_READS = {"depth": frozenset(_PD_INPUTS), "heading": frozenset(_PD_INPUTS | {"speed"})}

# What an input the PD leaves alone is there for, where a word helps.
_UNUSED_NOTES = {
    "safety_net_active": "the built-in laws fall back to a robust law while true",
    "speed": "the heading channel's forward thrust offset",
    "desired_next": "sliding mode reads it",
    "thrust_time_constant": "0 unless the estimator models a lag",
}

# The PD's gains on each channel: (kp, its unit, kd, its unit). Depth: 8 lbf/ft and 12 lbf s/ft
# place the identified model's poles at 0.822 +- 0.044j; heading: the gains that place the
# nominal heading model's there (the unit tests compute both).
GAINS = {"depth": (8.0, "lbf/ft", 12.0, "lbf s/ft"),
         "heading": (0.068, "lbf/deg", 0.12, "lbf s/deg")}

_OUTPUT_NOTES = {
    "depth": {"control": "the thruster command to plant.thrust_vertical",
              "thrust_port": "0; the depth controller leaves the horizontal thrusters alone",
              "thrust_starboard": "0, as thrust_port",
              "robust_active": "false; this law has no fallback"},
    "heading": {"control": "the Delta T the thrusters get after the mixing",
                "thrust_port": "to plant.thrust_port",
                "thrust_starboard": "to plant.thrust_starboard",
                "robust_active": "false; this law has no fallback"},
}

# The functions each channel's controller calls, copied in from their source.
_HELPERS = {"depth": (saturate, delivered_thrust, thrust_command),
            "heading": (saturate, wrap_period, wrap_deg, delivered_thrust, thrust_command,
                        mix_heading)}
_HELPER_NOTES = {"delivered_thrust": "not called by the law; the map thrust_command inverts"}


class TemplateError(ValueError):
    """A name, channel or folder ``seasquirt new controller`` cannot write; the message says why."""


def _template(name: str) -> Template:
    return Template(files("seasquirt").joinpath("templates", name).read_text(encoding="utf-8"))


def _literal(text: str) -> str:
    """``text`` as a double-quoted Python string literal (the descriptions are plain ASCII)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _call(head: str, description: str, indent: str) -> list[str]:
    """``head`` + the description literal + ")", wrapped into literals under LINE_LIMIT."""
    line = f"{indent}{head}{_literal(description)})"
    if len(line) <= LINE_LIMIT:
        return [line]
    inner = indent + " " * (head.index("(") + 1)
    width = LINE_LIMIT - len(inner) - 1  # room for a literal and its "," or ")"
    lines, chunk = [f"{indent}{head}".rstrip()], ""
    for word in description.split(" "):
        if chunk and len(_literal(chunk + word)) > width:
            lines.append(inner + _literal(chunk))
            chunk = ""
        chunk += word + " "
    lines.append(inner + _literal(chunk.rstrip()) + ")")
    return lines


def _comment(text: str, indent: str) -> list[str]:
    """``text`` as comment lines under LINE_LIMIT."""
    return textwrap.wrap(text, LINE_LIMIT, initial_indent=f"{indent}# ",
                         subsequent_indent=f"{indent}#   ", break_on_hyphens=False)


def _inputs_block(channel: str) -> str:
    column = CHANNELS.index(channel)
    lines = []
    for port in CONTROLLER_INPUTS:
        unit = port.unit or CHANNEL_UNITS.get(port.name, ("-", "-"))[column]
        if port.type == "Boolean":
            unit = "Boolean"
        elif port.unit == "" and unit != "-":
            unit = f"{unit} on this channel"
        if port.name in LAW_READS[channel]:
            use = "read by the law"
        else:
            note = _UNUSED_NOTES.get(port.name)
            use = "not read by this law" + (f"; {note}" if note else "")
        lines.extend(_comment(f"{port.name} [{unit}]: {use}", " " * 8))
        head = f'self._input("{port.name}", {port.type}, "{port.unit}", '
        lines.extend(_call(head, port.description, " " * 8))
    return "\n".join(lines)


def _outputs_block(channel: str) -> str:
    lines = []
    for port in CONTROLLER_OUTPUTS:
        unit = port.unit or ("Boolean" if port.type == "Boolean" else "-")
        lines.extend(_comment(f"{port.name} [{unit}]: {_OUTPUT_NOTES[channel][port.name]}",
                              " " * 8))
        head = f'self._output("{port.name}", {port.type}, "{port.unit}", '
        lines.extend(_call(head, port.description, " " * 8))
    return "\n".join(lines)


def _parameters(channel: str) -> list[tuple]:
    """(name, start, unit, description) of the template's parameters on ``channel``."""
    kp, kp_unit, kd, kd_unit = GAINS[channel]
    control = "vertical thrust T_v" if channel == "depth" else "differential thrust T_p - T_s"
    parameters = [("sample_time", 0.2, "s", "Sampling period T; the law acts at multiples of it"),
                  ("thrust_limit", 5.0, "lbf", f"Limit on the {control} the law asks for")]
    if channel == "heading":
        parameters.append(("thruster_limit", 5.0, "lbf", "Limit on each of T_p and T_s"))
    parameters += [("position_gain", kp, "", f"PD gain kp on the position error [{kp_unit}]"),
                   ("rate_gain", kd, "", f"PD gain kd on the rate error [{kd_unit}]")]
    return parameters


def _parameters_block(channel: str) -> str:
    lines = []
    for name, start, unit, description in _parameters(channel):
        lines.extend(_call(f'self._parameter("{name}", {start!r}, "{unit}", ', description,
                           " " * 8))
    return "\n".join(lines)


def _units_literal(channel: str) -> str:
    used = {p.unit for p in CONTROLLER_INPUTS + CONTROLLER_OUTPUTS if p.unit}
    used |= {unit for _, _, unit, _ in _parameters(channel) if unit}
    rows = [f"    {name!r}: ({UNIT_DEFINITIONS[name][0]!r}, {UNIT_DEFINITIONS[name][1]!r}),"
            for name in sorted(used)]
    return "{\n" + "\n".join(rows) + "\n}"


def _helpers_block(channel: str) -> str:
    blocks = []
    for function in _HELPERS[channel]:
        note = _HELPER_NOTES.get(function.__name__)
        header = f"{function.__module__}.{function.__name__}" + (f"; {note}" if note else "")
        blocks.append("\n".join(_comment(header, "")) + "\n"
                      + inspect.getsource(function).rstrip() + "\n")
    return "\n\n".join(blocks)


def _check_channel(channel: str) -> None:
    if channel not in CHANNELS:
        raise TemplateError(f"channel {channel!r} is not one of {list(CHANNELS)}")


def render_controller(name: str, channel: str = "depth") -> str:
    """The source of the controller FMU ``name`` for ``channel`` (``NAME.py``)."""
    _check_channel(channel)
    positive = tuple(p[0] for p in _parameters(channel) if p[2])  # T and the limits, not gains
    return _template("controller.py.tmpl").substitute(
        name=name, channel=channel, units=_units_literal(channel),
        parameters=_parameters_block(channel), inputs=_inputs_block(channel),
        outputs=_outputs_block(channel), positive_parameters=repr(positive),
        law=_template(f"law_{channel}.py.tmpl").substitute().rstrip("\n"),
        helpers=_helpers_block(channel))


def render_scenario(name: str, channel: str = "depth") -> str:
    """The scenario that flies ``name`` as ``controller_<channel>`` (``NAME.toml``)."""
    _check_channel(channel)
    return _template("scenario.toml.tmpl").substitute(name=name, channel=channel)


def _reserved_names() -> frozenset:
    """Names a controller may not take: what the generated module itself defines or imports,
    and modules pythonfmu's builder would import in its place (it imports ``NAME``)."""
    tree = ast.parse(render_controller("ControllerNamePlaceholder", "heading"))
    defined = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            defined.update((alias.asname or alias.name).split(".")[0] for alias in node.names)
        elif isinstance(node, ast.Assign):
            defined.update(t.id for t in node.targets if isinstance(t, ast.Name))
    defined.discard("ControllerNamePlaceholder")
    return frozenset(defined | set(sys.stdlib_module_names) | set(sys.builtin_module_names)
                     | {"pythonfmu"})


def check_name(name: str) -> str:
    """``name`` if it can name the class, the module and the FMU; else TemplateError."""
    if not (name.isascii() and name.isidentifier()) or keyword.iskeyword(name):
        raise TemplateError(f"controller name {name!r} must be a Python identifier (letters, "
                            "digits, _; not starting with a digit; not a keyword), e.g. "
                            "MyDepthPD: it names the class, the module and the FMU")
    if name in _reserved_names():
        raise TemplateError(f"controller name {name!r} is taken (a Python module or a name "
                            "the generated file uses); choose another, e.g. My" + name[:1].upper()
                            + name[1:])
    return name


def write_controller(name: str, *, directory: Path | str = ".", channel: str = "depth"
                     ) -> list[Path]:
    """Write ``NAME.py`` and ``NAME.toml`` into ``directory``; never overwrite a file.

    Returns the paths written. TemplateError when the name or channel is not usable, a file
    exists already (nothing is written then) or the directory is a file.
    """
    check_name(name)
    _check_channel(channel)
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise TemplateError(f"--dir {str(directory)!r} is a file, not a folder")
    texts = {directory / f"{name}.py": render_controller(name, channel),
             directory / f"{name}.toml": render_scenario(name, channel)}
    existing = [str(path) for path in texts if path.exists()]
    if existing:
        raise TemplateError(f"{', '.join(existing)} exists already; not overwritten (remove "
                            "it, or choose another NAME or --dir)")
    directory.mkdir(parents=True, exist_ok=True)
    for path, text in texts.items():
        with open(path, "x", encoding="utf-8") as file:  # "x": a file that appeared meanwhile
            file.write(text)
    return list(texts)


def next_commands(name: str, channel: str = "depth") -> list[tuple[str, str]]:
    """The commands that build, check, fly and grade ``name``, each with what it does."""
    return [(f"pythonfmu build -f {name}.py", f"writes {name}.fmu"),
            (f"seasquirt check {name}.fmu --channel {channel}",
             "ports, validation and a live test"),
            (f"seasquirt run {name}.toml", "flies the autonomous mission"),
            (f"seasquirt grade {name}.fmu --channel {channel} --runs 60",
             "against PP, LQG and SM")]


def _report(paths: list[Path], name: str, channel: str, directory: Path) -> str:
    lines = [f"Wrote the {channel} controller {name}:"]
    lines += [f"  {path}" for path in paths]
    here = Path(os.path.abspath(directory)) == Path.cwd()
    lines.append("Next:" if here else f"Next, in {directory}:")
    commands = ([] if here else [(f"cd {shlex.quote(str(directory))}", "")]) \
        + next_commands(name, channel)
    width = max(len(command) for command, _ in commands)
    lines += [f"  {command:<{width}}  # {what}" if what else f"  {command}"
              for command, what in commands]
    return "\n".join(lines)


def run(args) -> int:
    """``seasquirt new controller``: write the files and print the next commands."""
    try:
        paths = write_controller(args.name, directory=args.dir, channel=args.channel)
    except TemplateError as error:
        print(f"seasquirt: error: {error}", file=sys.stderr)
        return 2
    print(_report(paths, args.name, args.channel, Path(args.dir)))
    return 0


def register(subparsers) -> None:
    """The ``seasquirt new`` sub-command and its ``controller`` kind."""
    new = subparsers.add_parser("new", help="write a starting point: a controller FMU's "
                                            "source and a scenario that flies it")
    kinds = new.add_subparsers(dest="kind", metavar="KIND", required=True)
    controller = kinds.add_parser(
        "controller", help="a pythonfmu controller with the port contract's ports and a PD law",
        description=__doc__.split("\n\n")[0].split(": ", 1)[1],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    controller.add_argument("name", help="the controller's name: class, module and FMU "
                                         "(a Python identifier)")
    controller.add_argument("--dir", default=".", help="folder to write NAME.py and NAME.toml "
                                                       "into (made if missing)")
    controller.add_argument("--channel", choices=CHANNELS, default="depth",
                            help="the channel the controller flies")
    controller.set_defaults(func=run)
