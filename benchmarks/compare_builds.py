"""Two builds of the FMUs on the autonomous mission: per-FMU doStep cost, old against new.

A speed-up of an FMU is measured against the build before it, in the same run: both
builds fly the mission under the plain fmpy master (benchmarks/system_masters.py),
every FMI call timed inside, in alternating blocks of steps, so a change of the
machine's load hits both alike (best round kept). After each block the outputs of
the two builds are compared: a speed-up must leave every connected output equal to
the last bit. ``--callgrind`` also counts each FMU's doStep in instructions per step
under valgrind (benchmarks/system_callgrind.py), the measure no load changes.

Usage::

    python -m benchmarks.compare_builds --base OLD_FMU_DIR --new NEW_FMU_DIR [--callgrind]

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
from benchmarks.system_masters import PlainFmpyMaster, instrument_calls  # noqa: E402
from seasquirt.scenario import load_scenario  # noqa: E402

SCENARIO = "autonomous"
BLOCK = 50  # steps each build flies before the other takes over


def _round(scenario, fmu_dirs: dict, steps: int) -> dict:
    """One round: per build, CPU s of all the steps and per (component, kind) the CPU s inside."""
    masters = {name: PlainFmpyMaster(scenario, fmu_dir=folder) for name, folder in fmu_dirs.items()}
    try:
        accounts, cpu = {}, dict.fromkeys(masters, 0.0)
        for name, master in masters.items():
            master.initialize()
            accounts[name] = instrument_calls(master.fmus)
        for first in range(0, steps, BLOCK):
            last = min(first + BLOCK, steps)
            for name, master in masters.items():
                start = time.process_time()
                master.run(first=first, last=last)
                cpu[name] += time.process_time() - start
            finals = [master.final() for master in masters.values()]
            if any(final != finals[0] for final in finals):
                differing = sorted(key for key in finals[0] if finals[0][key] != finals[1][key])
                raise SystemExit(f"the builds' outputs differ after step {last}: {differing}")
        return {name: {"cpu_s": cpu[name], "calls": accounts[name].totals()} for name in masters}
    finally:
        for master in masters.values():
            master.close()


def cpu_per_step(fmu_dirs: dict, steps: int, rounds: int) -> dict:
    """Per build: CPU us per step (best round, wrappers' cost removed) and per doStep."""
    scenario = load_scenario(SCENARIO)
    best = {}
    for _ in range(rounds):
        for name, measured in _round(scenario, fmu_dirs, steps).items():
            calls = measured["calls"]
            row = {key.split(".")[0]: seconds / steps * 1e6 for key, (seconds, _) in calls.items()
                   if key.endswith(".doStep")}
            row["total"] = (measured["cpu_s"] - calls["wrappers"][0]) / steps * 1e6
            previous = best.setdefault(name, row)
            for key, value in row.items():
                previous[key] = min(previous[key], value)
    return best


def instructions_per_step(fmu_dirs: dict, steps: int = 30, warm: int = 100) -> dict:
    """Per build: Ir per step of the whole plain fmpy master and of each FMU's doStep."""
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
        saved = os.environ.get("SEASQUIRT_FMU_DIR")
        try:
            for name, folder in fmu_dirs.items():
                os.environ["SEASQUIRT_FMU_DIR"] = str(folder)
                measured = measure(jobs, Path(scratch) / name, library)
                counts[name] = {job: entry.get("ir_per_step", entry.get("error"))
                                for job, entry in measured.items()}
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
            lines.append(f"| {key} | {old:.{digits}f} | {now:.{digits}f} | "
                         f"{now - old:+.{digits}f} | {now / old:.3f} |")
        else:
            lines.append(f"| {key} | {old} | {now} | | |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", type=Path, required=True, help="folder of the old build")
    parser.add_argument("--new", type=Path, required=True, help="folder of the new build")
    parser.add_argument("--steps", type=int, default=600, help="steps per round (0.2 s each)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (best kept)")
    parser.add_argument("--callgrind", action="store_true", help="count instructions too")
    args = parser.parse_args(argv)
    folders = {"base": args.base, "new": args.new}
    print(_table("CPU per 0.2 s step (us, best round)",
                 cpu_per_step(folders, args.steps, args.rounds), "us", 1))
    if args.callgrind:
        print()
        print(_table("Instructions per 0.2 s step (callgrind Ir)",
                     instructions_per_step(folders), "Ir", 0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
