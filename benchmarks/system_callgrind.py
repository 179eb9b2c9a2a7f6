"""Instructions per step under valgrind's callgrind: CPU work that no other process's load changes.

Each measurement is one process (benchmarks/callgrind_child.py) under
``valgrind --tool=callgrind --instr-atstart=no --collect-atstart=no``: it loads
its system uninstrumented, flies ``warm`` steps, then counts the instructions
executed (``Ir``) over ``steps`` steps, either all of them or only inside named
FMI calls (collection switched around each call; the switching's own cost is
counted on a no-op and subtracted). A tiny C library, compiled here with the C
compiler against valgrind's ``callgrind.h``, carries the client requests that
start, switch and dump the counting. Two measurements run at a time (the counts
do not depend on it). ``PYTHONHASHSEED=0``: the same process, the same count.

Instruction counts are not times (instructions per cycle differ between the
interpreter and compiled numerical code), but their ratios are the same in every
run on any load, which the CPU-time ratios beside them are not.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARKS_C = r"""
#include <valgrind/callgrind.h>
void benchmark_start(void) {
    CALLGRIND_START_INSTRUMENTATION; CALLGRIND_ZERO_STATS; CALLGRIND_TOGGLE_COLLECT;
}
void benchmark_start_collecting_off(void) {
    CALLGRIND_START_INSTRUMENTATION; CALLGRIND_ZERO_STATS;
}
void benchmark_toggle(void) { CALLGRIND_TOGGLE_COLLECT; }
void benchmark_dump_calibration(void) { CALLGRIND_DUMP_STATS_AT("calibration"); }
void benchmark_stop(void) { CALLGRIND_DUMP_STATS_AT("timed"); CALLGRIND_STOP_INSTRUMENTATION; }
"""
PARALLEL = 2  # measurements at a time: the machine's cores
CALIBRATION_CALLS = 2000  # callgrind_child.py's


def marks_library(tmp: Path) -> tuple:
    """(path of the client-request library, "") or (None, why callgrind cannot be used)."""
    if shutil.which("valgrind") is None:
        return None, "valgrind is not installed"
    compiler = os.environ.get("CC", "cc")
    if shutil.which(compiler) is None:
        return None, f"no C compiler ({compiler}) for the client-request library"
    source, library = tmp / "benchmark_marks.c", tmp / "libbenchmark_marks.so"
    source.write_text(MARKS_C)
    done = subprocess.run([compiler, "-shared", "-fPIC", "-O2", "-o", str(library), str(source)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        return None, ("the client-request library does not compile (valgrind's callgrind.h "
                      f"missing?): {done.stderr.strip().splitlines()[-1:]}")
    return library, ""


def dump_counts(out: Path) -> dict:
    """{dump label: Ir} of one measurement's dump files (``<out>.1``, ``<out>.2``)."""
    counts = {}
    for dump in sorted(out.parent.glob(out.name + ".*")):
        label = total = None
        for line in dump.read_text().splitlines():
            if line.startswith("desc: Trigger: Client Request: "):
                label = line.rsplit(": ", 1)[1]
            elif line.startswith("summary: "):
                total = int(line.split()[1])
        if label is not None and total is not None:
            counts[label] = total
    return counts


def measure(jobs: dict, tmp: Path, library: Path) -> dict:
    """Run every job (name -> job dict of callgrind_child.py) and count.

    Returns
    -------
    dict
        name -> ``{"ir_per_step": ..., "steps": ...}`` (``calls`` jobs: inside the
        named calls, the switching subtracted), or ``{"error": ...}``.
    """
    folder = tmp / "callgrind"
    folder.mkdir(parents=True, exist_ok=True)
    environment = dict(os.environ, PYTHONHASHSEED="0", OPENBLAS_NUM_THREADS="1",
                       OMP_NUM_THREADS="1")
    pending, running, results = list(enumerate(jobs.items())), [], {}
    while pending or running:
        while pending and len(running) < PARALLEL:
            number, (name, job) = pending.pop(0)
            job_file, out = folder / f"job-{number}.json", folder / f"job-{number}.out"
            job = dict(job, marks=str(library), switched_file=str(out) + ".switched")
            job_file.write_text(json.dumps(job))
            command = ["valgrind", "--tool=callgrind", "--instr-atstart=no",
                       "--collect-atstart=no", f"--callgrind-out-file={out}",
                       sys.executable, "-m", "benchmarks.callgrind_child", str(job_file)]
            process = subprocess.Popen(command, cwd=ROOT, env=environment,
                                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                       text=True)
            running.append((name, job, out, process))
        name, job, out, process = running.pop(0)
        _, errors = process.communicate()
        counts = dump_counts(out)
        if process.returncode != 0 or "timed" not in counts:
            results[name] = {"error": (errors or "").strip().splitlines()[-3:]}
            continue
        timed = counts["timed"]
        if job["collect"] == "calls":
            switched = int(Path(job["switched_file"]).read_text())
            timed -= counts.get("calibration", 0) / CALIBRATION_CALLS * switched
        results[name] = {"ir_per_step": timed / job["steps"], "steps": job["steps"]}
    return results


