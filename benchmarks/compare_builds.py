"""Two builds of the FMUs on the autonomous mission: per-FMU doStep cost, old against new.

A speed-up of an FMU is measured against the build before it, in the same run: both
builds fly the mission under the plain fmpy master (benchmarks/system_masters.py),
every FMI call timed inside, in alternating blocks of steps, so a change of the
machine's load hits both alike (best round kept). After each block the outputs of
the two builds are compared: a speed-up must leave every connected output equal to
the last bit. ``--callgrind`` also counts each FMU's doStep in instructions per step
under valgrind (benchmarks/system_callgrind.py), the measure no load changes.
``--floor`` flies the do-nothing FMUs of the same topology (benchmarks/system_floor.py)
in the same blocks, so each build's ratio over the FMI floor, the speed target of
bench_system, comes from one run too (in instructions with ``--callgrind``).

Usage::

    python -m benchmarks.compare_builds --base OLD_FMU_DIR --new NEW_FMU_DIR [--floor]
        [--callgrind]

Prints a markdown table; measurements only.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.system_callgrind import marks_library, measure  # noqa: E402
from benchmarks.system_floor import build_floor, floor_scenario  # noqa: E402
from benchmarks.system_masters import PlainFmpyMaster, instrument_calls  # noqa: E402
from seasquirt.scenario import load_scenario  # noqa: E402

SCENARIO = "autonomous"
BLOCK = 50  # steps each build flies before the other takes over


def _round(systems: dict, steps: int) -> dict:
    """One round: per system, CPU s of all the steps and per (component, kind) the CPU s inside.

    ``systems``: name -> (scenario, FMU folder); the outputs of ``base`` and ``new`` must agree.
    """
    masters = {name: PlainFmpyMaster(scenario, fmu_dir=folder)
               for name, (scenario, folder) in systems.items()}
    try:
        accounts, cpu = {}, dict.fromkeys(masters, 0.0)
        for name, master in masters.items():
            master.initialize()
            accounts[name] = instrument_calls(master.fmus)
        order = list(masters.items())
        for first in range(0, steps, BLOCK):
            last = min(first + BLOCK, steps)
            order.reverse()  # who flies first alternates: no build gains by its place
            for name, master in order:
                start = time.process_time()
                master.run(first=first, last=last)
                cpu[name] += time.process_time() - start
            base, new = masters["base"].final(), masters["new"].final()
            if base != new:
                differing = sorted(key for key in base if base[key] != new[key])
                raise SystemExit(f"the builds' outputs differ after step {last}: {differing}")
        return {name: {"cpu_s": cpu[name], "calls": accounts[name].totals()} for name in masters}
    finally:
        for master in masters.values():
            master.close()


def cpu_per_step(systems: dict, steps: int, rounds: int) -> dict:
    """Per system: CPU us per step (best round, wrappers' cost removed) and per doStep."""
    best = {}
    for _ in range(rounds):
        for name, measured in _round(systems, steps).items():
            calls = measured["calls"]
            row = {key.split(".")[0]: seconds / steps * 1e6 for key, (seconds, _) in calls.items()
                   if key.endswith(".doStep")}
            row["total"] = (measured["cpu_s"] - calls["wrappers"][0]) / steps * 1e6
            previous = best.setdefault(name, row)
            for key, value in row.items():
                previous[key] = min(previous[key], value)
    if "floor" in best:
        floor = best.pop("floor")["total"]
        for row in best.values():
            row["total over the floor"] = row["total"] / floor
    return best


def instructions_per_step(fmu_dirs: dict, floor=None, steps: int = 30, warm: int = 100) -> dict:
    """Per build: Ir per step of the whole plain fmpy master and of each FMU's doStep (and,
    given the floor FMUs, {model name: path}, the whole over the floor's)."""
    scenario = load_scenario(SCENARIO)
    base = {"scenario": SCENARIO, "warm": warm, "steps": steps, "overrides": []}
    jobs = {"total": dict(base, system="fmpy", collect="all")}
    for component in scenario.order:
        jobs[component] = dict(base, system="master", collect="calls",
                               calls=[[component, "doStep"]])
    counts = {}
    with tempfile.TemporaryDirectory() as scratch:
        library, why = marks_library(Path(scratch))
        if library is None:
            raise SystemExit(why)
        floor_total = None
        if floor is not None:
            floor = {model: str(path) for model, path in floor.items()}  # for the job's JSON
            measured = measure({"floor": dict(base, system="fmpy", collect="all", floor=floor)},
                               Path(scratch) / "floor", library)
            floor_total = measured["floor"].get("ir_per_step")
        saved = os.environ.get("SEASQUIRT_FMU_DIR")
        try:
            for name, folder in fmu_dirs.items():
                os.environ["SEASQUIRT_FMU_DIR"] = str(folder)
                measured = measure(jobs, Path(scratch) / name, library)
                counts[name] = {job: entry.get("ir_per_step", entry.get("error"))
                                for job, entry in measured.items()}
                if floor_total and isinstance(counts[name]["total"], float):
                    counts[name]["total over the floor"] = counts[name]["total"] / floor_total
        finally:
            if saved is None:
                os.environ.pop("SEASQUIRT_FMU_DIR", None)
            else:
                os.environ["SEASQUIRT_FMU_DIR"] = saved
    return counts


def _table(title: str, measured: dict, unit: str, digits: int) -> str:
    base, new = measured["base"], measured["new"]
    lines = [f"### {title}", "", f"| part | base {unit} | new {unit} | new - base | new / base |",
             "|---|---:|---:|---:|---:|"]
    for key in base:
        old, now = base[key], new[key]
        if isinstance(old, (int, float)) and isinstance(now, (int, float)):
            places = 3 if "over" in key else digits  # a ratio, not an amount
            lines.append(f"| {key} | {old:.{places}f} | {now:.{places}f} | "
                         f"{now - old:+.{places}f} | {now / old:.3f} |")
        else:
            lines.append(f"| {key} | {old} | {now} | | |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", type=Path, required=True, help="folder of the old build")
    parser.add_argument("--new", type=Path, required=True, help="folder of the new build")
    parser.add_argument("--steps", type=int, default=600, help="steps per round (0.2 s each)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (best kept)")
    parser.add_argument("--floor", action="store_true", help="fly the FMI floor too")
    parser.add_argument("--callgrind", action="store_true", help="count instructions too")
    args = parser.parse_args(argv)
    folders = {"base": args.base, "new": args.new}
    scenario = load_scenario(SCENARIO)
    systems = {name: (scenario, folder) for name, folder in folders.items()}
    with tempfile.TemporaryDirectory() as scratch:
        floor = build_floor(Path(scratch)) if args.floor else None
        if floor is not None:
            systems["floor"] = (floor_scenario(scenario, floor), None)
        print(_table("CPU per 0.2 s step (us, best round)",
                     cpu_per_step(systems, args.steps, args.rounds), "us", 1))
        if args.callgrind:
            print()
            print(_table("Instructions per 0.2 s step (callgrind Ir)",
                         instructions_per_step(folders, floor), "Ir", 0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
