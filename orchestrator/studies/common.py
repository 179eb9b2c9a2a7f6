"""What every study shares: claims, CSV and figure output, scenario variants, run helpers.

A study is a function ``run(context) -> StudyReport``. It writes its data as CSV into
``context.data_dir`` and its figures as PNG into ``context.figure_dir``, and returns the
claims: each is a statement worded as the thesis words it, where the thesis says it, the
numbers measured here (``values``, also written to ``<study>-claims.csv``), the measured
result as text formatted from exactly those numbers, whether the claim holds, and why the
replication differs where it does.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import matplotlib

matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt  # noqa: E402

from ..scenario import Component, Connection, Scenario, load_scenario  # noqa: E402

__all__ = ["Claim", "ClaimSpec", "StudyReport", "StudyContext", "write_columns",
           "read_columns", "save_figure", "variant", "run", "schedule_text",
           "random_depth_schedule", "first_time_within", "plot_depths", "FIGURE_DPI", "HOLDS"]

FIGURE_DPI = 100  # [dots/inch] small committed PNGs
HOLDS = ("yes", "no", "partly", "not run")


@dataclass
class Claim:
    """One row of a study's table.

    ``measured`` is a format string over ``values`` (e.g. ``"{settle:.1f} s"``), so the
    text in docs/replication.md is exactly the numbers in the claims CSV.
    """

    claim: str  # worded as the thesis words it
    where: str  # section / figure
    measured: str  # format string over values
    holds: str  # one of HOLDS
    explanation: str = ""
    values: dict = field(default_factory=dict)

    def measured_text(self) -> str:
        return self.measured.format(**self.values)

    def __post_init__(self):
        if self.holds not in HOLDS:
            raise ValueError(f"holds = {self.holds!r} is not one of {HOLDS}")


@dataclass(frozen=True)
class ClaimSpec:
    """A claim as data, beside its study: the thesis's words, and how to judge it.

    ``measured`` is the format string of :class:`Claim` (or a function of the values
    returning one); ``holds`` maps the values to one of HOLDS; ``explanation`` is text
    or a function of the values returning it. :meth:`evaluate` makes the table row.
    """

    claim: str  # worded as the thesis words it
    where: str  # section / figure
    measured: str | Callable[[dict], str]
    holds: Callable[[dict], str]
    explanation: str | Callable[[dict], str] = ""

    @classmethod
    def test(cls, claim, where, measured, passes, otherwise, why_not):
        """A claim that holds ("yes") when ``passes(values)``, else ``otherwise``, with the
        explanation ``why_not`` only when it does not."""
        return cls(claim, where, measured, lambda v: "yes" if passes(v) else otherwise,
                   lambda v: "" if passes(v) else why_not)

    def evaluate(self, values: dict, facts: dict | None = None) -> Claim:
        """The row for ``values`` (written to the claims CSV); ``facts`` are further
        numbers the verdict or explanation may use but the table does not show."""
        seen = {**values, **(facts or {})}
        measured = self.measured(seen) if callable(self.measured) else self.measured
        explanation = (self.explanation(seen) if callable(self.explanation)
                       else self.explanation)
        return Claim(self.claim, self.where, measured, self.holds(seen), explanation, values)


@dataclass
class StudyReport:
    name: str
    title: str
    summary: str  # what was simulated, in one paragraph
    claims: list
    figures: list  # Paths of PNGs
    data: list  # Paths of CSVs
    wall_time_s: float = 0.0


@dataclass
class StudyContext:
    """Where a study writes; ``quick`` asks for the study's short mode (see :meth:`sized`)."""

    name: str
    data_dir: Path
    figure_dir: Path
    fmu_dir: Path | None = None
    quick: bool = False
    figures: list = field(default_factory=list)
    data: list = field(default_factory=list)

    def sized(self, full, short):
        """``full`` for the replication, ``short`` in quick mode.

        The short mode runs a few tens of simulated seconds: it shows that a study
        completes and writes its table, data and figures (the smoke tests of ``make
        test``), not what the study finds; its numbers mean nothing.
        """
        return short if self.quick else full

    def csv_path(self, stem: str) -> Path:
        path = self.data_dir / f"{self.name}-{stem}.csv"
        self.data.append(path)
        return path

    def figure_path(self, stem: str) -> Path:
        path = self.figure_dir / f"{self.name}-{stem}.png"
        self.figures.append(path)
        return path

    def save_figure(self, figure, stem: str) -> Path:
        """Save ``figure`` as this study's PNG ``stem``; the short mode skips the tight
        layout, the costliest part of drawing, since nobody reads its figures."""
        return save_figure(figure, self.figure_path(stem), tight=not self.quick)


