"""Cost of one 0.2 s plant step: six-dof against reduced, in-process and through fmpy.

Prints a JSON document (microseconds per 0.2 s step, best of several repeats):
- ``vehicle``: the bare algorithm objects (SixDofVehicle.advance / ReducedVehicle.sample_step);
- ``slave``: SeaSquirtPlant.do_step in-process (thrusters, sensors, output copies);
- ``fmu``: one setReal of the 3 inputs, doStep, one getReal of the 19 outputs through
  fmpy's FMU2Slave (only when build/fmus/SeaSquirtPlant.fmu exists or can be built).
Measurements, not assertions: run ``python benchmarks/bench_plant.py [--steps N]``;
also writes benchmarks/results/bench_plant.json.
"""

import argparse
import json
import math
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from seasquirt_fmus.common.ports import PLANT_INPUTS, PLANT_OUTPUTS  # noqa: E402
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL  # noqa: E402
from seasquirt_fmus.plant.reduced_vehicle import ReducedVehicle  # noqa: E402
from seasquirt_fmus.plant.sixdof import SixDofVehicle  # noqa: E402
from seasquirt_fmus.plant.slave import SeaSquirtPlant  # noqa: E402

T = 0.2  # [s]


def commands(n):
    return (2.0 * math.sin(0.15 * n), 1.5 + math.sin(0.05 * n), 1.5 - math.sin(0.05 * n))


def best_of(function, steps, repeats):
    """Best (least disturbed) mean time per call [us] over ``repeats`` runs."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function(steps)
        best = min(best, (time.perf_counter() - start) / steps * 1e6)
    return best


def bench_vehicles(steps, repeats):
    sixdof = SixDofVehicle(initial_depth=10.0)
    reduced = ReducedVehicle(DEPTH_IDENTIFIED, HEADING_NOMINAL, T, 10.0)

    def run_sixdof(count):
        for n in range(count):
            sixdof.advance(n * T, T, *commands(n))

    def run_reduced(count):
        for n in range(count):
            reduced.sample_step(n * T, *commands(n))

    return {"sixdof": best_of(run_sixdof, steps, repeats),
            "reduced": best_of(run_reduced, steps, repeats),
            "sixdof_internal_step_s": sixdof.internal_step}


def bench_slaves(steps, repeats):
    result = {}
    for model in ("sixdof", "reduced"):
        plant = SeaSquirtPlant(instance_name=model)
        plant.setup_experiment(0.0)
        plant.model = model
        plant.depth_noise_std = 0.1
        plant.exit_initialization_mode()
        counter = [0]

        def run(count, plant=plant, counter=counter):
            for _ in range(count):
                n = counter[0]
                plant.thrust_vertical, plant.thrust_port, plant.thrust_starboard = commands(n)
                plant.do_step(n * T, T)
                counter[0] += 1

        result[model] = best_of(run, steps, repeats)
    return result


def bench_fmus(steps, repeats):
    path = ROOT / "build" / "fmus" / "SeaSquirtPlant.fmu"
    if not path.exists():
        try:
            sys.path.insert(0, str(ROOT))
            import build_fmus
            path = build_fmus.build_all(only=["SeaSquirtPlant"])["SeaSquirtPlant"]
        except Exception as error:  # noqa: BLE001 - the benchmark reports, never fails
            return {"skipped": f"no FMU: {error!r}"}
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    description = read_model_description(str(path))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    inputs = [refs[p.name] for p in PLANT_INPUTS]
    outputs = [refs[p.name] for p in PLANT_OUTPUTS]
    result = {}
    with tempfile.TemporaryDirectory() as scratch:
        for model in ("sixdof", "reduced"):
            unzipped = extract(str(path), unzipdir=str(Path(scratch) / model))
            fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                            modelIdentifier=description.coSimulation.modelIdentifier,
                            instanceName=model)
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.setString([refs["model"]], [model])
            fmu.exitInitializationMode()
            counter = [0]

            def run(count, fmu=fmu, counter=counter):
                for _ in range(count):
                    n = counter[0]
                    fmu.setReal(inputs, list(commands(n)))
                    fmu.doStep(n * T, T)
                    fmu.getReal(outputs)
                    counter[0] += 1

            result[model] = best_of(run, steps, repeats)
            fmu.terminate()
            fmu.freeInstance()
    return result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=1000, help="0.2 s steps per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-fmu", action="store_true", help="skip the fmpy measurement")
    args = parser.parse_args(argv)
    report = {"unit": "microseconds per 0.2 s step (best of repeats)",
              "python": platform.python_version(), "machine": platform.machine(),
              "steps": args.steps, "repeats": args.repeats,
              "vehicle": bench_vehicles(args.steps, args.repeats),
              "slave": bench_slaves(args.steps, args.repeats)}
    if not args.no_fmu:
        report["fmu"] = bench_fmus(args.steps, args.repeats)
    text = json.dumps(report, indent=2)
    print(text)
    results = ROOT / "benchmarks" / "results"
    results.mkdir(exist_ok=True)
    (results / "bench_plant.json").write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
