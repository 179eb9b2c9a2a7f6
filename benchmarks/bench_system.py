"""The whole vehicle: our master against the FMI floor, libcosim and the bare algorithms.

Every figure is measured in this one run, systems interleaved round by round
(best round kept), so the ratios compare like with like on a shared machine:

- ``master``: the autonomous mission (orchestrator/scenarios/autonomous.toml, six
  FMUs) through our Master, Gauss-Seidel, with and without recording every output;
  also in Jacobi mode (what libcosim does);
- ``floor``: the same six components, ports and connections built from trivial
  pass-through pythonfmu FMUs (ports from fmus/common/ports.py, built like
  tests/probe.py from a throw-away source tree): the cost of the FMI boundary and
  the master alone;
- ``libcosim``: the same FMUs (real and floor) in libcosim (libcosimpy), the
  execution built in code from the scenario's connections and parameters;
- ``in_process``: the slave classes and the algorithm objects called directly in
  this process without FMI, with a per-component breakdown and cProfile's hot
  spots per component;
- ``campaign``: N ten-minute missions on a loopback LocalCluster with 1 and then
  2 workers: throughput, the extrapolated time of 1000 missions on 2 cores, and
  the parallel efficiency T1 / (2 T2).

Writes benchmarks/results/bench_system.json and bench_system.md. Measurements,
not assertions. ``python benchmarks/bench_system.py --help`` for the knobs.
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import json
import math
import os
import platform
import pstats
import shutil
import sys
import tempfile
import textwrap
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from seasquirt.master import Master, resolve_fmu  # noqa: E402
from seasquirt.results import Recorder  # noqa: E402
from seasquirt.scenario import (Component, Scenario, apply_overrides, component_seed,  # noqa: E402
                                load_scenario)

RESULTS = ROOT / "benchmarks" / "results"
T = 0.2  # [s] sample period
TARGET_RTF = 1000.0  # [-] issue 9: 1000 x real time on one core
TARGET_FLOOR_RATIO = 2.5  # [-] issue 9: within 2.5 x the FMI floor

# -- the FMI floor: pass-through FMUs with the real port tables ---------------------
FLOOR_SLAVES = '''\
"""Pass-through FMUs with the port tables of the real ones: the cost of FMI alone."""
from pythonfmu.enums import Fmi2Variability

from ..common.fmi import SlaveBase
from ..common.ports import (CONTROLLER_INPUTS, CONTROLLER_OUTPUTS, ESTIMATOR_INPUTS,
                            ESTIMATOR_OUTPUTS, MISSION_OUTPUTS, PLANT_INPUTS, PLANT_OUTPUTS)


class FloorMission(SlaveBase):
    description = "Floor: the mission's ports, constant commands"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(MISSION_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.depth_command = 5.0


class FloorEstimator(SlaveBase):
    description = "Floor: the estimator's ports, measurement passed through"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(ESTIMATOR_INPUTS, "input")
        self.add_ports(ESTIMATOR_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.state_estimate = self.measurement


class FloorController(SlaveBase):
    description = "Floor: the controllers' ports, estimate passed through"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(CONTROLLER_INPUTS, "input")
        self.add_ports(CONTROLLER_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.control = self.state_estimate


class FloorPlant(SlaveBase):
    description = "Floor: the plant's ports, command echoed"
    input_variability = Fmi2Variability.continuous
    output_variability = Fmi2Variability.continuous

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(PLANT_INPUTS, "input")
        self.add_ports(PLANT_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.thrust_vertical_held = self.thrust_vertical
'''

FLOOR_MODELS = {"MissionSchedule": "FloorMission", "SeaSquirtEstimator": "FloorEstimator",
                "PolePlacementController": "FloorController", "SeaSquirtPlant": "FloorPlant"}


def build_floor(tmp: Path) -> dict:
    """Build the four floor FMUs in a child process (as tests/probe.py does)."""
    from tests.probe import build_in_subprocess

    source = tmp / "floor_src" / "fmus"
    shutil.copytree(ROOT / "fmus" / "common", source / "common",
                    ignore=shutil.ignore_patterns("__pycache__"))
    floor = source / "floor"
    floor.mkdir(parents=True)
    (source / "__init__.py").write_text("")
    (floor / "__init__.py").write_text("")
    (floor / "slave.py").write_text(FLOOR_SLAVES)
    (floor / "fmus.toml").write_text("".join(
        f'[[fmu]]\nmodel_name = "{name}"\nslave = "floor.slave:{name}"\n'
        f'packages = ["common", "floor"]\n\n' for name in FLOOR_MODELS.values()))
    return build_in_subprocess(dest_dir=tmp / "floor_fmus", source_dir=source)


def floor_scenario(scenario: Scenario, floor: dict) -> Scenario:
    """The same components, order and connections on the floor FMUs, no parameters."""
    components = {n: Component(n, str(floor[FLOOR_MODELS[c.fmu]]), {})
                  for n, c in scenario.components.items()}
    return Scenario(scenario.name + "-floor", "FMI floor", scenario.experiment, components,
                    scenario.connections, scenario.order, scenario.record, scenario.source)


# -- our master --------------------------------------------------------------------
def time_master(scenario: Scenario, record: bool, fmu_dir=None) -> dict:
    master = Master(scenario, fmu_dir=fmu_dir)
    try:
        master.initialize()
        recorder = Recorder(master, scenario.record) if record else None
        wall, cpu = time.perf_counter(), time.process_time()
        master.run(recorder)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    finally:
        master.close()
    return {"wall_s": wall, "cpu_s": cpu, "steps": scenario.experiment.steps}


def time_master_startup(scenario: Scenario) -> float:
    start = time.perf_counter()
    master = Master(scenario)
    master.initialize()
    master.close()
    return time.perf_counter() - start


# -- libcosim ----------------------------------------------------------------------
def time_libcosim(scenario: Scenario, fmu_dir=None) -> dict:
    """The scenario as a libcosim execution built in code (fixed step = h)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    h = scenario.experiment.communication_step
    execution = CosimExecution.from_step_size(int(round(h * 1e9)))
    index, variables = {}, {}
    for name in scenario.order:
        component = scenario.components[name]
        path = resolve_fmu(component.fmu, fmu_dir)
        slave = CosimLocalSlave(fmu_path=str(path), instance_name=name)
        index[name] = execution.add_local_slave(local_slave=slave)
        variables[name] = {v.name.decode(): v for v in execution.slave_variables(index[name])}
    kinds = {CosimVariableType.REAL.value: ("real", float),
             CosimVariableType.INTEGER.value: ("integer", int),
             CosimVariableType.BOOLEAN.value: ("boolean", bool),
             CosimVariableType.STRING.value: ("string", str)}
    for name in scenario.order:
        parameters = dict(scenario.components[name].parameters)
        if "seed" in variables[name] and "seed" not in parameters:
            parameters["seed"] = component_seed(scenario.experiment.seed, name)
        if "sample_time" in variables[name] and "sample_time" not in parameters:
            parameters["sample_time"] = scenario.experiment.step_size
        for parameter, value in parameters.items():
            variable = variables[name][parameter]
            kind, convert = kinds[variable.type]
            getattr(execution, f"{kind}_initial_value")(index[name], variable.reference,
                                                        convert(value))
    # The scenario's connections with wildcards expanded exactly as our master does.
    probe = Master(scenario, fmu_dir=fmu_dir)
    try:
        connections = probe.concrete_connections()
    finally:
        probe.close()
    for c in connections:
        source = variables[c.source_component][c.source_variable]
        target = variables[c.target_component][c.target_variable]
        kind, _ = kinds[source.type]
        status = getattr(execution, f"connect_{kind}_variables")(
            index[c.source_component], source.reference, index[c.target_component],
            target.reference)
        if status != 0:
            raise RuntimeError(f"libcosim: cannot connect {c.source} -> {c.target}")
    steps = scenario.experiment.steps
    if not execution.step(1):  # initialization happens at the first step
        raise RuntimeError("libcosim: first step failed")
    wall, cpu = time.perf_counter(), time.process_time()
    if not execution.step(steps - 1):
        raise RuntimeError("libcosim: step failed")
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    del execution
    return {"wall_s": wall, "cpu_s": cpu, "steps": steps - 1}