def write_columns(path: Path, columns: dict) -> Path:
    """Write equal-length columns {header: sequence} as CSV with repr precision."""
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(columns)
    length = {len(v) for v in columns.values()}
    if len(length) != 1:
        raise ValueError(f"{path.name}: columns of unequal length {sorted(length)}")
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(names)
        for row in zip(*columns.values()):
            writer.writerow([v if isinstance(v, str) else repr(float(v)) for v in row])
    return path


def read_columns(path: Path) -> dict:
    """Inverse of :func:`write_columns`: {header: list}, numbers as float where they parse."""
    with open(path, newline="") as stream:
        reader = csv.reader(stream)
        names = next(reader)
        rows = list(reader)
    columns = {name: [] for name in names}
    for row in rows:
        for name, value in zip(names, row):
            try:
                columns[name].append(float(value))
            except ValueError:
                columns[name].append(value)
    return columns


def save_figure(figure, path: Path, tight: bool = True) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if tight:
        figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)
    return path


def schedule_text(rows) -> str:
    """MissionSchedule's 'time depth heading speed; ...' from (t, d, psi, speed) rows."""
    return "; ".join(" ".join(f"{v:g}" for v in row) for row in rows)


def random_depth_schedule(rng, stop_time, start_depth=5.0, low=2.0, high=8.0,
                          dwell=(20.0, 35.0), step=(1.0, 2.0)):
    """Random depth steps (Section 4.1: "random step changes in the commanded depth")."""
    rows = [(0.0, start_depth, 0.0, 0.0)]
    t, depth = 0.0, start_depth
    while True:
        t += float(rng.uniform(*dwell))
        if t >= stop_time:
            return rows
        size = float(rng.uniform(*step)) * (1 if rng.random() < 0.5 else -1)
        if not low <= depth + size <= high:
            size = -size
        depth = round(depth + size, 2)
        rows.append((round(t, 1), depth, 0.0, 0.0))


def variant(base: str | Scenario, name: str | None = None, *, stop_time=None, seed=None,
            parameters: dict | None = None, fmus: dict | None = None,
            connections: list | None = None, remove: tuple = ()) -> Scenario:
    """A copy of a scenario with parameters, FMUs, connections or components changed.

    ``parameters`` = {component: {parameter: value}} (merged), ``fmus`` = {component: model},
    ``connections`` = [(from, to)] added (an explicit connection to an input wins over a
    wildcard), ``remove`` = component names dropped with their connections.
    """
    scenario = load_scenario(base) if isinstance(base, str) else base
    components = {}
    for key, component in scenario.components.items():
        if key in remove:
            continue
        merged = dict(component.parameters)
        merged.update((parameters or {}).get(key, {}))
        components[key] = Component(key, (fmus or {}).get(key, component.fmu), merged)
    for key, values in (parameters or {}).items():
        if key not in components:
            raise KeyError(f"variant: no component {key!r} in {scenario.name}")
    extra = [Connection(a, b) for a, b in (connections or [])]
    targets = {c.target for c in extra}
    kept = [c for c in scenario.connections if c.target not in targets
            and c.source_component not in remove and c.target_component not in remove]
    order = tuple(n for n in scenario.order if n not in remove)
    changes = {}
    if stop_time is not None:
        changes["stop_time"] = float(stop_time)
    if seed is not None:
        changes["seed"] = int(seed)
    result = Scenario(name or scenario.name, scenario.description, scenario.experiment,
                      components, tuple(kept + extra), order, scenario.record, scenario.source)
    return result.with_experiment(**changes) if changes else result


