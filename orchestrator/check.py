"""``seasquirt check FMU``: can this FMU fly a role of the Sea Squirt loop?

For any FMI 2.0 co-simulation FMU, Python or C, with or without a ``channel``
parameter, against the role's contract (:mod:`seasquirt.contract`):

* each contract input and output: present or not, type, causality,
  variability, unit (a wrong one is a problem; a missing output the default
  wiring reads is a problem; a missing input the default wiring feeds is a
  warning that says what the law then does not see);
* a controller that declares neither input carrying the vehicle's position
  (:data:`POSITION_FEEDBACK`) is a problem: its law cannot hold a command
  (the ``state_estimate`` that PD variant of tests/own_fmus.py lacks; with
  ``measurement`` instead, a missing ``state_estimate`` is a warning);
* which of the FMU's inputs the default wiring leaves unconnected;
* fmpy's ``validate_fmu`` messages, one line each with the fix: the ones that
  stop ``seasquirt run`` from loading the FMU are problems, the others warnings;
* a live test in a child process (:mod:`seasquirt.check_live`): instantiate,
  initialize, 40 doSteps of 0.2 s with contract-typical inputs, every output
  finite, every status OK, terminate; a doStep that does not return within
  the timeout is reported as such.

Exit status 0 when the FMU can fly the role (warnings allowed), 1 listing every
reason otherwise, 2 for a bad argument (no such file, not an FMU, not FMI 2.0
co-simulation).
"""

from __future__ import annotations

import difflib
import sys
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

from .check_live import (COMMAND_STEP_TIME, COMMANDS, STEP_SIZE, STEPS, command_response,
                         live_test)
from .contract import CHANNELS, ROLES, role_contract, explain_validation_problem
from .scenario import ScenarioError

__all__ = ["CheckError", "PortRow", "CheckReport", "check_fmu", "format_report", "register",
           "POSITION_FEEDBACK", "DEFAULT_TIMEOUT"]

DEFAULT_TIMEOUT = 30.0  # [s] wall-clock limit of the live test (a built-in FMU takes ~0.3 s)
# The controller inputs that carry the vehicle's position (depth or heading); the others
# are rates, the command's trajectory, model estimates and flags. A law that reads neither
# cannot hold a commanded position: rates integrate to a position only up to a constant.
POSITION_FEEDBACK = ("state_estimate", "measurement")
_RUNNABLE_VARIABILITY = ("discrete", "continuous")  # what an input or a computed output takes
# Roles whose FMUs are sampled at T: a continuous output there is a timing slip, not physics.
_DISCRETE_ROLE = {"controller": True, "estimator": True, "mission": True, "plant": False}


class CheckError(ValueError):
    """A bad argument: the message is one line naming the file or the value and the fix."""


@dataclass
class PortRow:
    """One row of the table: a contract port, or a port of the FMU outside the contract."""

    name: str
    direction: str  # "input" | "output"
    contract: str  # e.g. "Real [lbf]"; "" outside the contract
    fmu: str  # e.g. "Real input discrete [lbf]"; "" when absent
    wiring: str  # the default connection's other end(s); "" when unwired
    verdict: str  # "ok", "problem", "warning", "absent", "extra"


@dataclass
class CheckReport:
    path: Path
    role: str
    channel: str
    model_name: str = ""
    rows: list = field(default_factory=list)
    problems: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    unconnected: list = field(default_factory=list)  # the FMU's inputs nothing would feed
    live_log: list = field(default_factory=list)  # (status, message) of Warning or worse
    live_steps: int = 0
    channel_parameter: bool = False  # the FMU has `channel`; the live test set it

    @property
    def ok(self) -> bool:
        """The FMU can fly the role: no problem (warnings allowed)."""
        return not self.problems


@dataclass(frozen=True)
class _Variable:
    name: str
    type: str
    causality: str
    variability: str
    unit: str

    def describe(self) -> str:
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{self.type} {self.causality} {self.variability}{unit}"


def _resolve(reference) -> Path:
    from .fmu_lookup import resolve_fmu

    given = Path(reference)
    if given.is_dir():
        raise CheckError(f"{given} is a folder, not an FMU: give the .fmu file")
    if given.is_file():
        return given
    try:
        return resolve_fmu(str(reference))
    except ScenarioError as error:
        raise CheckError(str(error)) from None