# -- in process, without FMI ------------------------------------------------------------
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
    """The bare six-dof vehicle, no slave adapter: us per 0.2 s step (best of repeats)."""
    from seasquirt_fmus.plant.sixdof import SixDofVehicle, TABLE_A2_1, apply_overrides

    coefficients = apply_overrides(TABLE_A2_1, "M_uw=0.29; N_uv=-0.05")
    vehicle = SixDofVehicle(coefficients, 0.02, initial_depth=5.0)
    times = []
    for _ in range(repeats):
        start = time.process_time()
        for n in range(steps):
            vehicle.advance(n * T, T, *_commands(n))
        times.append((time.process_time() - start) / steps * 1e6)
    rhs = vehicle._rhs
    state = list(vehicle.state)
    start = time.process_time()
    for _ in range(steps):
        rhs(state, 1.0, 1.5, 1.7, coefficients.buoyancy, 0.0)
    rhs_us = (time.process_time() - start) / steps * 1e6
    return {"sixdof_advance_us": min(times), "sixdof_rhs_us": rhs_us,
            "sixdof_rhs_calls_per_step": 4 * int(round(T / 0.02)),
            "sixdof_rhs_share_of_advance": 4 * int(round(T / 0.02)) * rhs_us / min(times)}


def _commands(n: int) -> tuple:
    """[lbf] a thrust pattern like the mission's: vertical steps, turns at 2 ft/s."""
    turn = 0.5 * math.sin(0.01 * n)
    return (2.0 + 1.5 * math.sin(0.03 * n), 1.68 + turn, 1.68 - turn)


