"""Campaign specs: the TOML file, loaded and checked key by key.

A campaign spec is TOML (built-in specs live in ``orchestrator/campaigns/``;
pass a name or a path)::

    name = "hydro-mc"
    description = "Hydrodynamic coefficients within +-50 %"
    extends = "autonomous-mc"      # optional: start from a built-in spec or a file beside this one
    scenario = "autonomous"        # a built-in scenario's name, or a .toml file (see below)
    method = "monte-carlo"         # or "grid": the product of every `values` axis
    runs = 1000                    # monte-carlo: number of runs
    repeats = 1                    # grid: runs per grid point (different seeds)
    seed = 7                       # campaign seed: every run's seeds derive from it
    stop_time = 600.0              # [s] optional override of the scenario's stop time
    ceiling = false                # true: two passes per run (see below)
    segment_length = 480.0         # [s] optional: also judge each segment of this length

    [parameters]                   # component.parameter -> distribution
    "plant.net_buoyancy" = { uniform = [0.0, 0.5] }       # [lbf]
    "plant.depth_noise_std" = { values = [0.0, 0.02] }    # grid axis / random choice
    "plant.vertical_forward_setpoint_error" = { normal = [1.8, 0.3] }

    [fixed]                        # component.parameter -> one value, set after the draws:
    "plant.depth_noise_std" = 0.0  # the same vehicles (the draws are unchanged), one thing held

    [coefficients]                 # six-dof coefficient -> FACTOR on its nominal value
    component = "plant"            # optional, default "plant"
    "*" = { uniform = [0.5, 1.5] } # every hydrodynamic coefficient independently
    Z_ww = { values = [0.5, 1.0, 1.5] }   # a named one (overrides "*")

``scenario`` is a built-in scenario's name, or, ending in ``.toml``, a scenario
file: a relative path is resolved against the folder of the spec that names it
(for a base reached through ``extends``, the base's folder), never the current
folder, and a missing file is an error naming the absolute path tried. Inside
the scenario file its own relative paths (``extends``, ``fmu``) resolve against
the scenario's folder (:mod:`seasquirt.scenario`).

``ceiling = true`` makes each run the learning study's ceiling
(:mod:`seasquirt.studies.ceiling`): an identification run of the vehicle with its
vertical thruster calibrated and the scenario's adaptive loop, a least-squares
fit of the reduced depth model to it (c from the quiet holds), then the run
that is recorded: the same vehicle, thruster calibrated, the depth estimator
started at the fitted parameters with adaptation off. Its rows add the fit's
columns (``fit.b1`` ... ``fit.quiet_samples``).

``segment_length`` is for a scenario made of repeated missions
(``autonomous-speeds``: ``autonomous`` at four speeds, 480 s each): each row
then adds, per segment k and channel, its late steps and those meeting the
spec with the late rule restarted in the segment
(``segment<k>.depth.late_steps_in_spec`` ...,
:func:`seasquirt.metrics.segment_metrics`).

``extends`` starts from another spec (a built-in name, or a file beside this
one): its [parameters], [fixed] and [coefficients] are merged key by key and its
other keys replaced, so a derived spec states only what differs (the learning
study's rows extend ``learning-pp``); ``name`` and ``description`` are not
inherited.

Every key is checked: a misspelt key, distribution, coefficient or component
fails with a message that names it and suggests the closest valid name, and the
scenario is loaded once here so a wrong one fails with the spec's name.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from ..scenario import Scenario, ScenarioError, load_scenario
from ..scenario_layers import suggest

__all__ = ["CampaignSpec", "CampaignError", "Distribution", "load_campaign", "campaign_from_data",
           "builtin_campaigns", "base_scenario", "SPEC_KEYS", "DISTRIBUTIONS", "METHODS",
           "COEFFICIENT_COMPONENT_KEY", "ALL_COEFFICIENTS"]

SPEC_KEYS = {"name", "description", "scenario", "method", "runs", "repeats", "seed",
             "stop_time", "parameters", "fixed", "coefficients", "ceiling", "segment_length"}
DISTRIBUTIONS = {"uniform", "normal", "values"}
METHODS = ("monte-carlo", "grid")
_TABLES = ("parameters", "fixed", "coefficients")  # merged key by key under `extends`
COEFFICIENT_COMPONENT_KEY = "component"
ALL_COEFFICIENTS = "*"


class CampaignError(ScenarioError):
    """A campaign spec or results directory is wrong; the message names the key or file."""


@dataclass(frozen=True)
class Distribution:
    kind: str  # uniform | normal | values
    arguments: tuple

    def draw(self, rng):
        if self.kind == "uniform":
            return float(rng.uniform(*self.arguments))
        if self.kind == "normal":
            return float(rng.normal(*self.arguments))
        return self.arguments[int(rng.integers(len(self.arguments)))]


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    description: str
    scenario: str  # name or absolute path
    method: str
    runs: int
    repeats: int
    seed: int
    stop_time: float | None
    parameters: dict  # "component.parameter" -> Distribution
    coefficients: dict  # coefficient name or "*" -> Distribution of the factor
    coefficient_component: str
    source: str
    raw: dict = field(default_factory=dict, compare=False)
    ceiling: bool = False  # two passes per run: identification, then fixed fitted parameters
    # "component.parameter" -> value set in every run after the draws: the same
    # vehicles (the draws are unchanged) with one thing held, e.g. an ideal sensor
    fixed: dict = field(default_factory=dict)
    segment_length: float | None = None  # [s] judge each segment of this length too

    def fingerprint(self) -> str:
        """Hash of everything that decides the runs' plan."""
        text = json.dumps(self.raw, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def builtin_campaigns() -> dict:
    """{name: Path} of the campaign specs shipped in the package (``campaigns/``)."""
    folder = Path(str(resources.files("seasquirt") / "campaigns")).resolve()
    return {p.stem: p for p in sorted(folder.glob("*.toml"))} if folder.is_dir() else {}


def _distribution(value, where: str, source: str) -> Distribution:
    if not isinstance(value, dict) or len(value) != 1:
        raise CampaignError(f"{source}: {where} must be a table with one of "
                            f"{sorted(DISTRIBUTIONS)}, e.g. {{ uniform = [0.5, 1.5] }}")
    (kind, arguments), = value.items()
    if kind not in DISTRIBUTIONS:
        raise CampaignError(f"{source}: unknown key {kind!r} in {where}"
                            f"{suggest(kind, DISTRIBUTIONS)}")
    if not isinstance(arguments, list) or not arguments:
        raise CampaignError(f"{source}: {where}.{kind} must be a non-empty list")
    if kind in ("uniform", "normal"):
        if len(arguments) != 2 or not all(isinstance(a, (int, float)) and not isinstance(a, bool)
                                          and math.isfinite(a) for a in arguments):
            raise CampaignError(f"{source}: {where}.{kind} = {arguments!r} must be two finite "
                                "numbers")
        low, high = (float(a) for a in arguments)
        if kind == "uniform" and not low <= high:
            raise CampaignError(f"{source}: {where}.uniform = {arguments!r}: low > high")
        if kind == "normal" and high < 0:
            raise CampaignError(f"{source}: {where}.normal = {arguments!r}: negative std")
        return Distribution(kind, (low, high))
    return Distribution(kind, tuple(arguments))


def load_campaign(reference: str) -> CampaignSpec:
    """Load a campaign spec by built-in name or path; every key is checked.

    Examples
    --------
    The built-in Monte Carlo campaign: 1000 ten-minute autonomous missions with every
    Table A2.1 coefficient scaled by a factor drawn from U(0.5, 1.5).

    >>> from seasquirt.campaign import load_campaign
    >>> spec = load_campaign("autonomous-mc")
    >>> spec.scenario, spec.method, spec.runs, spec.stop_time
    ('autonomous', 'monte-carlo', 1000, 600.0)
    >>> spec.coefficients["*"].kind, spec.coefficients["*"].arguments
    ('uniform', (0.5, 1.5))

    A misspelt name is an error that suggests the closest one:

    >>> load_campaign("autonomous_mc")
    Traceback (most recent call last):
    ...
    seasquirt.campaign.spec.CampaignError: unknown campaign 'autonomous_mc': not a file and not a
    built-in campaign; did you mean 'autonomous-mc'?
    """
    builtins = builtin_campaigns()
    path = Path(reference)
    if not path.exists():
        if reference not in builtins:
            raise CampaignError(f"unknown campaign {reference!r}: not a file and not a "
                                f"built-in campaign{suggest(reference, builtins)}")
        path = builtins[reference]
    return campaign_from_data(_read(path), str(path), path.resolve().parent)


def _read(path: Path, seen: tuple = ()) -> dict:
    """Raw TOML of a spec, with the spec it ``extends`` merged under it.

    The base's tables ([parameters], [fixed], [coefficients]) are merged key by
    key, its other keys replaced; its ``name`` and ``description`` are not
    inherited, and a relative scenario path in it keeps pointing beside it.
    """
    source = str(path)
    if source in seen:
        raise CampaignError(f"{source}: 'extends' loops back on itself via {list(seen)}")
    try:
        with path.open("rb") as stream:
            data = tomllib.load(stream)
    except tomllib.TOMLDecodeError as error:
        raise CampaignError(f"{source}: not valid TOML: {error}") from None
    if "extends" not in data:
        return data
    reference = data.pop("extends")
    builtins = builtin_campaigns()
    base_path = Path(source).parent / str(reference)
    if not base_path.is_file():
        if reference not in builtins:
            raise CampaignError(f"{source}: extends = {reference!r} is not a file beside it "
                                f"and not a built-in campaign{suggest(str(reference), builtins)}")
        base_path = builtins[reference]
    base = _read(base_path, seen + (source,))
    for key in ("name", "description"):
        base.pop(key, None)
    if "scenario" in base:  # a relative scenario path in the base is beside the base
        base["scenario"] = _scenario_reference(base, str(base_path), base_path)
    merged = dict(base)
    for key, value in data.items():
        # one level deep: a distribution such as { uniform = [...] } is one value
        if key in _TABLES and isinstance(value, dict) and isinstance(base.get(key), dict):
            merged[key] = {**base[key], **value}
        else:
            merged[key] = value
    return merged


def campaign_from_data(data: dict, source: str, base_dir: Path) -> CampaignSpec:
    """A spec from parsed TOML; ``base_dir`` resolves a relative scenario path.

    The parts are checked in a fixed order (the top level, the scenario,
    [parameters], [fixed], [coefficients], a grid's values, the scenario's
    components), so a spec with several mistakes always names the same one.
    """
    path = Path(base_dir) / Path(source).name
    method, integers, ceiling, stop_time, segment_length = _top_level(data, source)
    scenario = _scenario_reference(data, source, path)
    parameters = _varied_parameters(data, source)
    fixed = _fixed_parameters(data, source)
    component, coefficients = _varied_coefficients(data, source)
    if method == "grid":
        for where, table in (("parameters", parameters), ("coefficients", coefficients)):
            for key, distribution in table.items():
                if distribution.kind != "values":
                    raise CampaignError(f"{source}: {where}.{key}: a grid needs `values`, not "
                                        f"{distribution.kind!r}")
    spec = CampaignSpec(
        name=str(data.get("name", path.stem)), description=str(data.get("description", "")),
        scenario=scenario, method=method, runs=integers["runs"], repeats=integers["repeats"],
        seed=integers["seed"], stop_time=None if stop_time is None else float(stop_time),
        parameters=parameters, coefficients=coefficients, coefficient_component=str(component),
        source=source, raw=data, ceiling=ceiling, fixed=fixed,
        segment_length=None if segment_length is None else float(segment_length))
    scenario = base_scenario(spec)  # fail now, with the spec's name, if the scenario is wrong
    if ceiling:
        from ..studies.ceiling import ESTIMATOR, PLANT
        missing = [c for c in (PLANT, ESTIMATOR, "mission") if c not in scenario.components]
        if missing:
            raise CampaignError(f"{source}: ceiling = true needs components {missing} in "
                                f"scenario {scenario.name!r}")
    return spec


def _top_level(data: dict, source: str):
    """The checked top-level keys: ``(method, {runs, repeats, seed}, ceiling, stop_time,
    segment_length)``."""
    for key in data:
        if key not in SPEC_KEYS:
            raise CampaignError(f"{source}: unknown key {key!r} in the top level"
                                f"{suggest(key, SPEC_KEYS)}")
    method = data.get("method", "monte-carlo")
    if method not in METHODS:
        raise CampaignError(f"{source}: method = {method!r}{suggest(str(method), METHODS)}")
    integers = {}
    for key, default in (("runs", 1), ("repeats", 1), ("seed", 0)):
        value = data.get(key, default)
        if not isinstance(value, int) or isinstance(value, bool) or value < (0 if key == "seed" else 1):
            raise CampaignError(f"{source}: {key} = {value!r} must be an integer >= "
                                f"{0 if key == 'seed' else 1}")
        integers[key] = value
    if method == "grid" and "runs" in data:
        raise CampaignError(f"{source}: runs is for method = 'monte-carlo'; a grid runs every "
                            "point `repeats` times")
    ceiling = data.get("ceiling", False)
    if not isinstance(ceiling, bool):
        raise CampaignError(f"{source}: ceiling = {ceiling!r} must be true or false")
    stop_time = data.get("stop_time")
    if stop_time is not None and (not isinstance(stop_time, (int, float)) or stop_time <= 0):
        raise CampaignError(f"{source}: stop_time = {stop_time!r} must be a number > 0")
    segment_length = data.get("segment_length")
    if segment_length is not None and (not isinstance(segment_length, (int, float))
                                       or isinstance(segment_length, bool)
                                       or not math.isfinite(segment_length)
                                       or segment_length <= 0):
        raise CampaignError(f"{source}: segment_length = {segment_length!r} must be a number "
                            "> 0 [s]")
    return method, integers, ceiling, stop_time, segment_length


def _scenario_reference(data: dict, source: str, path: Path) -> str:
    """The spec's scenario: a built-in name, or a .toml path resolved beside the spec.

    A relative ``.toml`` path is made absolute against the folder of ``path``,
    the spec that names it (never the current folder); a missing file is an
    error that says where it looked.
    """
    scenario = str(data.get("scenario", ""))
    if not scenario:
        raise CampaignError(f"{source}: no 'scenario' key")
    if scenario.endswith(".toml"):
        resolved = (Path(path).absolute().parent / scenario).resolve()
        if not resolved.is_file():
            raise CampaignError(f"{source}: scenario = {scenario!r}: no such file {resolved} "
                                "(a relative scenario path is resolved against the spec's folder)")
        scenario = str(resolved)
    return scenario


def _varied_parameters(data: dict, source: str) -> dict:
    """[parameters]: {"component.parameter": Distribution}."""
    parameters = {}
    for key, value in dict(data.get("parameters", {})).items():
        if "." not in key:
            raise CampaignError(f"{source}: parameters key {key!r} must be 'component.parameter'")
        parameters[key] = _distribution(value, f"parameters.{key!r}", source)
    return parameters


def _fixed_parameters(data: dict, source: str) -> dict:
    """[fixed]: {"component.parameter": one value}, set in every run instead of a draw."""
    fixed = {}
    for key, value in dict(data.get("fixed", {})).items():
        if "." not in key:
            raise CampaignError(f"{source}: fixed key {key!r} must be 'component.parameter'")
        if isinstance(value, (dict, list)):
            raise CampaignError(f"{source}: fixed.{key!r} = {value!r} must be one value, not a "
                                "table or list (a distribution belongs in [parameters])")
        fixed[key] = value
    return fixed


def _varied_coefficients(data: dict, source: str):
    """[coefficients]: ``(component, {SixDofCoefficients name: Distribution})``."""
    coefficients_table = dict(data.get("coefficients", {}))
    component = coefficients_table.pop(COEFFICIENT_COMPONENT_KEY, "plant")
    coefficients = {}
    if coefficients_table:
        from seasquirt_fmus.plant.sixdof import TABLE_A2_1
        known = {f.name for f in fields(TABLE_A2_1)} | {ALL_COEFFICIENTS}
        for key, value in coefficients_table.items():
            if key not in known:
                raise CampaignError(f"{source}: unknown key {key!r} in [coefficients] (not a "
                                    f"SixDofCoefficients name){suggest(key, known)}")
            coefficients[key] = _distribution(value, f"coefficients.{key}", source)
    return component, coefficients


def base_scenario(spec: CampaignSpec) -> Scenario:
    """The spec's scenario with its stop time; checks that every varied component exists."""
    scenario = load_scenario(spec.scenario)
    if spec.stop_time is not None:
        scenario = scenario.with_experiment(stop_time=spec.stop_time)
    for key, table in [(k, "parameters") for k in spec.parameters] + \
            [(k, "fixed") for k in spec.fixed]:
        component = key.split(".", 1)[0]
        if component != "experiment" and component not in scenario.components:
            raise CampaignError(f"{spec.source}: {table}.{key!r}: scenario {scenario.name!r} "
                                f"has no component {component!r}"
                                f"{suggest(component, scenario.components)}")
        if component == "experiment" and (table == "fixed" or key != "experiment.seed"):
            raise CampaignError(f"{spec.source}: {table}.{key!r}: of the experiment only "
                                "'experiment.seed' can vary (and not be fixed: the scenario "
                                "or the spec's stop_time sets the rest)")
    if spec.coefficients and spec.coefficient_component not in scenario.components:
        raise CampaignError(f"{spec.source}: coefficients.component = "
                            f"{spec.coefficient_component!r} is not a component of "
                            f"{scenario.name!r}")
    return scenario