def _read_model(path: Path) -> tuple[str, dict]:
    """The model name and ``{name: _Variable}``, read without fmpy's validation."""
    from .fmu_lookup import read_fmu_description

    try:
        description = read_fmu_description(path, validate=False)
    except ScenarioError as error:
        raise CheckError(str(error)) from None
    variables = {v.name: _Variable(name=v.name, type=v.type, causality=v.causality,
                                   variability=v.variability, unit=v.unit or "")
                 for v in description.modelVariables}
    return description.modelName or path.stem, variables


def _validation(path: Path) -> tuple[list, list]:
    """(problems, warnings): fmpy's messages, a problem when it stops the master loading it."""
    from fmpy import read_model_description
    from fmpy.model_description import ValidationError
    from fmpy.validation import validate_fmu

    try:  # what the master reads: schema, variabilities, start values, units
        read_model_description(str(path))
        blocking = set()
    except ValidationError as error:
        blocking = set(error.problems)
    except Exception as error:  # noqa: BLE001 - fmpy raises bare Exceptions for the XML
        blocking = {str(error)}
    problems, warnings = [], []
    for message in dict.fromkeys(validate_fmu(str(path)) + sorted(blocking)):
        explained = explain_validation_problem(path.name, message)
        (problems if message in blocking else warnings).append(explained)
    return problems, warnings


def _lower_first(text: str) -> str:
    """``text`` as the middle of a sentence: "Estimate of b1" -> "estimate of b1"."""
    return text[0].lower() + text[1:] if text[1:2].islower() else text


def _closest(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.5)
    return f" (it has {close[0]!r}: rename it {name!r}?)" if close else ""


def _check_port(contract_port, variable, report: CheckReport) -> str:
    """Verdict of a contract port the FMU declares; its problems go to the report."""
    port, want = contract_port.port, contract_port.causality
    found = []
    if variable.causality != want:
        found.append(f"{port.name} is declared causality=\"{variable.causality}\"; the "
                     f"contract has it as an {want} (causality=\"{want}\")")
    if variable.type != port.type:
        found.append(f"{port.name} is a {variable.type}; the contract has a {port.type}")
    if variable.causality == want and variable.variability not in _RUNNABLE_VARIABILITY:
        found.append(f"{port.name} has variability=\"{variable.variability}\"; an {want} the "
                     "loop changes at every step needs \"discrete\" or \"continuous\"")
    if port.unit and variable.unit and variable.unit != port.unit:
        found.append(f"{port.name} is in {variable.unit!r}; the contract's unit is "
                     f"{port.unit!r} (declare unit=\"{port.unit}\" and convert in the FMU)")
    type_variability = variable.type != "Real" and variable.variability == "continuous"
    report.problems.extend(found)
    if (want == "output" and variable.variability == "continuous" and not found
            and not type_variability and _DISCRETE_ROLE.get(report.role)):
        report.warnings.append(
            f"output {port.name} is continuous (pythonfmu's default): seasquirt's master "
            "records a continuous output before its FMU's step, as the plant's, so it lands "
            f"one sample earlier than a {report.role}'s discrete outputs; declare it "
            "variability=\"discrete\" (pythonfmu: variability=Fmi2Variability.discrete)")
    return "problem" if found or type_variability else "ok"


def _contract_rows(contract, variables: dict, report: CheckReport) -> None:
    outputs = {n for n, v in variables.items() if v.causality == "output"}
    for contract_port in contract.inputs + contract.outputs:
        port = contract_port.port
        unit = f" [{port.unit}]" if port.unit else ""
        arrow = "<- " if contract_port.causality == "input" else "-> "
        # a peer of the same name (a wildcard's) is shown by its component alone
        peers = [peer.split(".", 1)[0] if peer.split(".", 1)[1] == port.name else peer
                 for peer in contract_port.peers]
        wiring = arrow + ", ".join(peers) if peers else ""
        variable = variables.get(port.name)
        if variable is not None:
            verdict = _check_port(contract_port, variable, report)
        elif contract_port.required:
            verdict = "problem"
            report.problems.append(
                f"no output {port.name!r} ({_lower_first(port.description)}): the default "
                f"wiring connects {contract.component}.{port.name} -> "
                f"{', '.join(contract_port.peers)}, which then gets "
                f"nothing{_closest(port.name, outputs)}")
        elif contract_port.causality == "input" and contract_port.wired:
            verdict = "warning"
            report.warnings.append(f"no input {port.name!r} ({', '.join(contract_port.peers)} "
                                   f"feeds nothing): the law does not see "
                                   f"{_lower_first(port.description)}")
        else:
            verdict = "absent"
        report.rows.append(PortRow(port.name, contract_port.causality, port.type + unit,
                                   variable.describe() if variable else "", wiring, verdict))