def plant_step_sweep(duration: float = 480.0) -> dict:
    """Cost and accuracy of the six-dof RK4 step: what a larger internal step buys.

    Every vehicle gets the same held commands; the deviation is from the 0.01 s
    solution, over ``duration`` seconds.
    """
    from seasquirt_fmus.plant.sixdof import SixDofVehicle, TABLE_A2_1, apply_overrides

    coefficients = apply_overrides(TABLE_A2_1, "M_uw=0.29; N_uv=-0.05")
    steps = int(round(duration / T))
    traces = {}
    for internal in (0.01, 0.02, 0.05, 0.1, 0.2):
        vehicle = SixDofVehicle(coefficients, internal, initial_depth=5.0)
        depth, heading = np.zeros(steps), np.zeros(steps)
        start = time.process_time()
        for n in range(steps):
            vehicle.advance(n * T, T, *_commands(n))
            depth[n], heading[n] = vehicle.depth, vehicle.heading
        traces[internal] = (depth, heading, (time.process_time() - start) / steps * 1e6)
    reference = traces[0.01]
    sweep = {}
    for internal, (depth, heading, us) in traces.items():
        if internal == 0.01:
            continue
        turn = np.mod(heading - reference[1] + 180.0, 360.0) - 180.0
        sweep[f"{internal:g}"] = {"us_per_step": us,
                                  "max_depth_error_ft": float(np.max(np.abs(depth - reference[0]))),
                                  "max_heading_error_deg": float(np.max(np.abs(turn)))}
    return sweep


