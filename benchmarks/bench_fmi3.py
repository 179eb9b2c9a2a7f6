"""Cost per communication step of each FMU as FMI 2.0 and as its FMI 3.0 twin, in one run.

The same fmpy master drives both generations of each FMU (plant, estimator,
pole-placement controller, mission): per step it sets every Real / Float64
input in one call, calls doStep and gets every Real / Float64 output in one
call, on buffers allocated once (the seasquirt master's pattern), through
fmpy's ctypes functions (``fmi2SetReal`` ... / ``fmi3SetFloat64`` ...). The
generations alternate in blocks of steps, so drift of the shared machine
falls on both alike; the figure is the best block's mean [us per step] and the
median block's. Measured, never asserted.

Writes results/bench_fmi3.json and prints a table.
Usage: ``python benchmarks/bench_fmi3.py [--quick]`` (FMUs built into the
default folder and its FMI 3.0 twin folder when out of date).
"""

import json
import statistics
import sys
import time
from ctypes import c_bool, c_double, c_uint32
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402

from seasquirt.build import build_all, default_fmu_dir  # noqa: E402
from seasquirt.fmi3_build import fmi3_dir  # noqa: E402

T = 0.2  # [s]
MODELS = ("SeaSquirtPlant", "SeaSquirtEstimator", "PolePlacementController", "MissionSchedule")
RESULTS = ROOT / "results" / "bench_fmi3.json"


class Stepper:
    """One initialized instance and its per-step calls on preallocated buffers."""

    def __init__(self, path: Path, generation: int):
        description = read_model_description(str(path))
        real = "Real" if generation == 2 else "Float64"
        inputs = [v.valueReference for v in description.modelVariables
                  if v.causality == "input" and v.type == real]
        outputs = [v.valueReference for v in description.modelVariables
                   if v.causality == "output" and v.type == real]
        kind = FMU2Slave if generation == 2 else FMU3Slave
        self.fmu = kind(guid=description.guid, unzipDirectory=extract(str(path)),
                        modelIdentifier=description.coSimulation.modelIdentifier,
                        instanceName=f"bench{generation}")
        self.fmu.instantiate()
        if generation == 2:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        self.generation = generation
        self.inputs = ((c_uint32 * len(inputs))(*inputs), len(inputs),
                       (c_double * max(1, len(inputs)))(*([0.0] * len(inputs))))
        self.outputs = ((c_uint32 * len(outputs))(*outputs), len(outputs),
                        (c_double * len(outputs))())
        self.n = 0

    def run(self, steps: int) -> float:
        """Mean wall time of ``steps`` steps [us]."""
        component, f = self.fmu.component, self.fmu._functions
        (vi, ni, bi), (vo, no, bo) = self.inputs, self.outputs
        flag = c_bool()
        last = c_double()
        start = time.perf_counter()
        if self.generation == 2:
            set_in, do_step, get_out = f["fmi2SetReal"], f["fmi2DoStep"], f["fmi2GetReal"]
            for n in range(self.n, self.n + steps):
                if ni:
                    set_in(component, vi, ni, bi)
                do_step(component, n * T, T, 1)
                get_out(component, vo, no, bo)
        else:
            set_in, do_step, get_out = f["fmi3SetFloat64"], f["fmi3DoStep"], f["fmi3GetFloat64"]
            for n in range(self.n, self.n + steps):
                if ni:
                    set_in(component, vi, ni, bi, ni)
                do_step(component, n * T, T, True, flag, flag, flag, last)
                get_out(component, vo, no, bo, no)
        self.n += steps
        return (time.perf_counter() - start) / steps * 1e6


def measure(fmi2: Path, fmi3: Path, *, blocks: int, steps: int) -> dict:
    steppers = {2: Stepper(fmi2, 2), 3: Stepper(fmi3, 3)}
    times = {2: [], 3: []}
    for block in range(blocks):
        for generation in ((2, 3) if block % 2 == 0 else (3, 2)):
            times[generation].append(steppers[generation].run(steps))
    for stepper in steppers.values():
        stepper.fmu.terminate()
        stepper.fmu.freeInstance()
    return {f"fmi{g}": {"best_us": round(min(t), 2), "median_us": round(statistics.median(t), 2)}
            for g, t in times.items()}


def main(argv=None) -> int:
    quick = "--quick" in (argv if argv is not None else sys.argv[1:])
    folder = default_fmu_dir()
    build_all(folder, only=list(MODELS), fmi3=True)
    blocks, steps = (4, 100) if quick else (14, 400)
    rows = {}
    print(f"{'FMU':26s} {'FMI 2.0 best/median':>20s} {'FMI 3.0 best/median':>20s}  [us/step]")
    for model in MODELS:
        rows[model] = measure(folder / f"{model}.fmu", fmi3_dir(folder) / f"{model}.fmu",
                              blocks=blocks, steps=steps)
        two, three = rows[model]["fmi2"], rows[model]["fmi3"]
        print(f"{model:26s} {two['best_us']:9.1f} /{two['median_us']:8.1f} "
              f"{three['best_us']:10.1f} /{three['median_us']:8.1f}")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"blocks": blocks, "steps_per_block": steps,
                                   "step_size_s": T, "models": rows}, indent=2) + "\n")
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