def _extra_rows(contract, variables: dict, report: CheckReport) -> None:
    for variable in variables.values():
        if variable.causality not in ("input", "output") or contract.port(variable.name):
            continue
        report.rows.append(PortRow(variable.name, variable.causality, "", variable.describe(),
                                   "", "extra"))
    for variable in variables.values():
        contract_port = contract.port(variable.name)
        if variable.causality == "input" and (contract_port is None or not contract_port.wired):
            report.unconnected.append(variable.name)


def _feedback_problem(contract, variables: dict, report: CheckReport) -> None:
    """A controller that sees no position cannot hold a commanded one."""
    if contract.role != "controller":
        return
    if not any(getattr(variables.get(n), "causality", None) == "input"
               for n in POSITION_FEEDBACK):
        sources = "; ".join(f"{n} <- {', '.join(contract.port(n).peers)}"
                            for n in POSITION_FEEDBACK if contract.port(n).wired)
        report.problems.append(
            f"declares neither {' nor '.join(POSITION_FEEDBACK)}: the law never sees the "
            f"{contract.channel}, so it cannot hold a commanded one (the default wiring "
            f"feeds {sources})")


def check_fmu(path, *, role: str = "controller", channel: str = "depth",
              timeout: float = DEFAULT_TIMEOUT) -> CheckReport:
    """Check the FMU at ``path`` (or a built model name) against ``role``'s contract.

    Parameters
    ----------
    path : path-like or str
        An .fmu file, or the name of a built-in FMU.
    role : {"controller", "estimator", "plant", "mission"}
    channel : {"depth", "heading"}
        The channel whose wiring and live inputs are used (and the value given
        to a ``channel`` parameter, if the FMU has one).
    timeout : float
        Wall-clock limit [s] of the live test.

    Returns
    -------
    CheckReport

    Raises
    ------
    CheckError
        A bad argument: no such file, not an FMU, not FMI 2.0 co-simulation,
        an unknown role or channel.
    """
    if role not in ROLES:
        raise CheckError(f"unknown role {role!r}; use one of {', '.join(ROLES)}")
    if channel not in CHANNELS:
        raise CheckError(f"unknown channel {channel!r}; use one of {', '.join(CHANNELS)}")
    if not timeout > 0:
        raise CheckError(f"timeout = {timeout!r} s; give a positive number of seconds")
    path = _resolve(path)
    model_name, variables = _read_model(path)
    contract = role_contract(role, channel)
    report = CheckReport(path=path, role=role, channel=channel,
                         model_name=model_name)
    _contract_rows(contract, variables, report)
    _extra_rows(contract, variables, report)
    _feedback_problem(contract, variables, report)
    problems, warnings = _validation(path)
    report.problems.extend(problems)
    report.warnings.extend(warnings)
    parameters = {n for n, v in variables.items() if v.causality == "parameter"}
    lacking = [n for n in contract.default_parameters if n not in parameters]
    if lacking:
        listed = ", ".join(f'"{n}"' for n in lacking)
        report.warnings.append(
            f"the autonomous scenario sets {', '.join(lacking)} on {contract.component}, and "
            f"this FMU has no such parameter: a scenario that extends it drops "
            f"{'it' if len(lacking) == 1 else 'them'} with "
            f"`unset = [{listed}]` in [components.{contract.component}]")
    live = live_test(path, role=role, channel=channel, timeout=timeout)
    report.live_steps = live.steps_done
    report.channel_parameter = "channel" in parameters
    report.live_log = [(status, text) for status, text in live.log if status != "OK"]
    report.problems.extend(f"live test: {line}" for line in live.problems)
    if role == "controller" and live.ok:
        _sign_warning(live.outputs, channel, report)
    return report


