"""Role contracts: what an FMU must declare to fly as a controller, estimator, plant or mission.

A contract is built from two sources and restates neither:

* the port tables of :mod:`seasquirt_fmus.common.ports` (names, types, units,
  descriptions; a role's inputs and outputs);
* the built-in ``autonomous`` scenario, whose connections (explicit and
  wildcard) are the default wiring: an input is *wired* when a connection
  would feed it, an output is *required* when an explicit connection reads it
  (the controller's ``control`` drives the plant's ``thrust_vertical``), and
  *fed* when a wildcard passes it on to another component.

The component of a role in that scenario is named ``role`` or ``role_channel``
(``plant``, ``controller_depth``). Besides the contracts this module turns
fmpy's validation messages into one line naming the FMU, the variable and
the fix (:func:`explain_validation_problem`), and finds the contract inputs a
wildcard connection would leave unfed (:func:`wildcard_gaps`).
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

from seasquirt_fmus.common import ports

from .scenario import expand_connections, load_scenario

__all__ = ["ROLES", "CHANNELS", "DEFAULT_SCENARIO", "ContractPort", "RoleContract",
           "role_contract", "wildcard_gaps", "explain_validation_problem",
           "validation_messages"]

DEFAULT_SCENARIO = "autonomous"  # the built-in scenario whose connections are the default wiring
CHANNELS = ("depth", "heading")
# role -> (contract inputs, contract outputs) of ports.py
_ROLE_PORTS = {
    "controller": (ports.CONTROLLER_INPUTS, ports.CONTROLLER_OUTPUTS),
    "estimator": (ports.ESTIMATOR_INPUTS, ports.ESTIMATOR_OUTPUTS),
    "plant": (ports.PLANT_INPUTS, ports.PLANT_OUTPUTS),
    "mission": ((), ports.MISSION_OUTPUTS),
}
ROLES = tuple(_ROLE_PORTS)


@dataclass(frozen=True)
class ContractPort:
    """One port of a role's contract.

    Attributes
    ----------
    port : seasquirt_fmus.common.ports.Port
        Name, unit ("" for dimensionless or channel-dependent), description, type.
    causality : str
        "input" or "output".
    peers : tuple of str
        ``component.variable`` at the other end of each default connection.
    required : bool
        An output an explicit default connection reads: the role cannot fly without it.
    """

    port: ports.Port
    causality: str
    peers: tuple = ()
    required: bool = False

    @property
    def name(self) -> str:
        return self.port.name

    @property
    def wired(self) -> bool:
        """The default wiring connects this port."""
        return bool(self.peers)


@dataclass(frozen=True)
class RoleContract:
    """The contract of one role on one channel, in the order of ports.py."""

    role: str
    channel: str
    component: str  # the role's component in the default scenario
    inputs: tuple  # of ContractPort
    outputs: tuple  # of ContractPort
    default_parameters: tuple = ()  # names the default scenario sets on the component

    @property
    def required_outputs(self) -> tuple:
        return tuple(p for p in self.outputs if p.required)

    @property
    def wired_inputs(self) -> tuple:
        return tuple(p for p in self.inputs if p.wired)

    def port(self, name: str) -> ContractPort | None:
        """The contract port called ``name``, or None."""
        return next((p for p in self.inputs + self.outputs if p.name == name), None)


@dataclass(frozen=True)
class _Causal:
    causality: str


def _role_of(component: str) -> tuple[str, str | None]:
    """(role, channel) of a default-scenario component named ``role`` or ``role_channel``."""
    role, _, channel = component.partition("_")
    if role not in _ROLE_PORTS or (channel and channel not in CHANNELS):
        raise ValueError(f"component {component!r} of the {DEFAULT_SCENARIO!r} scenario names "
                         f"no role ({', '.join(ROLES)}) and channel ({', '.join(CHANNELS)})")
    return role, channel or None


@functools.lru_cache(maxsize=1)
def _default_wiring() -> tuple:
    """(scenario, every connection of the default scenario with wildcards expanded)."""
    scenario = load_scenario(DEFAULT_SCENARIO)
    declared = {}
    for name in scenario.components:
        inputs, outputs = _ROLE_PORTS[_role_of(name)[0]]
        declared[name] = {**{p.name: _Causal("input") for p in inputs},
                          **{p.name: _Causal("output") for p in outputs}}
    return scenario, tuple(expand_connections(scenario, declared))


def _component_for(role: str, channel: str) -> str:
    scenario, _ = _default_wiring()
    for name in scenario.components:
        found_role, found_channel = _role_of(name)
        if found_role == role and found_channel in (None, channel):
            return name
    raise ValueError(f"the {DEFAULT_SCENARIO!r} scenario has no {role} on the {channel} channel")


@functools.lru_cache(maxsize=None)
def role_contract(role: str = "controller", channel: str = "depth") -> RoleContract:
    """The contract of ``role`` on ``channel`` with the default wiring marked.

    Parameters
    ----------
    role : {"controller", "estimator", "plant", "mission"}
    channel : {"depth", "heading"}
        Ignored by the roles that serve both channels (plant, mission).

    Raises
    ------
    ValueError
        An unknown role or channel; the message lists the valid ones.
    """
    if role not in _ROLE_PORTS:
        raise ValueError(f"unknown role {role!r}; use one of {', '.join(ROLES)}")
    if channel not in CHANNELS:
        raise ValueError(f"unknown channel {channel!r}; use one of {', '.join(CHANNELS)}")
    scenario, connections = _default_wiring()
    component = _component_for(role, channel)
    explicit = {c.source for c in scenario.connections if not c.source.endswith(".*")}
    inputs, outputs = _ROLE_PORTS[role]

    def peers(name: str, causality: str) -> tuple:
        here = f"{component}.{name}"
        if causality == "input":
            return tuple(c.source for c in connections if c.target == here)
        return tuple(c.target for c in connections if c.source == here)

    return RoleContract(
        role=role, channel=channel, component=component,
        default_parameters=tuple(scenario.components[component].parameters),
        inputs=tuple(ContractPort(p, "input", peers(p.name, "input")) for p in inputs),
        outputs=tuple(ContractPort(p, "output", peers(p.name, "output"),
                                   required=f"{component}.{p.name}" in explicit)
                      for p in outputs))


def wildcard_gaps(source_ports, target_ports) -> list:
    """Contract inputs a wildcard ``source.* -> target.*`` would feed but the target lacks.

    Parameters
    ----------
    source_ports, target_ports : mapping
        ``{name: object with a .causality attribute}`` (a
        :class:`seasquirt.wiring.Port` or an fmpy ScalarVariable).

    Returns
    -------
    list of seasquirt_fmus.common.ports.Port
        In the order of ``ports.CONTROLLER_INPUTS``: each name of
        ``ports.ESTIMATOR_TO_CONTROLLER`` the source has as an output and the
        target has not as an input.
    """
    gaps = []
    for port in ports.CONTROLLER_INPUTS:
        if port.name not in ports.ESTIMATOR_TO_CONTROLLER:
            continue
        source = source_ports.get(port.name)
        target = target_ports.get(port.name)
        if source is not None and source.causality == "output" and (
                target is None or target.causality != "input"):
            gaps.append(port)
    return gaps


# --- fmpy's validation messages ---------------------------------------------------------------

_VARIABLE = r'"(?P<variable>[^"]+)" \(line (?P<line>\d+)\)'
_PYTHONFMU_DISCRETE = "variability=Fmi2Variability.discrete"
# (pattern, fix) in the order they are tried; the fix may use the pattern's groups.
_KNOWN_PROBLEMS = (
    (rf'The variable {_VARIABLE} is of type (?P<type>\w+) and must have variability != '
     r'"continuous"',
     "{type} variables cannot be continuous ('continuous' is only allowed for Real); declare "
     "it {type}(\"{variable}\", ..., " + _PYTHONFMU_DISCRETE + ") in pythonfmu, "
     "variability=\"discrete\" in the modelDescription.xml"),
    (rf'Variable {_VARIABLE} has no start value',
     "inputs and exact/approx variables need a start value: in pythonfmu give the attribute a "
     "value before register_variable (its start is read from it), in the XML add "
     "start=\"...\" to the type element, e.g. <Real start=\"0\"/>"),
    (rf'The combination causality="(?P<causality>\w+)" and variability="(?P<variability>\w+)" '
     rf'in variable {_VARIABLE} is not allowed',
     None),  # the fix depends on the pair: _combination_fix
    (rf'Variable {_VARIABLE} has an illegal combination of causality="(?P<causality>\w+)" '
     r'and variability="(?P<variability>\w+)"',
     None),
    (rf'The variable {_VARIABLE} has initial="calculated" but provides a start value',
     "a calculated variable has no start: drop start=\"...\" (pythonfmu: initial=Fmi2Initial."
     "exact, or leave initial unset)"),
    (rf'The unit "(?P<unit>[^"]+)" of variable {_VARIABLE} is not defined',
     "declare <Unit name=\"{unit}\"/> in <UnitDefinitions> of the modelDescription.xml, or "
     "drop the unit (the contract's units are lbf, ft, deg, s, ft/s, deg/s, ft/s2)"),
    (r'The display unit "(?P<unit>[^"]+)" of (the variable alias "[^"]+" of )?variable '
     + _VARIABLE + ' is not defined',
     "declare <DisplayUnit name=\"{unit}\"/> under its unit in <UnitDefinitions>, or drop "
     "displayUnit"),
    (rf'The variable name {_VARIABLE} is not unique',
     "give each variable its own name"),
    (rf'^{_VARIABLE} is not a legal variable name for naming convention "structured"',
     "rename it (letters, digits and _, not starting with a digit) or declare "
     "variableNamingConvention=\"flat\""),
    (rf'Variable {_VARIABLE} has declaredType="(?P<type>[^"]+)" which has not been defined',
     "define <SimpleType name=\"{type}\"> in <TypeDefinitions>, or drop declaredType"),
    (r'ModelStructure/Outputs must have exactly one entry',
     "list every causality=\"output\" variable once under <ModelStructure><Outputs> as "
     "<Unknown index=\"i\"/> (i: its 1-based position in ModelVariables)"),
    (r'ModelStructure/InitialUnknowns does not contain the expected set of variables\. '
     r'Expected \{(?P<expected>[^}]*)\} but was \{(?P<actual>[^}]*)\}',
     None),  # _initial_unknowns_fix
    (r'The file path "(?P<file>[^"]+)" contains a backslash',
     "zip the FMU with forward slashes in its paths (e.g. Python's zipfile or `zip -r`)"),
    (r'Unsupported FMI version: (?P<version>\S+)',
     "seasquirt runs FMI 2.0 co-simulation FMUs; export the FMU as FMI 2.0"),
)
_LEGAL_VARIABILITY = {  # causality -> variabilities FMI 2.0 allows with it
    "input": ("discrete", "continuous"),
    "output": ("constant", "discrete", "continuous"),
    "parameter": ("fixed", "tunable"),
    "calculatedParameter": ("fixed", "tunable"),
    "local": ("constant", "fixed", "tunable", "discrete", "continuous"),
    "independent": ("continuous",),
}


def _combination_fix(groups: dict) -> str:
    causality, variability = groups["causality"], groups["variability"]
    allowed = _LEGAL_VARIABILITY.get(causality)
    if allowed is None:
        return (f"causality=\"{causality}\" is not FMI 2.0; use input, output, parameter, "
                "calculatedParameter, local or independent")
    if variability in allowed:  # the pair is legal: the initial attribute is what is wrong
        return (f"causality=\"{causality}\" with variability=\"{variability}\" is allowed, its "
                "initial is not: drop initial=\"...\" (inputs and parameters take exact)")
    hint = ""
    if causality in ("input", "output") and variability in ("fixed", "tunable"):
        hint = f" (a {variability} value is a parameter: causality=\"parameter\")"
    return (f"a causality=\"{causality}\" variable takes variability "
            + " or ".join(f"\"{v}\"" for v in allowed) + f", not \"{variability}\"" + hint
            + "; pythonfmu: variability=Fmi2Variability." + allowed[0])


def _initial_unknowns_fix(groups: dict) -> str:
    expected = {n.strip() for n in groups["expected"].split(",") if n.strip()}
    actual = {n.strip() for n in groups["actual"].split(",") if n.strip()}
    parts = []
    if expected - actual:
        parts.append("add " + ", ".join(sorted(expected - actual)))
    if actual - expected:
        parts.append("remove " + ", ".join(sorted(actual - expected)))
    return ("<ModelStructure><InitialUnknowns> must list exactly the outputs with initial "
            "approx or calculated: " + "; ".join(parts or ["check it"])
            + " (pythonfmu 0.7 writes no InitialUnknowns: declare each output with "
            "initial=Fmi2Initial.exact and give it a value before register_variable)")


def _one_line(text: str) -> str:
    return " ".join(text.split())


def explain_validation_problem(fmu_name: str, problem: str) -> str:
    """One line: the FMU, the variable fmpy's ``problem`` names (if any) and the fix.

    Parameters
    ----------
    fmu_name : str
        The FMU as the user knows it (a component name, a file name).
    problem : str
        One message of fmpy's ``validate_fmu`` or of a ``ValidationError``.

    Examples
    --------
    >>> explain_validation_problem("PD.fmu", 'The variable "safety_net_active" (line 52) is of '
    ...     'type Boolean and must have variability != "continuous".')  # doctest: +ELLIPSIS
    'PD.fmu: variable safety_net_active (line 52): Boolean variables cannot be continuous ...'
    """
    for pattern, fix in _KNOWN_PROBLEMS:
        match = re.search(pattern, problem)
        if match is None:
            continue
        groups = {k: v for k, v in match.groupdict().items() if v is not None}
        if fix is None:
            fix = (_initial_unknowns_fix(groups) if "expected" in groups
                   else _combination_fix(groups))
        else:
            fix = fix.format(**groups)
        where = ""
        if "variable" in groups:
            where = f" variable {groups['variable']} (line {groups['line']}):"
        elif "file" in groups:
            where = f" file {groups['file']}:"
        return _one_line(f"{fmu_name}:{where} {fix}")
    return _one_line(f"{fmu_name}: {problem}")


def validation_messages(path) -> list[str]:
    """fmpy's ``validate_fmu`` problems of the FMU at ``path``, each explained on one line."""
    from pathlib import Path

    from fmpy.validation import validate_fmu

    name = Path(path).name
    return [explain_validation_problem(name, problem) for problem in validate_fmu(str(path))]
