"""The scenario's slave classes stepped in this process, without FMI.

Per-component CPU cost of do_step (the controllers' and the mission's per-sample
cost among them), cProfile's hot spots per component, and the bare six-dof
vehicle's cost per step and per right-hand side.
"""

from __future__ import annotations

import cProfile
import importlib
import math
import pstats
import time
import tomllib
from pathlib import Path

from seasquirt.master import Master
from seasquirt.scenario import Scenario, component_seed

ROOT = Path(__file__).resolve().parents[1]
T = 0.2  # [s] sample period

def _registry() -> dict:
    """model_name -> slave class, from every fmus/*/fmus.toml."""
    classes = {}
    for toml in sorted((ROOT / "fmus").glob("*/fmus.toml")):
        for entry in tomllib.loads(toml.read_text()).get("fmu", []):
            module, _, cls = entry["slave"].partition(":")
            classes[entry["model_name"]] = (f"seasquirt_fmus.{module}", cls)
    return classes


class InProcessSystem:
    """The scenario's slave classes stepped directly: attribute copies, no FMI."""

    def __init__(self, scenario: Scenario):
        registry = _registry()
        self.scenario = scenario
        self.slaves = {}
        for name in scenario.order:
            component = scenario.components[name]
            module, cls = registry[component.fmu]
            slave = getattr(importlib.import_module(module), cls)(instance_name=name)
            slave.setup_experiment(scenario.experiment.start_time, None, None)
            parameters = dict(component.parameters)
            names = {v.name for v in slave.vars.values()}
            if "seed" in names and "seed" not in parameters:
                parameters["seed"] = component_seed(scenario.experiment.seed, name)
            if "sample_time" in names and "sample_time" not in parameters:
                parameters["sample_time"] = scenario.experiment.step_size
            for parameter, value in parameters.items():
                choices = slave._meta[parameter]["choices"]
                if choices is not None and isinstance(value, str):
                    value = choices.value(value)  # a host sets a choice's Integer
                slave._checked_set(parameter, value)
            slave.exit_initialization_mode()
            if slave._failed:
                raise RuntimeError(f"{name}: {slave._failed}")
            self.slaves[name] = slave
        probe = Master(scenario)
        try:
            connections = probe.concrete_connections()
        finally:
            probe.close()
        self.wiring = {name: [] for name in scenario.order}
        for c in connections:
            self.wiring[c.target_component].append(
                (self.slaves[c.source_component], c.source_variable, c.target_variable))
        self.elapsed = {name: 0.0 for name in scenario.order}

    def run(self, steps: int, per_component: bool = False) -> None:
        h = self.scenario.experiment.communication_step
        t0 = self.scenario.experiment.start_time
        plan = [(name, self.slaves[name], self.wiring[name]) for name in self.scenario.order]
        clock = time.thread_time  # CPU time: robust to other processes' load
        for n in range(steps):
            t = t0 + n * h
            for name, slave, inputs in plan:
                for source, output, input_ in inputs:
                    setattr(slave, input_, getattr(source, output))
                if per_component:
                    start = clock()
                    ok = slave.do_step(t, h)
                    self.elapsed[name] += clock() - start
                else:
                    ok = slave.do_step(t, h)
                if not ok:
                    raise RuntimeError(f"{name}: doStep at t = {t} failed")


def time_in_process(scenario: Scenario) -> dict:
    system = InProcessSystem(scenario)
    steps = scenario.experiment.steps
    wall, cpu = time.perf_counter(), time.process_time()
    system.run(steps)
    return {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu,
            "steps": steps}


def component_breakdown(scenario: Scenario) -> dict:
    """CPU us per 0.2 s step of each component's do_step, in process."""
    system = InProcessSystem(scenario)
    steps = scenario.experiment.steps
    system.run(steps, per_component=True)
    return {name: seconds / steps * 1e6 for name, seconds in system.elapsed.items()}