def _sign_warning(outputs: list, channel: str, report: CheckReport) -> None:
    """Warn when the thrust answers the live test's command step the wrong way, or not at all."""
    response = command_response(outputs, channel=channel)
    if response is None:
        return
    before, change = response
    before_command, after_command = COMMANDS[channel]
    unit = "ft" if channel == "depth" else "deg"
    step = (f"the command stepped from {before_command:g} to {after_command:g} {unit} at "
            f"t = {COMMAND_STEP_TIME:g} s")
    thrust = "control (T_v)" if channel == "depth" else "T_p - T_s"
    if change < 0.0:
        report.warnings.append(
            f"live test: {step} and {thrust} fell by {-change:.3g} lbf from {before:.3g} lbf; "
            "depth and T_v are positive down, heading and T_p - T_s positive clockwise: "
            "check the law's signs")
    elif change == 0.0:
        report.warnings.append(f"live test: {step} and {thrust} did not change within 1 s")


def _table(rows, headers) -> list:
    widths = [max(len(str(r[i])) for r in [headers, *rows]) for i in range(len(headers))]
    return ["  ".join(str(cell).ljust(width) for cell, width in zip(row, widths)).rstrip()
            for row in [headers, *rows]]


def format_report(report: CheckReport) -> str:
    """The report as a terminal shows it: the port table, then every reason and the verdict."""
    contract = role_contract(report.role, report.channel)
    lines = [f"{report.path} ({report.model_name}) as the {report.role} of the {report.channel} "
             f"channel (component {contract.component} of the autonomous scenario)", ""]
    marks = {"ok": "ok", "problem": "PROBLEM", "warning": "warning", "absent": "-",
             "extra": "not in contract"}
    shown = [r for r in report.rows if r.verdict != "absent"]
    rows = [(r.name, r.direction, r.contract or "-", r.fmu or "absent", r.wiring or "-",
             marks[r.verdict]) for r in shown]
    lines += _table(rows, ("port", "dir", "contract", "FMU", "default wiring", "verdict"))
    absent = [r.name for r in report.rows if r.verdict == "absent"]
    if absent:
        lines += ["", "optional contract ports it does not declare: " + ", ".join(absent)]
    if report.unconnected:
        lines += ["inputs the default wiring leaves unconnected (they keep their start "
                  "values): " + ", ".join(report.unconnected)]
    given = f", channel = {report.channel!r}" if report.channel_parameter else ""
    lines += ["", f"live test: {report.live_steps} of {STEPS} doSteps of {STEP_SIZE:g} s{given}"]
    lines += [f"  FMU logged [{status}] {text}" for status, text in report.live_log[:5]]
    if len(report.live_log) > 5:
        lines.append(f"  ... and {len(report.live_log) - 5} more messages")
    for title, items in (("problems", report.problems), ("warnings", report.warnings)):
        if items:
            lines += ["", f"{title} ({len(items)}):"]
            lines += [textwrap.fill(item, width=100, initial_indent="  - ",
                                    subsequent_indent="    ", break_on_hyphens=False)
                      for item in items]
    verdict = (f"can fly the {report.role} of the {report.channel} channel"
               if report.ok else f"cannot fly the {report.role} of the {report.channel} "
                                 f"channel: {len(report.problems)} problem(s) above")
    lines += ["", f"{report.path.name} {verdict}"
              + (f" ({len(report.warnings)} warning(s))" if report.ok and report.warnings
                 else "")]
    return "\n".join(lines)


def run(args) -> int:
    try:
        report = check_fmu(args.fmu, role=args.role, channel=args.channel, timeout=args.timeout)
    except CheckError as error:
        print(f"seasquirt check: error: {error}", file=sys.stderr)
        return 2
    print(format_report(report))
    return 0 if report.ok else 1


def register(subparsers) -> None:
    """The ``seasquirt check`` sub-command."""
    parser = subparsers.add_parser(
        "check", help="check an FMU against a role's port contract and run it briefly",
        description=__doc__.split("\n\n")[0])
    parser.add_argument("fmu", help="an .fmu file or the name of a built-in FMU")
    parser.add_argument("--role", choices=ROLES, default="controller",
                        help="the role to check it for (default: controller)")
    parser.add_argument("--channel", choices=CHANNELS, default="depth",
                        help="the channel it would fly (default: depth)")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                        help=f"wall-clock limit of the live test [s] (default {DEFAULT_TIMEOUT:g})")
    parser.set_defaults(func=run)
