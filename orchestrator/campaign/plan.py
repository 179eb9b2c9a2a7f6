"""Campaign plans: every run of a spec, with its parameter draws and its seed.

A plan depends on the spec alone, never on the cluster: run k is the same run
whichever worker runs it, in whatever order, and a resumed campaign plans the
same runs (its fingerprint, :meth:`CampaignSpec.fingerprint`, says so).

The nominal coefficients are the scenario's ``coefficient_set`` (by item name
or value) with its own ``coefficient_overrides`` applied; the sampled factors become one
``coefficient_overrides`` string. ``experiment.seed`` may be given as a
parameter; otherwise each run's scenario seed is derived from the campaign seed
and the run number (so a run's result does not depend on which worker ran it
or in which order). The parameter draws of run k come from
``numpy.random.default_rng([seed, k])``.
"""

from __future__ import annotations

import zlib
from dataclasses import fields

import numpy as np

from ..scenario import Component, Scenario
from .spec import ALL_COEFFICIENTS, CampaignError, CampaignSpec, base_scenario

__all__ = ["plan_runs", "scenario_for", "recorded_values", "derived_seed", "HYDRODYNAMIC_PREFIXES",
           "NOT_HYDRODYNAMIC"]

HYDRODYNAMIC_PREFIXES = ("X_", "Y_", "Z_", "K_", "M_", "N_")  # hydrodynamic derivatives
NOT_HYDRODYNAMIC = frozenset({"Y_T"})  # [ft] a thruster lever arm, not a derivative


def derived_seed(campaign_seed: int, run: int) -> int:
    """Scenario seed of run ``run``: deterministic, distinct per run, < 2**31 - 1."""
    return zlib.crc32(f"{campaign_seed}:{run}".encode()) % (2**31 - 1)


def _nominal_coefficients(scenario: Scenario, component: str) -> dict:
    """The component's six-dof coefficients: its ``coefficient_set``, then its overrides.

    The set defaults to the plant's own default (``calibrated``), so a factor
    scales the vehicle the scenario flies, never Table A2.1 as printed unless
    the scenario asks for it.
    """
    from seasquirt_fmus.plant.sixdof import (COEFFICIENT_SETS, DEFAULT_COEFFICIENT_SET,
                                             parse_overrides)
    parameters = scenario.components[component].parameters
    name = parameters.get("coefficient_set", DEFAULT_COEFFICIENT_SET)
    items = list(COEFFICIENT_SETS)  # the plant's choice numbers its items 1..n in this order
    if isinstance(name, int) and not isinstance(name, bool) and 1 <= name <= len(items):
        name = items[name - 1]  # the item's value, which a scenario may write too
    if name not in COEFFICIENT_SETS:
        raise CampaignError(f"component {component!r}: coefficient_set = {name!r} is not one of "
                            + ", ".join(f"{n!r} ({i})" for i, n in enumerate(items, start=1)))
    if parameters.get("coefficient_overrides_rows"):
        # the sampled factors are written as the text form, which replaces the numeric one
        raise CampaignError(f"component {component!r} sets its coefficient overrides in the "
                            "numeric form (coefficient_overrides_rows); a campaign that scales "
                            "coefficients needs them as text: coefficient_overrides = "
                            '"name=value; ..."')
    base = COEFFICIENT_SETS[name]
    nominal = {f.name: getattr(base, f.name) for f in fields(base)}
    text = parameters.get("coefficient_overrides", "")
    nominal.update(parse_overrides(text, "coefficient_overrides"))
    return nominal


def _format_number(value: float) -> str:
    return repr(float(value))


def plan_runs(spec: CampaignSpec) -> list:
    """Every run of the campaign: [{"run": k, "seed": s, "values": {column: value}}]."""
    scenario = base_scenario(spec)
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


def recorded_values(spec: CampaignSpec, run: dict) -> dict:
    """The values one run flies with, for its table row: the draws, then ``spec.fixed``.

    A fixed value that replaces a draw is recorded in the draw's column, so a
    row never states a value the run did not use.
    """
    return {**run["values"], **spec.fixed}


def scenario_for(spec: CampaignSpec, run: dict, base: Scenario | None = None) -> Scenario:
    """The scenario of one planned run: parameters, fixed values, coefficient string, seed."""
    base = base or base_scenario(spec)
    components = {n: Component(c.name, c.fmu, dict(c.parameters))
                  for n, c in base.components.items()}
    factors = {}
    for column, value in run["values"].items():
        if column.startswith("coefficient."):
            factors[column.split(".", 1)[1]] = float(value)
        elif column != "experiment.seed":
            component, parameter = column.split(".", 1)
            components[component].parameters[parameter] = value
    for column, value in spec.fixed.items():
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