def instruction_counts(scenario, floor: dict, compiled: bool, tmp: Path, *, steps: int = 30,
                       warm: int = 100) -> dict:
    """The instruction counts behind the speed ratios and the per-FMU table.

    Parameters
    ----------
    scenario : Scenario
        The built-in ``autonomous`` mission (its name is what the children load).
    floor : dict
        model name -> path of the floor FMUs (system_floor.build_floor).
    compiled : bool
        The plant FMU has ``compiled_core``: count the Python core too.
    tmp : Path
        Scratch folder (the library, the jobs, the dumps).
    steps, warm : int
        Steps counted, after ``warm`` steps not counted (20 s of the mission: past its
        first transients; the count per step varies by about 3 % along the mission).

    Returns
    -------
    dict
        ``ir_per_step`` per measurement, ``ratios``, ``per_fmu`` (per master: each
        component's doStep, all get/set, the master's own Python, with shares of the
        total), or ``unavailable`` saying why callgrind could not be used.
    """
    from benchmarks.system_plant import plant_inputs

    library, why = marks_library(tmp)
    if library is None:
        return {"unavailable": why}
    base = {"scenario": scenario.name, "warm": warm, "steps": steps, "overrides": []}
    every = list(scenario.order)
    jobs = {"master": dict(base, system="master", collect="all"),
            "fmpy_master": dict(base, system="fmpy", collect="all"),
            "floor_master": dict(base, system="master", collect="all", floor=floor),
            "floor_fmpy_master": dict(base, system="fmpy", collect="all", floor=floor),
            "master all get/set": dict(base, system="master", collect="calls",
                                       calls=[[name, "get/set"] for name in every]),
            "fmpy_master all get/set": dict(base, system="fmpy", collect="calls",
                                            calls=[[name, "get/set"] for name in every])}
    for name in every:
        jobs[f"{name} doStep"] = dict(base, system="master", collect="calls",
                                      calls=[[name, "doStep"]])
    if compiled:
        python_core = ["plant.compiled_core=false"]
        inputs = tmp / "plant_inputs.json"
        inputs.write_text(json.dumps(plant_inputs(scenario, warm + steps)))
        plant = dict(base, system="plant", collect="calls", calls=[["plant", "doStep"]],
                     inputs=str(inputs))
        jobs.update({"master_python_core": dict(base, system="master", collect="all",
                                                overrides=python_core),
                     "fmpy_master_python_core": dict(base, system="fmpy", collect="all",
                                                     overrides=python_core),
                     "plant doStep, compiled core": plant,
                     "plant doStep, Python core": dict(plant, overrides=python_core)})
    counted = measure(jobs, tmp, library)
    failed = {name: entry["error"] for name, entry in counted.items() if "error" in entry}
    if failed:
        return {"failed": failed}
    ir = {name: entry["ir_per_step"] for name, entry in counted.items()}
    return {"steps": steps, "warm_steps": warm, "ir_per_step": ir,
            "ratios": _ratios(ir, compiled), "per_fmu": _per_fmu(ir, every)}


def _ratios(ir: dict, compiled: bool) -> dict:
    ratios = {"fmpy_master_over_its_floor": ir["fmpy_master"] / ir["floor_fmpy_master"],
              "master_over_floor": ir["master"] / ir["floor_master"],
              "fmpy_master_over_master": ir["fmpy_master"] / ir["master"]}
    if compiled:
        ratios["plant_doStep_compiled_over_python"] = (ir["plant doStep, compiled core"]
                                                       / ir["plant doStep, Python core"])
        ratios["master_python_core_over_compiled"] = ir["master_python_core"] / ir["master"]
        ratios["fmpy_master_python_core_over_its_floor"] = (ir["fmpy_master_python_core"]
                                                            / ir["floor_fmpy_master"])
    return ratios


def _per_fmu(ir: dict, order: list) -> dict:
    """Per master, Ir per step and share of the total: each FMU's doStep (the same calls
    under both masters, counted under the project's), all get/set, the master's own
    Python (the rest); and the largest part, the next lever."""
    table = {}
    for master in ("master", "fmpy_master"):
        rows = {f"{name} doStep": ir[f"{name} doStep"] for name in order}
        rows["all get/set"] = ir[f"{master} all get/set"]
        rows["master's own Python (the rest)"] = ir[master] - sum(rows.values())
        total = ir[master]
        table[master] = {"ir_per_step": rows, "total": total,
                         "share": {part: value / total for part, value in rows.items()},
                         "next_lever": max(rows, key=rows.get)}
    return table
