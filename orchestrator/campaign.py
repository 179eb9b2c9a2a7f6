"""Monte Carlo and grid campaigns over scenario parameters, run on dask.distributed.

    seasquirt campaign SPEC [--scheduler ADDRESS] [--workers N] [--resume] [--out DIR]
                            [--limit N]

A campaign spec is TOML (built-in specs live in ``orchestrator/campaigns/``;
pass a name or a path)::

    name = "hydro-mc"
    description = "Hydrodynamic coefficients within +-50 %"
    scenario = "autonomous"        # built-in scenario name or path (relative to the spec)
    method = "monte-carlo"         # or "grid": the product of every `values` axis
    runs = 1000                    # monte-carlo: number of runs
    repeats = 1                    # grid: runs per grid point (different seeds)
    seed = 7                       # campaign seed: every run's seeds derive from it
    stop_time = 600.0              # [s] optional override of the scenario's stop time
    ceiling = false                # true: two passes per run (see below)

    [parameters]                   # component.parameter -> distribution
    "plant.net_buoyancy" = { uniform = [0.0, 0.5] }       # [lbf]
    "plant.depth_noise_std" = { values = [0.0, 0.02] }    # grid axis / random choice
    "plant.vertical_forward_setpoint_error" = { normal = [1.8, 0.3] }

    [coefficients]                 # six-dof coefficient -> FACTOR on its nominal value
    component = "plant"            # optional, default "plant"
    "*" = { uniform = [0.5, 1.5] } # every hydrodynamic coefficient independently
    Z_ww = { values = [0.5, 1.0, 1.5] }   # a named one (overrides "*")

The nominal coefficients are Table A2.1 with the scenario's own
``coefficient_overrides`` applied; the sampled factors become one
``coefficient_overrides`` string. ``experiment.seed`` may be given as a
parameter; otherwise each run's scenario seed is derived from the campaign seed
and the run number (so a run's result does not depend on which worker ran it
or in which order). The parameter draws of run k come from
``numpy.random.default_rng([seed, k])``.

``ceiling = true`` makes each run the learning study's ceiling
(:mod:`seasquirt.ceiling`): an identification run of the vehicle with its
vertical thruster calibrated and the scenario's adaptive loop, a least-squares
fit of the reduced depth model to it (c from the quiet holds), then the run
that is recorded: the same vehicle, thruster calibrated, the depth estimator
started at the fitted parameters with adaptation off. Its rows add the fit's
columns (``fit.b1`` ... ``fit.quiet_samples``).

Every row carries, besides the step metrics, the learning study's columns
(:data:`seasquirt.metrics.LEARNING_COLUMNS`): per channel the command steps
after 200 s, how many meet Section 3.2's specification on the true output, and
whether all do, the learned-by time, the safety-net envelope exceedance; the
depth thrust's standard deviation after 200 s; the final depth c and forward
set-point error.

Results: ``DIR/runs.csv`` holds one row per finished run (header first,
appended and fsync'd as each run finishes, so an interrupted campaign keeps its
rows); ``--resume`` runs only the runs not in it. ``DIR/campaign.json`` records
the spec and its fingerprint (a resumed campaign must have the same plan);
``DIR/summary.png`` plots the metric distributions. Each dask worker loads the
FMUs itself (nothing from fmpy crosses a process boundary); the local cluster
listens on 127.0.0.1 only, one single-threaded process per worker.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import sys
import time as wallclock
import tomllib
import zlib
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from .metrics import LEARNING_COLUMNS, SAFETY_NET_LIMITS, learning_metrics
from .scenario import (Component, Scenario, ScenarioError, _suggest, load_scenario)

__all__ = ["CampaignSpec", "CampaignError", "load_campaign", "builtin_campaigns", "plan_runs",
           "run_task", "run_campaign", "campaign_from_data", "run_metrics", "scenario_for", "METRIC_COLUMNS", "register",
           "read_rows", "safety_net_limits"]

SPEC_KEYS = {"name", "description", "scenario", "method", "runs", "repeats", "seed",
             "stop_time", "parameters", "coefficients", "ceiling"}
DISTRIBUTIONS = {"uniform", "normal", "values"}
METHODS = ("monte-carlo", "grid")
COEFFICIENT_COMPONENT_KEY = "component"
ALL_COEFFICIENTS = "*"
HYDRODYNAMIC_PREFIXES = ("X_", "Y_", "Z_", "K_", "M_", "N_")  # hydrodynamic derivatives
NOT_HYDRODYNAMIC = frozenset({"Y_T"})  # [ft] a thruster lever arm, not a derivative
ROWS_FILE = "runs.csv"
SPEC_FILE = "campaign.json"
PLOT_FILE = "summary.png"

# Per-run scalar metrics, in table order. A fixed list, so the header can be
# written before the first run finishes and rows never change shape.
_CHANNEL_METRICS = ("steps", "settled_share", "mean_settling_time", "max_overshoot_percent",
                    "mean_abs_steady_state_error", "iae", "mean_output_variance",
                    "mean_control_variance")
_SUPERVISOR_METRICS = ("buoyancy_identifications", "adapting_share", "exciting_share",
                       "safety_net_active_share")
METRIC_COLUMNS = tuple(
    [f"{channel}.{m}" for channel in ("depth", "heading") for m in _CHANNEL_METRICS]
    + [f"estimator_{channel}.{m}" for channel in ("depth", "heading") for m in _SUPERVISOR_METRICS]
    + list(LEARNING_COLUMNS)
    + ["non_finite_values", "steps_completed", "wall_time_s", "real_time_factor"])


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

    def fingerprint(self) -> str:
        """Hash of everything that decides the runs' plan."""
        text = json.dumps(self.raw, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# -- spec ----------------------------------------------------------------------
def builtin_campaigns() -> dict:
    """{name: Path} of the campaign specs shipped next to this module."""
    folder = Path(__file__).resolve().parent / "campaigns"
    return {p.stem: p for p in sorted(folder.glob("*.toml"))} if folder.is_dir() else {}


def _distribution(value, where: str, source: str) -> Distribution:
    if not isinstance(value, dict) or len(value) != 1:
        raise CampaignError(f"{source}: {where} must be a table with one of "
                            f"{sorted(DISTRIBUTIONS)}, e.g. {{ uniform = [0.5, 1.5] }}")
    (kind, arguments), = value.items()
    if kind not in DISTRIBUTIONS:
        raise CampaignError(f"{source}: unknown key {kind!r} in {where}"
                            f"{_suggest(kind, DISTRIBUTIONS)}")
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
    seasquirt.campaign.CampaignError: unknown campaign 'autonomous_mc': not a file and not a
    built-in campaign; did you mean 'autonomous-mc'?
    """
    builtins = builtin_campaigns()
    path = Path(reference)
    if not path.exists():
        if reference not in builtins:
            raise CampaignError(f"unknown campaign {reference!r}: not a file and not a "
                                f"built-in campaign{_suggest(reference, builtins)}")
        path = builtins[reference]
    source = str(path)
    try:
        with path.open("rb") as stream:
            data = tomllib.load(stream)
    except tomllib.TOMLDecodeError as error:
        raise CampaignError(f"{source}: not valid TOML: {error}") from None
    return campaign_from_data(data, source, path.resolve().parent)


def campaign_from_data(data: dict, source: str, base_dir: Path) -> CampaignSpec:
    """A spec from parsed TOML; ``base_dir`` resolves a relative scenario path."""
    path = Path(base_dir) / Path(source).name
    for key in data:
        if key not in SPEC_KEYS:
            raise CampaignError(f"{source}: unknown key {key!r} in the top level"
                                f"{_suggest(key, SPEC_KEYS)}")
    method = data.get("method", "monte-carlo")
    if method not in METHODS:
        raise CampaignError(f"{source}: method = {method!r}{_suggest(str(method), METHODS)}")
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
    scenario = str(data.get("scenario", ""))
    if not scenario:
        raise CampaignError(f"{source}: no 'scenario' key")
    relative = path.parent / scenario
    if scenario.endswith(".toml") and not Path(scenario).is_absolute() and relative.exists():
        scenario = str(relative.resolve())
    parameters = {}
    for key, value in dict(data.get("parameters", {})).items():
        if "." not in key:
            raise CampaignError(f"{source}: parameters key {key!r} must be 'component.parameter'")
        parameters[key] = _distribution(value, f"parameters.{key!r}", source)
    coefficients_table = dict(data.get("coefficients", {}))
    component = coefficients_table.pop(COEFFICIENT_COMPONENT_KEY, "plant")
    coefficients = {}
    if coefficients_table:
        from seasquirt_fmus.plant.sixdof import TABLE_A2_1
        known = {f.name for f in fields(TABLE_A2_1)} | {ALL_COEFFICIENTS}
        for key, value in coefficients_table.items():
            if key not in known:
                raise CampaignError(f"{source}: unknown key {key!r} in [coefficients] (not a "
                                    f"SixDofCoefficients name){_suggest(key, known)}")
            coefficients[key] = _distribution(value, f"coefficients.{key}", source)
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
        source=source, raw=data, ceiling=ceiling)
    scenario = _base_scenario(spec)  # fail now, with the spec's name, if the scenario is wrong
    if ceiling:
        from .ceiling import ESTIMATOR, PLANT
        missing = [c for c in (PLANT, ESTIMATOR, "mission") if c not in scenario.components]
        if missing:
            raise CampaignError(f"{source}: ceiling = true needs components {missing} in "
                                f"scenario {scenario.name!r}")
    return spec


def _base_scenario(spec: CampaignSpec) -> Scenario:
    scenario = load_scenario(spec.scenario)
    if spec.stop_time is not None:
        scenario = scenario.with_experiment(stop_time=spec.stop_time)
    for key in spec.parameters:
        component = key.split(".", 1)[0]
        if component != "experiment" and component not in scenario.components:
            raise CampaignError(f"{spec.source}: parameters.{key!r}: scenario {scenario.name!r} "
                                f"has no component {component!r}"
                                f"{_suggest(component, scenario.components)}")
        if component == "experiment" and key != "experiment.seed":
            raise CampaignError(f"{spec.source}: parameters.{key!r}: of the experiment only "
                                "'experiment.seed' can vary")
    if spec.coefficients and spec.coefficient_component not in scenario.components:
        raise CampaignError(f"{spec.source}: coefficients.component = "
                            f"{spec.coefficient_component!r} is not a component of "
                            f"{scenario.name!r}")
    return scenario


# -- plan ----------------------------------------------------------------------
def derived_seed(campaign_seed: int, run: int) -> int:
    """Scenario seed of run ``run``: deterministic, distinct per run, < 2**31 - 1."""
    return zlib.crc32(f"{campaign_seed}:{run}".encode()) % (2**31 - 1)


def _nominal_coefficients(scenario: Scenario, component: str) -> dict:
    from seasquirt_fmus.plant.sixdof import TABLE_A2_1, parse_overrides
    nominal = {f.name: getattr(TABLE_A2_1, f.name) for f in fields(TABLE_A2_1)}
    text = scenario.components[component].parameters.get("coefficient_overrides", "")
    nominal.update(parse_overrides(text, "coefficient_overrides"))
    return nominal


def _format_number(value: float) -> str:
    return repr(float(value))


def plan_runs(spec: CampaignSpec) -> list:
    """Every run of the campaign: [{"run": k, "seed": s, "values": {column: value}}]."""
    scenario = _base_scenario(spec)
    coefficient_names = []
    if spec.coefficients:
        nominal = _nominal_coefficients(scenario, spec.coefficient_component)
        named = [n for n in spec.coefficients if n != ALL_COEFFICIENTS]
        if ALL_COEFFICIENTS in spec.coefficients:
            coefficient_names = [n for n in nominal if n.startswith(HYDRODYNAMIC_PREFIXES)
                                 and n not in NOT_HYDRODYNAMIC and nominal[n] != 0.0]
        coefficient_names = sorted(set(coefficient_names) | set(named), key=list(nominal).index)
    axes = [(f"{key}", spec.parameters[key]) for key in spec.parameters] + [
        (f"coefficient.{name}", spec.coefficients.get(name, spec.coefficients.get(ALL_COEFFICIENTS)))
        for name in coefficient_names]
    points = []
    if spec.method == "grid":
        grid = [[]]
        for column, distribution in axes:
            grid = [point + [(column, value)] for point in grid for value in distribution.arguments]
        for point in grid:
            for _ in range(spec.repeats):
                points.append(dict(point))
        draws = [None] * len(points)
    else:
        points = [None] * spec.runs
        draws = list(range(spec.runs))
    runs = []
    for k, point in enumerate(points):
        if point is None:
            rng = np.random.default_rng([spec.seed, draws[k]])
            point = {column: distribution.draw(rng) for column, distribution in axes}
        seed = point.get("experiment.seed", derived_seed(spec.seed, k))
        runs.append({"run": k, "seed": int(seed), "values": point})
    return runs


def scenario_for(spec: CampaignSpec, run: dict, base: Scenario | None = None) -> Scenario:
    """The scenario of one planned run: parameters, coefficient string, seed applied."""
    base = base or _base_scenario(spec)
    components = {n: Component(c.name, c.fmu, dict(c.parameters))
                  for n, c in base.components.items()}
    factors = {}
    for column, value in run["values"].items():
        if column.startswith("coefficient."):
            factors[column.split(".", 1)[1]] = float(value)
        elif column != "experiment.seed":
            component, parameter = column.split(".", 1)
            components[component].parameters[parameter] = value
    if factors:
        target = components[spec.coefficient_component]
        nominal = _nominal_coefficients(base, spec.coefficient_component)
        existing = {}
        from seasquirt_fmus.plant.sixdof import parse_overrides
        existing.update(parse_overrides(target.parameters.get("coefficient_overrides", ""),
                                        "coefficient_overrides"))
        for name, factor in factors.items():
            existing[name] = nominal[name] * factor
        target.parameters["coefficient_overrides"] = "; ".join(
            f"{name}={_format_number(value)}" for name, value in existing.items())
    scenario = Scenario(base.name, base.description, base.experiment, components,
                        base.connections, base.order, base.record, base.source)
    return scenario.with_experiment(seed=int(run["seed"]))


# -- one run (executes on a worker) -------------------------------------------
def safety_net_limits(scenario: Scenario) -> dict:
    """{channel: envelope half-width} of the scenario's estimators (their defaults if unset)."""
    limits = dict(SAFETY_NET_LIMITS)
    for channel in limits:
        component = scenario.components.get(f"estimator_{channel}")
        value = component.parameters.get("safety_net_limit", -1.0) if component else -1.0
        if isinstance(value, (int, float)) and value > 0:
            limits[channel] = float(value)
    return limits


def run_metrics(summary: dict, result=None, limits: dict | None = None) -> dict:
    """The fixed scalar columns of :data:`METRIC_COLUMNS` from a run summary.

    Parameters
    ----------
    summary : dict
        The run's summary (``run_scenario(...).summary``).
    result : Result, optional
        The recorded run, for the learning columns
        (:func:`seasquirt.metrics.learning_metrics`); NaN without it.
    limits : dict, optional
        {channel: safety-net envelope half-width}, see :func:`safety_net_limits`.

    Returns
    -------
    dict
        Every column of :data:`METRIC_COLUMNS`, in order.
    """
    metrics = summary.get("metrics", {}) or {}
    row = {column: math.nan for column in METRIC_COLUMNS}
    if result is not None:
        row.update(learning_metrics(result, limits))
    for channel, steps in metrics.get("channels", {}).items():
        if channel not in ("depth", "heading"):
            continue
        settled = [s["settling_time"] for s in steps if s["settling_time"] is not None]
        row[f"{channel}.steps"] = len(steps)
        if steps:
            row[f"{channel}.settled_share"] = len(settled) / len(steps)
            row[f"{channel}.mean_settling_time"] = float(np.mean(settled)) if settled else math.nan
            row[f"{channel}.max_overshoot_percent"] = max(s["overshoot_percent"] for s in steps)
            row[f"{channel}.mean_abs_steady_state_error"] = float(np.mean(
                [abs(s["steady_state_error"]) for s in steps]))
            row[f"{channel}.iae"] = float(sum(s["iae"] for s in steps))
            row[f"{channel}.mean_output_variance"] = float(np.mean(
                [s["output_variance"] for s in steps]))
            row[f"{channel}.mean_control_variance"] = float(np.mean(
                [s["control_variance"] for s in steps]))
    for estimator, entry in metrics.get("supervisors", {}).items():
        for metric in _SUPERVISOR_METRICS:
            column = f"{estimator}.{metric}"
            if column in row and metric in entry:
                row[column] = entry[metric]
    row["non_finite_values"] = metrics.get("non_finite_values", math.nan)
    row["steps_completed"] = summary.get("steps_completed", 0)
    row["wall_time_s"] = summary.get("wall_time_s", math.nan)
    row["real_time_factor"] = summary.get("real_time_factor") or math.nan
    return row


def run_task(spec_payload: dict, run: dict, fmu_dir: str | None = None) -> dict:
    """Run one planned run in this process (a dask task); return its table row.

    ``spec_payload`` is the spec's parsed TOML with its source (plain data, so a
    worker on another machine needs no copy of the spec file; a scenario given
    by path, and the FMU directory, must exist there). The FMUs are loaded by
    this process's own Master: nothing from fmpy is pickled across processes.
    """
    from .run import run_scenario

    spec = campaign_from_data(spec_payload["data"], spec_payload["source"],
                              Path(spec_payload["base_dir"]))
    scenario = scenario_for(spec, run)
    fmu_path = Path(fmu_dir) if fmu_dir else None
    row = {"run": run["run"], "seed": run["seed"], **run["values"]}
    if spec.ceiling:
        from .ceiling import run_ceiling
        output, fit_columns, error = run_ceiling(scenario, fmu_path)
        row.update(fit_columns)
        if error:
            row["error"] = error
            return row
    else:
        output = run_scenario(scenario, out_dir=None, fmu_dir=fmu_path, plot=False)
    row.update(run_metrics(output.summary, output.result, safety_net_limits(scenario)))
    row["error"] = output.error or ""
    return row


# -- table ---------------------------------------------------------------------
def _columns(runs: list, ceiling: bool = False) -> list:
    value_columns = list(runs[0]["values"]) if runs else []
    fit_columns = []
    if ceiling:
        from .ceiling import FIT_COLUMNS
        fit_columns = list(FIT_COLUMNS)
    return ["run", "seed"] + value_columns + fit_columns + list(METRIC_COLUMNS) + ["error"]


def _cell(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def read_rows(path: Path) -> list:
    """Rows of a campaign table as dicts of strings (complete lines only)."""
    path = Path(path)
    if not path.exists():
        return []
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]  # a run cut off mid-line is not done
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        return []
    return [dict(zip(header, row)) for row in reader if len(row) == len(header)]


class _Table:
    """Append-only CSV: header once, one fsync'd line per finished run."""

    def __init__(self, path: Path, columns: list):
        self.path = Path(path)
        self.columns = columns
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):  # drop a half-written last line
                with open(self.path, "r+b") as stream:
                    stream.truncate(data.rfind(b"\n") + 1)
            first = data.split(b"\n", 1)[0].decode() if data else ""
            if first and next(csv.reader([first])) != columns:
                raise CampaignError(f"{self.path}: its columns differ from this campaign's")
        self.stream = open(self.path, "a", newline="")
        if self.stream.tell() == 0:
            self._write(columns)

    def _write(self, cells):
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(cells)
        self.stream.write(buffer.getvalue())
        self.stream.flush()
        os.fsync(self.stream.fileno())

    def append(self, row: dict):
        self._write([_cell(row.get(c, "")) for c in self.columns])

    def close(self):
        self.stream.close()


