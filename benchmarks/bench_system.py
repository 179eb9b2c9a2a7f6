"""The whole vehicle: the project's master and a plain fmpy master against the FMI floor.

Every figure is measured in this one run, systems interleaved round by round (best
round kept, CPU time), so the ratios compare like with like on a shared machine:

- ``master``: the autonomous mission (orchestrator/scenarios/autonomous.toml, six
  FMUs) through the project's Master, Gauss-Seidel, with and without recording every
  output; also in Jacobi mode (what libcosim does);
- ``fmpy_master``: the same FMUs under a plain fmpy FMU2Slave loop moving only the
  contract's variables (benchmarks/system_masters.py);
- ``floor_*``: the same six components, ports and connections on pass-through FMUs
  (benchmarks/system_floor.py): the cost of the FMI boundary and the master alone;
- ``*_python_core``: the same with the plant's ``compiled_core`` false, and the
  plant FMU alone on the mission's inputs, compiled against Python core
  (benchmarks/system_plant.py), when the plant FMU has the parameter;
- per part: every FMI call timed inside (doStep per component, all get/set), so the
  master's own Python is its CPU time minus the time inside the FMI calls;
- ``instructions``: the same systems counted by valgrind's callgrind, per step and
  per FMU (benchmarks/system_callgrind.py): the ratios of CPU work free of the load;
- ``libcosim``: the same FMUs (real and floor) in libcosim, if installed;
- ``in_process``: the slave classes called directly, per component (the controllers'
  and the mission's per-sample cost), cProfile's hot spots (system_inprocess.py); they
  fly the plant's Python core (its compiled library ships inside the FMU only), so the
  FMI boundary is the master with the Python core minus this;
- ``campaign``: learning missions on 1 and 2 workers, and where the second worker's
  share goes (system_campaign.py).

The speed targets (benchmarks/system_targets.py) are ratios of this one run. Writes
results/bench_system.json and results/bench_system.md (system_report.py renders
it). Measurements, not assertions. ``--help`` for the knobs.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.system_callgrind import instruction_counts  # noqa: E402
from benchmarks.system_campaign import campaign_efficiency  # noqa: E402
from benchmarks.system_floor import build_floor, floor_scenario  # noqa: E402
from benchmarks.system_inprocess import (algorithm_costs, component_breakdown,  # noqa: E402
                                         hot_spots, time_in_process)
from benchmarks.system_masters import (time_libcosim, time_master,  # noqa: E402
                                       time_master_startup, time_plain_fmpy)
from benchmarks.system_plant import (compiled_core_parameter, time_plant_cores,  # noqa: E402
                                     with_core)
from benchmarks.system_report import render_markdown  # noqa: E402
from benchmarks.system_targets import speed_targets  # noqa: E402
from seasquirt.scenario import apply_overrides, load_scenario  # noqa: E402

RESULTS = ROOT / "results"
T = 0.2  # [s] sample period


def per_step_us(measurement: dict) -> float:
    """CPU microseconds per step: the one-core cost, robust to other processes' load
    (libcosim's worker threads are counted too)."""
    return measurement["cpu_s"] / measurement["steps"] * 1e6


def wall_per_step_us(measurement: dict) -> float:
    return measurement["wall_s"] / measurement["steps"] * 1e6


def _same(first: dict, second: dict) -> bool:
    """Every value the first has equal in the second (NaN equal to NaN)."""
    return all(a == second[k] or (math.isnan(a) and math.isnan(second[k]))
               for k, a in first.items())


def parts(runs: list, order: list) -> dict:
    """Per part the us per step of the instrumented round with the smallest total: each
    component's doStep, all get/set, everything inside FMI and the master's own Python
    (that round's CPU time minus the time inside the calls and the wrappers' own cost)."""
    rows = []
    for run in runs:
        steps = run["steps"]
        calls = {key: seconds / steps * 1e6 for key, (seconds, _) in run["calls"].items()}
        wrappers = calls.pop("wrappers")
        row = {f"{name} doStep": calls.get(f"{name}.doStep", 0.0) for name in order}
        row["all get/set"] = sum(v for k, v in calls.items() if not k.endswith(".doStep"))
        row["inside FMI calls"] = sum(calls.values())
        row["master's own Python"] = per_step_us(run) - wrappers - row["inside FMI calls"]
        row["total"] = row["inside FMI calls"] + row["master's own Python"]
        row["timing wrappers (subtracted)"] = wrappers
        rows.append(row)
    return min(rows, key=lambda row: row["total"])


def main(argv=None) -> int:
    """Measure every system, then write and print the document.

    Parameters
    ----------
    argv : list of str, optional
        The command line (default ``sys.argv[1:]``); ``--help`` lists it.

    Returns
    -------
    int
        0.
    """
    args = _arguments(argv)
    load_at_start = os.getloadavg()
    measured = measure(args)
    document = build_document(args, load_at_start, measured)
    write_document(document)
    return 0


def _arguments(argv) -> argparse.Namespace:
    """The command line: run length, rounds, the campaign's size, what to skip."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stop-time", type=float, default=120.0,
                        help="simulated seconds of each timed system run (default 120)")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (best kept)")
    parser.add_argument("--missions", type=int, default=40,
                        help="learning missions of the campaign on 2 workers (default 40)")
    parser.add_argument("--callgrind-steps", type=int, default=30,
                        help="steps counted per callgrind measurement (default 30)")
    parser.add_argument("--skip-campaign", action="store_true")
    parser.add_argument("--skip-callgrind", action="store_true")
    parser.add_argument("--skip-libcosim", action="store_true")
    return parser.parse_args(argv)


# -- measuring -------------------------------------------------------------------
def measure(args: argparse.Namespace) -> dict:
    """Every figure of the document, measured in this order on the autonomous mission.

    Parameters
    ----------
    args : argparse.Namespace
        See ``--help``.

    Returns
    -------
    dict
        ``us`` (CPU us per step, best round), ``wall_us``, ``rtf``, ``part_us``,
        ``breakdown``, ``same_results``, ``compiled_core`` (whether the plant FMU
        has the parameter), ``plant_cores``, ``profile``, ``algorithms``,
        ``startup``, ``ratios``, ``instructions`` and ``campaign`` (None when skipped).
    """
    scenario = load_scenario("autonomous").with_experiment(stop_time=args.stop_time)
    tmp = Path(tempfile.mkdtemp(prefix="bench_system_"))
    try:
        floor_fmus = build_floor(tmp)
        floor = floor_scenario(scenario, floor_fmus)
        compiled = compiled_core_parameter(scenario)
        systems, instrumented = _systems(scenario, floor, compiled, args.skip_libcosim)
        measured = _interleaved_rounds(systems, instrumented, scenario, args.rounds)
        measured["compiled_core"] = compiled
        measured["plant_cores"] = time_plant_cores(scenario, scenario.experiment.steps) \
            if compiled else None
        measured["profile"] = hot_spots(scenario)
        measured["algorithms"] = algorithm_costs()
        measured["startup"] = time_master_startup(scenario)
        measured["ratios"] = _ratios(measured["us"])
        if compiled:
            measured["ratios"]["master_python_core_over_free_plant"] = free_plant_ceiling(
                measured["us"], measured["part_us"]["master"])
        measured["instructions"] = None if args.skip_callgrind else instruction_counts(
            scenario, {name: str(path) for name, path in floor_fmus.items()}, compiled, tmp,
            steps=args.callgrind_steps)
        # The campaign writes its missions' results under tmp, removed with the floor FMUs.
        measured["campaign"] = None if args.skip_campaign else campaign_efficiency(
            args.missions, tmp / "campaign")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return measured


def _systems(scenario, floor, compiled: bool, skip_libcosim: bool) -> tuple[dict, dict]:
    """The timed runs of one round: name -> a call returning one measurement.

    Parameters
    ----------
    scenario : Scenario
        The autonomous mission.
    floor : Scenario
        The same on pass-through FMUs.
    compiled : bool
        The plant FMU has ``compiled_core``: fly the Python core beside the default.
    skip_libcosim : bool
        Leave libcosim out (it is optional).

    Returns
    -------
    tuple of dict
        The plain runs, and the instrumented ones (every FMI call timed) kept apart
        because the timing wrappers slow them.
    """
    jacobi = scenario.with_experiment(mode="jacobi")
    # depth-only accuracy would allow RK4 at 0.05 s (fmus/plant/readme.md, "Integration")
    coarse = apply_overrides(scenario, ["plant.internal_step=0.05"])
    systems = {
        "master_recorded": lambda: time_master(scenario, record=True),
        "master": lambda: time_master(scenario),
        "master_jacobi": lambda: time_master(jacobi),
        "floor_master": lambda: time_master(floor),
        "floor_master_jacobi": lambda: time_master(floor.with_experiment(mode="jacobi")),
        "fmpy_master": lambda: time_plain_fmpy(scenario),
        "floor_fmpy_master": lambda: time_plain_fmpy(floor),
        "master_plant_step_0.05": lambda: time_master(coarse),
        "in_process": lambda: time_in_process(scenario),
    }
    if compiled:
        python_core = with_core(scenario, False)
        systems["master_python_core"] = lambda: time_master(python_core)
        systems["fmpy_master_python_core"] = lambda: time_plain_fmpy(python_core)
    if not skip_libcosim:
        systems["libcosim"] = lambda: time_libcosim(scenario)
        systems["floor_libcosim"] = lambda: time_libcosim(floor)
    instrumented = {
        "master": lambda: time_master(scenario, instrument=True),
        "fmpy_master": lambda: time_plain_fmpy(scenario, instrument=True),
        "floor_master": lambda: time_master(floor, instrument=True),
        "floor_fmpy_master": lambda: time_plain_fmpy(floor, instrument=True),
    }
    return systems, instrumented


def _interleaved_rounds(systems: dict, instrumented: dict, scenario, rounds: int) -> dict:
    """Run every system once per round, round after round, and keep the best.

    Interleaved, so a burst of load from other processes hits every system alike.

    Parameters
    ----------
    systems, instrumented : dict
        From :func:`_systems`.
    scenario : Scenario
        The mission of the in-process per-component breakdown.
    rounds : int
        How many rounds.

    Returns
    -------
    dict
        ``us``, ``wall_us`` and ``rtf`` per system, ``part_us`` per instrumented
        system, ``breakdown`` per component, and ``same_results``: whether the plain
        fmpy master ended with the project master's outputs.
    """
    runs = {name: [] for name in systems}
    instrumented_runs = {name: [] for name in instrumented}
    breakdowns = []
    for _ in range(rounds):
        for name, function in systems.items():
            runs[name].append(function())
        for name, function in instrumented.items():
            instrumented_runs[name].append(function())
        breakdowns.append(component_breakdown(scenario))
    best = {name: min(measurements, key=per_step_us) for name, measurements in runs.items()}
    us = {name: per_step_us(m) for name, m in best.items()}
    wall_us = {name: min(wall_per_step_us(m) for m in measurements)
               for name, measurements in runs.items()}
    part_us = {name: parts(measurements, scenario.order)
               for name, measurements in instrumented_runs.items()}
    for name, row in part_us.items():
        row["total, uninstrumented run"] = us[name]
    return {
        "us": us, "wall_us": wall_us,
        "rtf": {name: T / (value * 1e-6) for name, value in us.items()},
        "part_us": part_us,
        "breakdown": {name: min(b[name] for b in breakdowns) for name in breakdowns[0]},
        "same_results": _same(best["fmpy_master"]["final"], best["master"]["final"]),
    }


def free_plant_ceiling(us: dict, master_parts: dict) -> float:
    """The largest speed-up a compiled plant can give the mission: the Python core's
    CPU time over the compiled core's without the plant's doStep (a plant of no cost,
    everything else as measured)."""
    return us["master_python_core"] / (us["master"] - master_parts["plant doStep"])


def _ratios(us: dict) -> dict:
    """The CPU-time ratios between systems of the same run (the optional ones when run)."""
    # The slave classes in process fly the Python core (the compiled library ships inside
    # the plant FMU only), so the FMI boundary is measured on the master with that core.
    like_in_process = us.get("master_python_core", us["master"])
    ratios = {
        "master_over_floor": us["master"] / us["floor_master"],
        "fmpy_master_over_its_floor": us["fmpy_master"] / us["floor_fmpy_master"],
        "fmpy_master_over_master": us["fmpy_master"] / us["master"],
        "floor_fmpy_over_floor_master": us["floor_fmpy_master"] / us["floor_master"],
        "master_recorded_over_floor": us["master_recorded"] / us["floor_master"],
        "master_over_in_process": like_in_process / us["in_process"],
        "fmi_boundary_us_per_step": like_in_process - us["in_process"],
        "master_plant_step_0.05_over_master": us["master_plant_step_0.05"] / us["master"],
    }
    if "master_python_core" in us:
        ratios["master_python_core_over_compiled"] = us["master_python_core"] / us["master"]
        ratios["fmpy_master_python_core_over_its_floor"] = (us["fmpy_master_python_core"]
                                                            / us["floor_fmpy_master"])
    if "libcosim" in us:
        ratios["libcosim_over_master"] = us["libcosim"] / us["master"]
        ratios["libcosim_over_master_jacobi"] = us["libcosim"] / us["master_jacobi"]
        ratios["floor_libcosim_over_floor_master"] = us["floor_libcosim"] / us["floor_master"]
    return ratios


# -- the document ------------------------------------------------------------------
def build_document(args: argparse.Namespace, load_at_start: tuple, measured: dict) -> dict:
    """The JSON document of one benchmark run; nothing is measured here but the load.

    Parameters
    ----------
    args : argparse.Namespace
        The command line (``stop_time``, ``rounds``).
    load_at_start : tuple
        ``os.getloadavg()`` before the first run.
    measured : dict
        From :func:`measure`.

    Returns
    -------
    dict
        What results/bench_system.json holds and system_report.py renders.
    """
    return {
        "unit": "CPU microseconds per 0.2 s communication step, best of rounds (one-core "
                "cost; wall_us_per_step: best wall time, inflated when the machine is loaded)",
        "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "load_average_at_start": load_at_start,
        "load_average_at_end": os.getloadavg(),
        "stop_time_s": args.stop_time, "rounds": args.rounds,
        "compiled_core_parameter": measured["compiled_core"],
        "us_per_step": measured["us"], "wall_us_per_step": measured["wall_us"],
        "real_time_factor": measured["rtf"],
        "parts_us_per_step": measured["part_us"],
        "fmpy_master_same_final_outputs_as_master": measured["same_results"],
        "ratios": measured["ratios"],
        "plant_doStep_us": measured["plant_cores"],
        "instructions": measured["instructions"],
        "targets": speed_targets(measured),
        "in_process_component_us_per_step": measured["breakdown"],
        "algorithm_us_per_call": measured["algorithms"],
        "profile_hot_spots": measured["profile"],
        # load six FMUs, instantiate, set parameters, initialize
        "master_startup_s": measured["startup"],
        "campaign": measured["campaign"],
    }


def write_document(document: dict) -> None:
    """Write results/bench_system.json and .md, and print the markdown."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_system.json").write_text(json.dumps(document, indent=2) + "\n")
    markdown = render_markdown(document)
    (RESULTS / "bench_system.md").write_text(markdown)
    print(markdown)


if __name__ == "__main__":
    sys.exit(main())
