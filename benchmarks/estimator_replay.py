"""The two estimators of the autonomous mission alone, replayed on the inputs they received.

The mission flies once in process (benchmarks/system_inprocess.py) and every input
each estimator slave received is recorded; fresh slaves then replay those inputs, so
only the estimators' ``do_step`` is measured (no FMI, no plant, no controller):

- CPU microseconds per step of each estimator, best of interleaved rounds;
- with ``--callgrind``, the instructions per step of both (valgrind's callgrind,
  counting only the replay), the same on any load: the measure to compare two
  versions of the estimator by (``PYTHONHASHSEED=0``: the same code, the same count).

Not part of ``make bench`` (its name has no bench_ prefix); measurements, not
assertions. Usage: ``python -m benchmarks.estimator_replay [--stop-time S] [--rounds N]
[--callgrind]``.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.system_callgrind import dump_counts, marks_library  # noqa: E402
from benchmarks.system_inprocess import InProcessSystem  # noqa: E402
from seasquirt.scenario import load_scenario  # noqa: E402

ESTIMATORS = ("estimator_depth", "estimator_heading")


def recorded_inputs(stop_time: float) -> tuple:
    """(scenario, {estimator: [[(input, value), ...] per step]}) of the mission in process."""
    scenario = load_scenario("autonomous").with_experiment(stop_time=stop_time)
    system = InProcessSystem(scenario)
    h = scenario.experiment.communication_step
    inputs = {name: [] for name in ESTIMATORS}
    plan = [(name, system.slaves[name], system.wiring[name]) for name in scenario.order]
    for n in range(scenario.experiment.steps):
        for name, slave, wiring in plan:
            for source, output, input_ in wiring:
                setattr(slave, input_, getattr(source, output))
            if name in inputs:
                inputs[name].append([(input_, getattr(slave, input_))
                                     for _, _, input_ in wiring])
            slave.do_step(n * h, h)
    return scenario, inputs


def replay(slaves: dict, inputs: dict, h: float, clock=time.thread_time) -> dict:
    """CPU us per step of each estimator slave over its recorded inputs."""
    cost = {}
    for name in ESTIMATORS:
        slave, rows = slaves[name], inputs[name]
        start = clock()
        for n, row in enumerate(rows):
            for input_, value in row:
                setattr(slave, input_, value)
            slave.do_step(n * h, h)
        cost[name] = (clock() - start) / len(rows) * 1e6
    return cost


def fresh_slaves(scenario) -> dict:
    """New estimator slaves of ``scenario``, initialized as the mission's were."""
    system = InProcessSystem(scenario)
    return {name: system.slaves[name] for name in ESTIMATORS}


def cpu_us(stop_time: float, rounds: int) -> dict:
    """CPU us per step of each estimator, best of ``rounds`` replays on fresh slaves."""
    scenario, inputs = recorded_inputs(stop_time)
    h = scenario.experiment.communication_step
    best = dict.fromkeys(ESTIMATORS, float("inf"))
    for _ in range(rounds):
        for name, value in replay(fresh_slaves(scenario), inputs, h).items():
            best[name] = min(best[name], value)
    return best


def _count_child(library: str, stop_time: float) -> None:
    """Under callgrind: record, then count the instructions of one replay only."""
    scenario, inputs = recorded_inputs(stop_time)
    slaves = fresh_slaves(scenario)
    marks = ctypes.CDLL(library)
    marks.benchmark_start()
    replay(slaves, inputs, scenario.experiment.communication_step)
    marks.benchmark_stop()


def instructions_per_step(stop_time: float) -> float | str:
    """kIr per step of both estimators' replay, or why it could not be counted."""
    with tempfile.TemporaryDirectory() as folder:
        library, why = marks_library(Path(folder))
        if library is None:
            return why
        out = Path(folder) / "replay.out"
        command = ["valgrind", "--tool=callgrind", "--instr-atstart=no", "--collect-atstart=no",
                   f"--callgrind-out-file={out}", sys.executable, "-m",
                   "benchmarks.estimator_replay", "--count-child", str(library),
                   "--stop-time", repr(stop_time)]
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True,
                              env=dict(os.environ, PYTHONHASHSEED="0"))
        counts = dump_counts(out)
        if done.returncode != 0 or "timed" not in counts:
            return f"callgrind failed: {done.stderr.strip().splitlines()[-3:]}"
        steps = int(round(stop_time / load_scenario("autonomous").experiment.step_size))
        return counts["timed"] / steps / 1e3


def main(argv=None) -> int:
    """Measure and print the JSON; ``--help`` for the knobs."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stop-time", type=float, default=120.0,
                        help="simulated seconds recorded and replayed (default 120)")
    parser.add_argument("--rounds", type=int, default=7, help="replays (best kept)")
    parser.add_argument("--callgrind", action="store_true",
                        help="also count the instructions (valgrind)")
    parser.add_argument("--count-child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.count_child:
        _count_child(args.count_child, args.stop_time)
        return 0
    result = {"stop_time_s": args.stop_time,
              "cpu_us_per_step": cpu_us(args.stop_time, args.rounds)}
    if args.callgrind:
        result["kir_per_step_both"] = instructions_per_step(args.stop_time)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