# -- campaign throughput -------------------------------------------------------------
def campaign_throughput(missions: int, mission_time: float, tmp: Path) -> dict:
    from seasquirt.campaign import load_campaign, run_campaign, start_client

    spec_path = tmp / "bench-campaign.toml"
    spec_path.write_text(textwrap.dedent(f"""\
        name = "bench"
        scenario = "autonomous"
        runs = {missions}
        seed = 9
        stop_time = {mission_time!r}
        [parameters]
        "plant.net_buoyancy" = {{ uniform = [0.0, 0.5] }}
        [coefficients]
        "*" = {{ uniform = [0.5, 1.5] }}
        """))
    spec = load_campaign(str(spec_path))
    result = {"missions": missions, "mission_time_s": mission_time}
    for workers in (1, 2):
        client, cluster = start_client(None, workers)
        try:
            # Warm each worker (imports, FMU extraction) so the timing is the runs.
            client.run(lambda: __import__("seasquirt.run"))
            report = run_campaign(spec, tmp / f"campaign-{workers}", client=client,
                                  progress=False, plot=False)
        finally:
            client.close()
            cluster.close()
        wall = report["wall_time_s"]
        result[f"workers_{workers}"] = {
            "wall_s": wall, "failed": report["failed"],
            "missions_per_hour": missions / wall * 3600.0,
            "s_per_mission": wall / missions}
    t1, t2 = result["workers_1"]["wall_s"], result["workers_2"]["wall_s"]
    result["parallel_efficiency_1_to_2"] = t1 / (2.0 * t2)
    result["speedup_1_to_2"] = t1 / t2
    result["extrapolated_1000_missions_2_workers_s"] = t2 / missions * 1000.0
    result["cpus"] = os.cpu_count()
    return result


# -- the report -------------------------------------------------------------------------
def per_step_us(measurement: dict) -> float:
    """CPU microseconds per step: the one-core cost, robust to other processes' load
    (libcosim's worker threads are counted too)."""
    return measurement["cpu_s"] / measurement["steps"] * 1e6