# -- progress --------------------------------------------------------------------
class ProgressBar:
    """``[#####-----] 12/20 runs, 1 failed, 0:42 elapsed, ETA 0:30`` on one line."""

    def __init__(self, total: int, stream=sys.stderr, width: int = 30):
        self.total, self.stream, self.width = total, stream, width
        self.done = self.failed = 0
        self.started = wallclock.perf_counter()

    @staticmethod
    def _clock(seconds: float) -> str:
        seconds = int(round(seconds))
        return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"

    def update(self, failed: bool = False):
        self.done += 1
        self.failed += bool(failed)
        self.show()

    def show(self):
        fraction = self.done / self.total if self.total else 1.0
        filled = int(round(fraction * self.width))
        elapsed = wallclock.perf_counter() - self.started
        eta = elapsed / self.done * (self.total - self.done) if self.done else math.nan
        text = (f"\r[{'#' * filled}{'-' * (self.width - filled)}] {self.done}/{self.total} runs"
                + (f", {self.failed} failed" if self.failed else "")
                + f", {self._clock(elapsed)} elapsed"
                + (f", ETA {self._clock(eta)}" if self.done and self.done < self.total else ""))
        print(text, end="\n" if self.done >= self.total else "", file=self.stream, flush=True)


# -- the campaign ------------------------------------------------------------------
def start_client(scheduler: str | None = None, workers: int = 2):
    """A dask Client: of ``scheduler``, or of a new loopback LocalCluster.

    Every socket of the local cluster (scheduler, its always-on HTTP server on a
    free port, nannies, workers) listens on 127.0.0.1 only.
    """
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address="127.0.0.1:0",
                           worker_dashboard_address=None, silence_logs=40)
    return Client(cluster), cluster