def hot_spots(scenario: Scenario, top: int = 8) -> dict:
    """cProfile of the in-process run: per component, the functions with most own time.

    cProfile inflates Python-call-heavy code, so the shares matter, not the absolute
    numbers; ``share_of_component`` is own time over the component's do_step total.
    """
    system = InProcessSystem(scenario)
    steps = scenario.experiment.steps
    profile = cProfile.Profile(time.thread_time)  # CPU time: preemption is not charged
    profile.enable()
    system.run(steps)
    profile.disable()
    stats = pstats.Stats(profile).stats  # (file, line, func) -> (cc, nc, tt, ct, callers)
    areas = {"plant": "/plant/", "estimator": "/estimator/", "controller": "/controller/",
             "mission": "/mission/", "common": "/common/"}
    totals = {}
    # C functions (numpy ufuncs and methods, math, builtins) have no file: their
    # time is charged, per call edge, to the area of the Python caller.
    builtins = {}
    for (file, line, function), (_, _, _, _, callers) in stats.items():
        if file != "~":
            continue
        for (caller_file, _, _), edge in callers.items():
            for area, marker in areas.items():
                if marker in caller_file:
                    entry = builtins.setdefault(area, {}).setdefault(function, [0, 0.0])
                    entry[0] += edge[1]
                    entry[1] += edge[2]
    for (file, line, function), (_, calls, own, cumulative, _) in stats.items():
        if function == "do_step" and file.endswith("common/fmi.py"):
            continue
        for area, marker in areas.items():
            if marker in file:
                totals.setdefault(area, []).append(
                    {"function": f"{Path(file).parent.name}/{Path(file).name}:{line}"
                                 f"({function})",
                     "calls_per_step": calls / steps, "own_us_per_step": own / steps * 1e6,
                     "cumulative_us_per_step": cumulative / steps * 1e6})
    report = {}
    for area, rows in totals.items():
        rows.sort(key=lambda r: -r["own_us_per_step"])
        total_own = sum(r["own_us_per_step"] for r in rows)
        for r in rows:
            r["share_of_area_own_time"] = r["own_us_per_step"] / total_own if total_own else 0
        c_calls = sorted(({"function": name, "calls_per_step": count / steps,
                           "own_us_per_step": seconds / steps * 1e6}
                          for name, (count, seconds) in builtins.get(area, {}).items()),
                         key=lambda r: -r["own_us_per_step"])
        report[area] = {"profiled_own_us_per_step": total_own, "top": rows[:top],
                        "c_functions_us_per_step": sum(r["own_us_per_step"] for r in c_calls),
                        "top_c_functions": c_calls[:top]}
    return report


def algorithm_costs(repeats: int = 3, steps: int = 1000) -> dict:
    """The bare six-dof vehicle (default set and step), no slave adapter: us per 0.2 s step
    (best of repeats) and per right-hand side evaluation."""
    from seasquirt_fmus.plant.sixdof import SixDofVehicle

    vehicle = SixDofVehicle(initial_depth=5.0)
    times = []
    for _ in range(repeats):
        start = time.process_time()
        for n in range(steps):
            vehicle.advance(n * T, T, *_commands(n))
        times.append((time.process_time() - start) / steps * 1e6)
    rhs = vehicle._rhs
    u, v, w, p, q, r, _, _, depth, phi, theta, psi = vehicle.state
    buoyancy = vehicle.coefficients.buoyancy
    start = time.process_time()
    for _ in range(steps):
        rhs(u, v, w, p, q, r, depth, phi, theta, psi, 1.0, 1.5, 1.7, buoyancy, 0.0)
    rhs_us = (time.process_time() - start) / steps * 1e6
    calls = 4 * int(round(T / vehicle.internal_step))
    return {"sixdof_advance_us": min(times), "sixdof_rhs_us": rhs_us,
            "sixdof_internal_step_s": vehicle.internal_step,
            "sixdof_rhs_calls_per_step": calls,
            "sixdof_rhs_share_of_advance": calls * rhs_us / min(times)}


def _commands(n: int) -> tuple:
    """[lbf] a thrust pattern like the mission's: vertical steps, turns at 2 ft/s."""
    turn = 0.5 * math.sin(0.01 * n)
    return (2.0 + 1.5 * math.sin(0.03 * n), 1.68 + turn, 1.68 - turn)