def wall_per_step_us(measurement: dict) -> float:
    return measurement["wall_s"] / measurement["steps"] * 1e6


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stop-time", type=float, default=120.0,
                        help="simulated seconds of each timed system run (default 120)")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (best kept)")
    parser.add_argument("--missions", type=int, default=20,
                        help="ten-minute missions of the campaign measurement (default 20)")
    parser.add_argument("--mission-time", type=float, default=600.0, help="[s] per mission")
    parser.add_argument("--skip-campaign", action="store_true")
    parser.add_argument("--skip-libcosim", action="store_true")
    args = parser.parse_args(argv)

    scenario = load_scenario("autonomous").with_experiment(stop_time=args.stop_time)
    jacobi = scenario.with_experiment(mode="jacobi")
    # The plant's own parameter: RK4 at 0.1 s / 0.2 s instead of 0.02 s (see the sweep).
    coarse = {step: apply_overrides(scenario, [f"plant.internal_step={step}"])
              for step in (0.1, 0.2)}
    tmp = Path(tempfile.mkdtemp(prefix="bench_system_"))
    try:
        floor = build_floor(tmp)
        floor_gs = floor_scenario(scenario, floor)
        systems = {
            "master_recorded": lambda: time_master(scenario, record=True),
            "master": lambda: time_master(scenario, record=False),
            "master_jacobi": lambda: time_master(jacobi, record=False),
            "floor_master": lambda: time_master(floor_gs, record=False),
            "floor_master_jacobi": lambda: time_master(floor_gs.with_experiment(mode="jacobi"),
                                                       record=False),
            "master_plant_rk4_0.1": lambda: time_master(coarse[0.1], record=False),
            "master_plant_rk4_0.2": lambda: time_master(coarse[0.2], record=False),
            "in_process": lambda: time_in_process(scenario),
            "in_process_plant_rk4_0.2": lambda: time_in_process(coarse[0.2]),
        }
        if not args.skip_libcosim:
            systems["libcosim"] = lambda: time_libcosim(scenario)
            systems["floor_libcosim"] = lambda: time_libcosim(floor_gs)
        rounds = {name: [] for name in systems}
        breakdowns = []
        for _ in range(args.rounds):
            for name, function in systems.items():
                rounds[name].append(function())
            breakdowns.append(component_breakdown(scenario))
        best = {name: min(runs, key=per_step_us) for name, runs in rounds.items()}
        us = {name: per_step_us(m) for name, m in best.items()}
        wall_us = {name: min(wall_per_step_us(m) for m in runs) for name, runs in rounds.items()}
        rtf = {name: T / (value * 1e-6) for name, value in us.items()}
        breakdown = {name: min(b[name] for b in breakdowns) for name in breakdowns[0]}
        profile = hot_spots(scenario)
        algorithms = algorithm_costs()
        sweep = plant_step_sweep()
        startup = time_master_startup(scenario)
        ratios = {
            "master_over_floor": us["master"] / us["floor_master"],
            "master_recorded_over_floor": us["master_recorded"] / us["floor_master"],
            "master_over_in_process": us["master"] / us["in_process"],
            "fmi_boundary_us_per_step": us["master"] - us["in_process"],
            "master_rtf_over_target": rtf["master"] / TARGET_RTF,
            "master_plant_rk4_0.2_over_floor": us["master_plant_rk4_0.2"] / us["floor_master"],
            "master_over_master_plant_rk4_0.2": us["master"] / us["master_plant_rk4_0.2"],
        }
        if "libcosim" in us:
            ratios["libcosim_over_master"] = us["libcosim"] / us["master"]
            ratios["libcosim_over_master_jacobi"] = us["libcosim"] / us["master_jacobi"]
            ratios["floor_libcosim_over_floor_master"] = us["floor_libcosim"] / us["floor_master"]
        campaign = None if args.skip_campaign else campaign_throughput(
            args.missions, args.mission_time, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    in_process_total = sum(breakdown.values())
    document = {
        "unit": "CPU microseconds per 0.2 s communication step, best of rounds (one-core "
                "cost; wall_us_per_step: best wall time, inflated when the machine is loaded)",
        "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "load_average_at_end": os.getloadavg(),
        "stop_time_s": args.stop_time, "rounds": args.rounds,
        "us_per_step": us, "wall_us_per_step": wall_us, "real_time_factor": rtf,
        "wall_real_time_factor": {name: T / (value * 1e-6) for name, value in wall_us.items()},
        "ratios": ratios,
        "targets": {
            "rtf_1000": {"target": TARGET_RTF, "measured": rtf["master"],
                         "met": rtf["master"] >= TARGET_RTF},
            "within_2_5x_floor": {"target": TARGET_FLOOR_RATIO,
                                  "measured": ratios["master_over_floor"],
                                  "met": ratios["master_over_floor"] <= TARGET_FLOOR_RATIO},
            "faster_than_libcosim": {"measured": ratios.get("libcosim_over_master"),
                                     "met": ratios.get("libcosim_over_master", 0) > 1.0},
            "in_process_budget_us": {"target": 200.0, "measured": in_process_total,
                                     "met": in_process_total <= 200.0},
        },
        "in_process_component_us_per_step": breakdown,
        "algorithm_us_per_call": algorithms,
        "plant_internal_step_sweep": sweep,
        "profile_hot_spots": profile,
        "master_startup_s": startup,  # load six FMUs, instantiate, set parameters, initialize
        "campaign": campaign,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_system.json").write_text(json.dumps(document, indent=2) + "\n")
    markdown = render_markdown(document)
    (RESULTS / "bench_system.md").write_text(markdown)
    print(markdown)
    return 0


def render_markdown(d: dict) -> str:
    us, rtf, r = d["us_per_step"], d["real_time_factor"], d["ratios"]
    lines = ["# bench_system: the autonomous mission (six FMUs)", "",
             f"Python {d['python']}, {d['cpus']} CPUs, {d['stop_time_s']:g} s simulated per run, "
             f"best of {d['rounds']} interleaved rounds; load average at the end "
             f"{d['load_average_at_end'][0]:.2f}.", "",
             "| system | CPU us per 0.2 s step | wall us per step | real-time factor (CPU) |",
             "|---|---:|---:|---:|"]
    labels = {"master_recorded": "our master, Gauss-Seidel, recording every output",
              "master": "our master, Gauss-Seidel", "master_jacobi": "our master, Jacobi",
              "floor_master": "FMI floor (pass-through FMUs), our master",
              "floor_master_jacobi": "FMI floor, our master, Jacobi",
              "libcosim": "libcosim, same FMUs", "floor_libcosim": "FMI floor, libcosim",
              "master_plant_rk4_0.1": "our master, plant internal_step = 0.1 s",
              "master_plant_rk4_0.2": "our master, plant internal_step = 0.2 s",
              "in_process": "slave classes in process, no FMI",
              "in_process_plant_rk4_0.2": "in process, plant internal_step = 0.2 s"}
    for name, label in labels.items():
        if name in us:
            lines.append(f"| {label} | {us[name]:.1f} | {d['wall_us_per_step'][name]:.1f} | "
                         f"{rtf[name]:.0f} |")
    lines += ["", "| ratio (same run) | value |", "|---|---:|"]
    for name, value in r.items():
        lines.append(f"| {name} | {value:.3g} |")
    lines += ["", "| target (issue 9) | measured | met |", "|---|---:|---|"]
    for name, target in d["targets"].items():
        measured = target["measured"]
        lines.append(f"| {name} | {'n/a' if measured is None else f'{measured:.3g}'} | "
                     f"{'yes' if target['met'] else 'NO'} |")
    lines += ["", "In process, per component (us per step of its do_step, best of rounds):", "",
              "| component | us per step |", "|---|---:|"]
    for name, value in d["in_process_component_us_per_step"].items():
        lines.append(f"| {name} | {value:.1f} |")
    lines.append(f"| total | {sum(d['in_process_component_us_per_step'].values()):.1f} |")
    lines += ["", "Bare algorithms (us per call):", "", "| algorithm | us |", "|---|---:|"]
    for name, value in d["algorithm_us_per_call"].items():
        lines.append(f"| {name} | {value:.3g} |")
    lines += ["", "Six-dof RK4 internal step (480 s of mission-like thrusts; error against 0.01 s):",
              "", "| internal step [s] | us per 0.2 s step | max depth error [ft] | "
              "max heading error [deg] |", "|---:|---:|---:|---:|"]
    for step, entry in d["plant_internal_step_sweep"].items():
        lines.append(f"| {step} | {entry['us_per_step']:.0f} | {entry['max_depth_error_ft']:.2e} | "
                     f"{entry['max_heading_error_deg']:.2e} |")
    lines += ["", "cProfile hot spots (own time; cProfile inflates call-heavy code):", ""]
    for area, entry in d["profile_hot_spots"].items():
        lines.append(f"- **{area}** ({entry['profiled_own_us_per_step']:.0f} us/step profiled): "
                     + "; ".join(f"{t['function']} {t['share_of_area_own_time'] * 100:.0f}% "
                                 f"({t['calls_per_step']:.0f} calls/step)"
                                 for t in entry["top"][:4])
                     + f"; C functions called from it {entry['c_functions_us_per_step']:.0f} "
                       "us/step, most: "
                     + "; ".join(f"{t['function']} {t['own_us_per_step']:.1f} us "
                                 f"({t['calls_per_step']:.0f}/step)"
                                 for t in entry["top_c_functions"][:3]))
    lines += ["", f"Master start-up (six FMUs loaded, instantiated, initialized): "
              f"{d['master_startup_s']:.2f} s."]
    c = d.get("campaign")
    if c:
        lines += ["", f"Campaign: {c['missions']} missions of {c['mission_time_s']:g} s on a "
                  "loopback LocalCluster:", "",
                  "| workers | wall [s] | s per mission | missions per hour |",
                  "|---:|---:|---:|---:|"]
        for workers in (1, 2):
            w = c[f"workers_{workers}"]
            lines.append(f"| {workers} | {w['wall_s']:.1f} | {w['s_per_mission']:.2f} | "
                         f"{w['missions_per_hour']:.0f} |")
        lines += ["", f"Parallel efficiency 1 -> 2 workers: {c['parallel_efficiency_1_to_2']:.2f} "
                  f"(speed-up {c['speedup_1_to_2']:.2f}); 1000 missions on 2 workers: "
                  f"{c['extrapolated_1000_missions_2_workers_s'] / 60:.1f} min extrapolated."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