def run_campaign(spec: CampaignSpec, out_dir: Path, client=None, workers: int = 2,
                 resume: bool = False, limit: int | None = None, fmu_dir: Path | None = None,
                 progress: bool = True, plot: bool = True) -> dict:
    """Run the runs of ``spec`` not yet in ``out_dir/runs.csv``; return a short report.

    ``limit`` caps the runs started in this call (an interruption on purpose).
    """
    out_dir = Path(out_dir)
    runs = plan_runs(spec)
    rows_path = out_dir / ROWS_FILE
    spec_path = out_dir / SPEC_FILE
    fingerprint = spec.fingerprint()
    done_rows = read_rows(rows_path)
    if done_rows or spec_path.exists():
        if not resume:
            raise CampaignError(f"{out_dir} already holds a campaign ({len(done_rows)} runs "
                                "done): pass --resume to continue it, or choose another --out")
        if spec_path.exists():
            previous = json.loads(spec_path.read_text()).get("fingerprint")
            if previous != fingerprint:
                raise CampaignError(f"{spec_path}: the campaign there has another plan "
                                    f"(fingerprint {previous}, this spec {fingerprint}); "
                                    "use another --out")
    out_dir.mkdir(parents=True, exist_ok=True)
    from .results import atomic_write_text
    atomic_write_text(spec_path, json.dumps({"name": spec.name, "source": spec.source,
                                             "fingerprint": fingerprint, "runs": len(runs),
                                             "spec": spec.raw}, indent=2, sort_keys=True,
                                            default=str) + "\n")
    done = {int(r["run"]) for r in done_rows if r.get("run", "").isdigit()}
    todo = [r for r in runs if r["run"] not in done]
    if limit is not None:
        todo = todo[:limit]
    report = {"planned": len(runs), "already_done": len(done), "submitted": len(todo),
              "finished": 0, "failed": 0, "rows": str(rows_path)}
    table = _Table(rows_path, _columns(runs, spec.ceiling))
    own_client = client is None
    cluster = None
    started = wallclock.perf_counter()
    try:
        if todo:
            if own_client:
                client, cluster = start_client(None, workers)
            from dask.distributed import as_completed
            payload = {"data": spec.raw, "source": spec.source,
                        "base_dir": str(Path(spec.source).resolve().parent)}
            futures = [client.submit(run_task, payload, run,
                                     str(fmu_dir) if fmu_dir else None,
                                     key=f"seasquirt-{fingerprint}-run-{run['run']}", pure=False)
                       for run in todo]
            bar = ProgressBar(len(todo)) if progress else None
            try:
                for future in as_completed(futures):
                    try:
                        row = future.result()
                    except Exception as error:  # noqa: BLE001 - record and go on
                        run = todo[futures.index(future)]
                        row = {"run": run["run"], "seed": run["seed"], **run["values"],
                               "error": f"{type(error).__name__}: {error}".replace("\n", " ")}
                    table.append(row)
                    failed = bool(row.get("error"))
                    report["finished"] += 1
                    report["failed"] += failed
                    if bar is not None:
                        bar.update(failed)
            except KeyboardInterrupt:
                for future in futures:
                    future.cancel()
                report["interrupted"] = True
    finally:
        table.close()
        if own_client and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    report["wall_time_s"] = wallclock.perf_counter() - started
    if plot:
        rows = read_rows(rows_path)
        if rows:
            report["plot"] = str(plot_summary(rows, out_dir / PLOT_FILE, spec))
    return report