def thesis_loop(scenario: Scenario) -> Scenario:
    """``scenario`` with the thesis's estimator and laws wherever it does not say otherwise.

    The profile ``thesis`` (seasquirt_fmus.common.profiles): the depth
    estimator with Section 4.1's Q and no thrust map, the controllers eq.
    3.2.5 without feedforward or the hold trim and the robust law without a
    bias term; parameters a study sets explicitly are kept. The depth model is
    eq. 2.2.2 alone whatever the scenario says: the thesis's estimator did not
    read the pitch (``pitch_speed`` 0, the pitch term is an option beyond it).
    """
    from seasquirt_fmus.common.profiles import profile

    loop = profile("thesis")
    components = {}
    for key, component in scenario.components.items():
        thesis = dict(loop.get(component.fmu, {}))
        model = {}
        if component.fmu == "SeaSquirtEstimator":
            if component.parameters.get("channel", "depth") == "depth":
                model = {"pitch_speed": 0.0}
            else:
                thesis = {}  # the profile's estimator entry is the depth channel's
        components[key] = Component(key, component.fmu,
                                    {**thesis, **component.parameters, **model})
    return Scenario(scenario.name, scenario.description, scenario.experiment, components,
                    scenario.connections, scenario.order, scenario.record, scenario.source)


def run(scenario: Scenario, context: StudyContext, stem: str):
    """Run a scenario's thesis loop (:func:`thesis_loop`) through the FMUs; write its CSV
    into the study's data; return Result."""
    from ..run import run_scenario

    output = run_scenario(thesis_loop(scenario), out_dir=None, fmu_dir=context.fmu_dir,
                          plot=False)
    if output.error:
        raise RuntimeError(f"{context.name}: {scenario.name} failed: {output.error}")
    output.result.write_csv(context.csv_path(stem))
    return output.result


def first_time_within(time, series, target, tolerance, stay=True):
    """First time after which |series - target| <= tolerance (for good if ``stay``)."""
    time = np.asarray(time, dtype=float)
    outside = np.abs(np.asarray(series, dtype=float) - target) > tolerance
    if not stay:
        inside = np.flatnonzero(~outside)
        return float(time[inside[0]]) if len(inside) else math.nan
    if not outside.any():
        return float(time[0])
    last = np.flatnonzero(outside)[-1]
    return float(time[last + 1]) if last + 1 < len(time) else math.nan


def segment(time, t0, t1):
    """Boolean mask of t0 <= time < t1."""
    time = np.asarray(time, dtype=float)
    return (time >= t0 - 1e-9) & (time < t1 - 1e-9)


def replace_component_parameters(component: Component, **values) -> Component:
    merged = dict(component.parameters)
    merged.update(values)
    return replace(component, parameters=merged)


def plot_depths(context, stem, results, t0, t1, title, reference=True, target=None):
    """Depth of each run with the command (and the reference trajectory) over [t0, t1)."""
    figure, axis = plt.subplots(figsize=(7, 3.6))
    first = next(iter(results.values()))
    mask = segment(first.time, t0, t1)
    axis.step(first.time[mask], first["mission.depth_command"][mask], "k", where="post",
              linewidth=0.8, label="command")
    if reference:
        axis.plot(first.time[mask], first["estimator_depth.desired"][mask], "k:",
                  linewidth=0.8, label="reference trajectory")
    for label, result in results.items():
        axis.plot(result.time[mask], result["plant.depth"][mask], linewidth=1, label=label)
    axis.invert_yaxis()
    axis.set_xlabel("time [s]")
    axis.set_ylabel("depth [ft]")
    axis.legend(fontsize=8)
    axis.set_title(title, fontsize=9)
    context.save_figure(figure, stem)
