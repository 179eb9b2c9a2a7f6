"""One instruction-count measurement, run under valgrind's callgrind by system_callgrind.py.

    python -m benchmarks.callgrind_child JOB.json

The job names a system (``master``: the project's Master; ``fmpy``: the plain fmpy
master; ``plant``: the plant alone replaying recorded inputs), its scenario
(``autonomous`` with overrides, or the floor FMUs), ``warm`` steps flown before
counting and ``steps`` counted, and what is counted:

- ``all``: everything the process executes during the counted steps;
- ``calls``: only inside the FMI calls ``calls`` names (``[component, kind]``,
  kind ``doStep`` or ``get/set``), collection switched on and off around each
  call by a wrapper; a first dump counts the same wrapper around a Python no-op,
  its ``calibration`` (what the switching itself costs), to subtract.

valgrind runs it with instrumentation off until the counted steps start
(``--instr-atstart=no``): the imports and FMU loading run at valgrind's
uninstrumented speed. The counts are written as callgrind dumps labelled
``calibration`` and ``timed``.
"""

from __future__ import annotations

import ctypes
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.system_masters import KINDS  # noqa: E402

CALIBRATION_CALLS = 2000  # no-op calls behind the switching cost (a mean, exact to a few Ir)
SWITCHED = [0]  # calls made through a _Toggled wrapper since the counting began


class _Toggled:
    """An FMU's C function with callgrind's collection switched on around each call."""

    def __init__(self, function, toggle):
        self.function, self.toggle = function, toggle
        # fmpy's FMU2Slave._call reads these from the function it calls
        self.restype = getattr(function, "restype", None)
        self.argtypes = getattr(function, "argtypes", None)
        self.argnames = getattr(function, "argnames", None)

    def __call__(self, *args):
        self.toggle()
        result = self.function(*args)
        self.toggle()
        SWITCHED[0] += 1
        return result


def _noop(*args):
    return 0


def _scenario(job: dict):
    from benchmarks.system_floor import floor_scenario
    from seasquirt.scenario import apply_overrides, load_scenario

    scenario = apply_overrides(load_scenario(job["scenario"]), job.get("overrides", []))
    if job.get("floor"):
        scenario = floor_scenario(scenario, job["floor"])
    h = scenario.experiment.communication_step
    return scenario.with_experiment(stop_time=(job["warm"] + job["steps"]) * h)


def _toggle_calls(fmus: dict, calls: list, toggle) -> None:
    """Wrap the named calls, [component, "doStep"] or [component, "get/set"], before the
    first step (while valgrind does not instrument, the switching counts nothing)."""
    for component, kind in calls:
        functions = fmus[component]._functions
        for name, function_kind in KINDS.items():
            if (function_kind == "doStep") == (kind == "doStep"):
                functions[name] = _Toggled(functions[name], toggle)


def _start_counting(marks, job: dict) -> None:
    """Everything from here; or (``calls``) first the calibration dump, then the calls."""
    if job["collect"] != "calls":
        marks.benchmark_start()
        return
    noop = _Toggled(_noop, marks.benchmark_toggle)
    marks.benchmark_start_collecting_off()
    for _ in range(CALIBRATION_CALLS):
        noop(1, 2, 3, 4)
    marks.benchmark_dump_calibration()
    SWITCHED[0] = 0


def _system(job: dict, scenario):
    """(the FMUs by component, fly(first, last), close) of the job's system."""
    if job["system"] == "master":
        from seasquirt.master import Master

        master = Master(scenario)
        master.initialize()
        return ({name: instance.fmu for name, instance in master.instances.items()},
                master, master.close)
    if job["system"] == "fmpy":
        from benchmarks.system_masters import PlainFmpyMaster

        system = PlainFmpyMaster(scenario)
        system.initialize()
        return system.fmus, system, system.close
    from benchmarks.system_plant import PLANT, PlantAlone

    plant = PlantAlone(scenario)
    return {PLANT: plant.fmu}, plant, plant.close


def main(argv=None) -> int:
    job = json.loads(Path((argv or sys.argv[1:])[0]).read_text())
    marks = ctypes.CDLL(job["marks"])
    warm, steps = job["warm"], job["steps"]
    fmus, system, close = _system(job, _scenario(job))
    try:
        if job["collect"] == "calls":
            _toggle_calls(fmus, job["calls"], marks.benchmark_toggle)
        if job["system"] == "master":
            # the master's only step loop, stopped by its hook after the counted steps
            def hook(done, _time):
                if done == warm:
                    _start_counting(marks, job)
                return done < warm + steps

            system.run(on_step=hook)
        elif job["system"] == "fmpy":
            system.run(last=warm)
            _start_counting(marks, job)
            system.run(first=warm, last=warm + steps)
        else:
            inputs = json.loads(Path(job["inputs"]).read_text())
            system.run(inputs, 0, warm)
            _start_counting(marks, job)
            system.run(inputs, warm, warm + steps)
        marks.benchmark_stop()
        Path(job["switched_file"]).write_text(str(SWITCHED[0]))
    finally:
        close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