# -- plot ------------------------------------------------------------------------
_PLOTTED = {"depth.iae": "ft s", "heading.iae": "deg s", "depth.max_overshoot_percent": "%",
            "heading.max_overshoot_percent": "%", "depth.mean_settling_time": "s",
            "heading.mean_settling_time": "s"}


def _floats(rows, column):
    values = []
    for row in rows:
        try:
            values.append(float(row.get(column, "nan")))
        except ValueError:
            values.append(math.nan)
    return np.array(values)


def plot_summary(rows: list, path: Path, spec: CampaignSpec) -> Path:
    """Histograms of the main metrics and the depth IAE against each varied input."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .ceiling import FIT_COLUMNS
    varied = [c for c in rows[0] if c not in METRIC_COLUMNS and c not in FIT_COLUMNS
              and c not in ("run", "seed", "error")]
    scatter = varied[:6]
    panels = len(_PLOTTED) + len(scatter)
    columns = 3
    lines = -(-panels // columns)
    figure, axes = plt.subplots(lines, columns, figsize=(12, 3.2 * lines), squeeze=False)
    for ax in axes.flat[panels:]:
        ax.set_visible(False)
    for ax, metric in zip(axes.flat, _PLOTTED):
        values = _floats(rows, metric)
        finite = values[np.isfinite(values)]
        if len(finite):
            ax.hist(finite, bins=min(30, max(5, len(finite) // 3)), color="tab:blue", alpha=0.8)
        ax.set_title(f"{metric} ({len(finite)}/{len(values)} finite)", fontsize=9)
        ax.set_xlabel(f"[{_PLOTTED[metric]}]", fontsize=8)
        ax.set_ylabel("runs", fontsize=8)
    iae = _floats(rows, "depth.iae")
    for ax, column in zip(list(axes.flat)[len(_PLOTTED):], scatter):
        ax.plot(_floats(rows, column), iae, ".", alpha=0.6)
        ax.set_xlabel(column, fontsize=8)
        ax.set_ylabel("depth.iae [ft s]", fontsize=8)
    failed = sum(1 for r in rows if r.get("error"))
    figure.suptitle(f"campaign {spec.name}: {len(rows)} runs, {failed} failed", fontsize=11)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    figure.savefig(tmp, dpi=90)
    plt.close(figure)
    os.replace(tmp, path)
    return path


# -- command line ------------------------------------------------------------------
def cmd_campaign(args) -> int:
    spec = load_campaign(args.spec)
    out_dir = Path(args.out) if args.out else Path("results") / "campaigns" / spec.name
    client, cluster = (start_client(args.scheduler, args.workers) if args.scheduler
                       else (None, None))
    print(f"campaign {spec.name} ({spec.source}): {spec.method}, scenario {spec.scenario}"
          + (f", scheduler {args.scheduler}" if args.scheduler else
             f", local cluster of {args.workers} worker(s) on 127.0.0.1"), file=sys.stderr)
    try:
        report = run_campaign(spec, out_dir, client=client, workers=args.workers,
                              resume=args.resume, limit=args.limit, fmu_dir=args.fmu_dir,
                              progress=not args.quiet, plot=not args.no_plot)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    print(f"{report['finished']} run(s) finished ({report['failed']} failed), "
          f"{report['already_done']} already done, {report['planned']} planned; "
          f"{report['wall_time_s']:.1f} s wall")
    print(f"wrote csv: {report['rows']}")
    if "plot" in report:
        print(f"wrote png: {report['plot']}")
    return 1 if report["failed"] or report.get("interrupted") else 0


def register(subparsers) -> None:
    """Add ``seasquirt campaign`` to the CLI."""
    parser = subparsers.add_parser(
        "campaign", help="Monte Carlo or grid campaign of a scenario on dask.distributed")
    parser.add_argument("spec", help="campaign TOML file or built-in campaign name "
                        f"({', '.join(builtin_campaigns()) or 'none'})")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of an existing dask scheduler (default: a LocalCluster "
                             "on 127.0.0.1)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the local cluster (default 2)")
    parser.add_argument("--resume", action="store_true",
                        help="continue a campaign in --out: run only the runs not in its table")
    parser.add_argument("--out", help="output directory (default: results/campaigns/<name>)")
    parser.add_argument("--limit", type=int, default=None,
                        help="start at most this many of the remaining runs")
    parser.add_argument("--no-plot", action="store_true", help="skip the summary PNG")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=cmd_campaign)
