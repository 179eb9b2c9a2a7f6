"""Cost of one 0.2 s plant step: six-dof (today's and the older integrator, the oracle) and reduced.

Prints a JSON document, CPU microseconds per 0.2 s step, best of interleaved rounds
(time.process_time: other processes' load on a shared machine inflates it less than
wall time; the load average is recorded):
- ``vehicle``: the bare algorithm objects: SixDofVehicle.advance at its default step,
  the same at the old 0.02 s, the older integrator (tests/unit/sixdof_oracle.py)
  at 0.02 s, ReducedVehicle.sample_step; ``rhs_us``: one right-hand side evaluation,
  today's and the oracle's;
- ``slave``: SeaSquirtPlant.do_step in-process (thrusters, sensors, output copies);
- ``fmu``: one setReal of the 3 inputs, doStep, one getReal of the 19 outputs through
  fmpy's FMU2Slave (the FMU where the runs look it up, built there if missing);
  with ``--before REVISION`` also the plant FMU built from that revision, at its own
  defaults on the calibrated vehicle, interleaved with today's.
Measurements, not assertions: ``python benchmarks/bench_plant.py [--steps N]``; writes
results/bench_plant.json.
"""

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from seasquirt_fmus.common.ports import PLANT_INPUTS, PLANT_OUTPUTS  # noqa: E402
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL  # noqa: E402
from seasquirt_fmus.plant.reduced_vehicle import ReducedVehicle  # noqa: E402
from seasquirt_fmus.plant.sixdof import CALIBRATED, SixDofVehicle  # noqa: E402
from seasquirt_fmus.plant.slave import SeaSquirtPlant  # noqa: E402
from tests.unit.sixdof_oracle import OracleSixDofVehicle  # noqa: E402

T = 0.2  # [s]


def commands(n):
    """[lbf] T_v, T_p, T_s at sample n: vertical sines, turns at about 2 ft/s."""
    return (2.0 * math.sin(0.15 * n), 1.5 + math.sin(0.05 * n), 1.5 - math.sin(0.05 * n))


def interleaved_best(functions: dict, steps: int, rounds: int) -> dict:
    """{name: best CPU us per call} with every function run once per round, in turn."""
    best = {name: math.inf for name in functions}
    for _ in range(rounds):
        for name, function in functions.items():
            start = time.process_time()
            function(steps)
            best[name] = min(best[name], (time.process_time() - start) / steps * 1e6)
    return best


def vehicle_runs():
    def advancing(vehicle):
        def run(count):
            for n in range(count):
                vehicle.advance(n * T, T, *commands(n))
        return run

    reduced = ReducedVehicle(DEPTH_IDENTIFIED, HEADING_NOMINAL, T, 10.0)

    def run_reduced(count):
        for n in range(count):
            reduced.sample_step(n * T, *commands(n))

    today = SixDofVehicle(CALIBRATED, initial_depth=10.0)
    old_step = SixDofVehicle(CALIBRATED, 0.02, initial_depth=10.0)
    oracle = OracleSixDofVehicle(CALIBRATED, 0.02, initial_depth=10.0)
    state = [1.2, 0.1, 0.2, 0.01, 0.02, 0.1, 0.0, 0.0, 10.0, 0.02, -0.03, 0.5]
    u, v, w, p, q, r, _, _, depth, phi, theta, psi = state
    new_rhs, old_rhs = today._rhs, oracle._rhs

    def rhs_today(count):
        for _ in range(count):
            new_rhs(u, v, w, p, q, r, depth, phi, theta, psi, 1.0, 1.5, 1.7, 80.5, 0.0)

    def rhs_oracle(count):
        for _ in range(count):
            old_rhs(state, 1.0, 1.5, 1.7, 80.5, 0.0)

    steps = {"sixdof": advancing(today), "sixdof_at_0.02s": advancing(old_step),
             "sixdof_oracle_at_0.02s": advancing(oracle), "reduced": run_reduced}
    rhs = {"rhs_today": rhs_today, "rhs_oracle": rhs_oracle}
    return steps, rhs, today.internal_step


def slave_runs():
    runs = {}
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

        runs[model] = run
    return runs


def build_plant_at(revision: str, scratch: Path) -> Path:
    """The SeaSquirtPlant FMU built from ``revision``'s fmus/ (git archive), in a child
    process (pythonfmu's builder imports the slave), into ``scratch``."""
    source = scratch / f"src-{revision}"
    source.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "fmus"],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(source)], input=archive, check=True)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import build_fmus; "
            "from pathlib import Path; print(build_fmus.build_all(dest_dir=Path(sys.argv[2]), "
            "source_dir=Path(sys.argv[3]), only=['SeaSquirtPlant'])['SeaSquirtPlant'])")
    output = subprocess.run([sys.executable, "-c", code, str(ROOT), str(scratch / "fmus"),
                             str(source / "fmus")], check=True, capture_output=True,
                            text=True).stdout
    return Path(output.strip().splitlines()[-1])


def fmu_runs(scratch, before: str | None = None):
    """{name: run} through fmpy: today's FMU (six-dof at its default step and at 0.02 s,
    reduced) and, with ``before``, that revision's FMU at its defaults on the same vehicle."""
    from seasquirt.build import default_fmu_dir

    # where the runs look FMUs up ($SEASQUIRT_FMU_DIR, else build/fmus)
    path = default_fmu_dir() / "SeaSquirtPlant.fmu"
    if not path.exists():
        try:
            import build_fmus
            path = build_fmus.build_all(dest_dir=default_fmu_dir(),
                                        only=["SeaSquirtPlant"])["SeaSquirtPlant"]
        except Exception as error:  # noqa: BLE001 - the benchmark reports, never fails
            return {"skipped": f"no FMU: {error!r}"}, []
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    calibrated = {"coefficient_overrides": "M_uw=0.29; N_uv=-0.05"}  # the same vehicle
    variants = {"sixdof": (path, {}), "sixdof_at_0.02s": (path, {"internal_step": 0.02}),
                "reduced": (path, {"model": "reduced"})}
    if before:
        variants[f"sixdof_{before}"] = (build_plant_at(before, Path(scratch)), calibrated)
    runs, instances = {}, []
    for name, (fmu_path, parameters) in variants.items():
        description = read_model_description(str(fmu_path))
        variables = {v.name: v for v in description.modelVariables}
        refs = {n: v.valueReference for n, v in variables.items()}
        inputs = [refs[p.name] for p in PLANT_INPUTS]
        outputs = [refs[p.name] for p in PLANT_OUTPUTS]
        unzipped = extract(str(fmu_path), unzipdir=str(Path(scratch) / name))
        fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                        modelIdentifier=description.coSimulation.modelIdentifier,
                        instanceName=name)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        for parameter, value in parameters.items():
            getattr(fmu, f"set{variables[parameter].type}")([refs[parameter]], [value])
        fmu.exitInitializationMode()
        counter = [0]

        def run(count, fmu=fmu, counter=counter, inputs=inputs, outputs=outputs):
            for _ in range(count):
                n = counter[0]
                fmu.setReal(inputs, list(commands(n)))
                fmu.doStep(n * T, T)
                fmu.getReal(outputs)
                counter[0] += 1

        runs[name] = run
        instances.append(fmu)
    return runs, instances


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=500, help="0.2 s steps per round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--no-fmu", action="store_true", help="skip the fmpy measurement")
    parser.add_argument("--before", metavar="REVISION",
                        help="also measure the plant FMU built from this git revision "
                             "(e.g. the commit before a change), on the same vehicle")
    args = parser.parse_args(argv)
    steps, rhs, internal_step = vehicle_runs()
    slaves = slave_runs()
    with tempfile.TemporaryDirectory() as scratch:
        fmus, instances = ({}, []) if args.no_fmu else fmu_runs(scratch, args.before)
        everything = {**{f"vehicle.{k}": f for k, f in steps.items()},
                      **{f"slave.{k}": f for k, f in slaves.items()},
                      **{f"fmu.{k}": f for k, f in fmus.items() if callable(f)}}
        best = interleaved_best(everything, args.steps, args.rounds)
        best.update(interleaved_best({f"rhs.{k}": f for k, f in rhs.items()},
                                     20 * args.steps, args.rounds))
        for fmu in instances:
            fmu.terminate()
            fmu.freeInstance()
    report = {"unit": "CPU microseconds per 0.2 s step (rhs: per evaluation), best of "
                      "interleaved rounds",
              "python": platform.python_version(), "machine": platform.machine(),
              "cpus": os.cpu_count(), "load_average_at_end": os.getloadavg(),
              "steps": args.steps, "rounds": args.rounds,
              "sixdof_internal_step_s": internal_step}
    for key, value in best.items():
        group, name = key.split(".", 1)
        report.setdefault(group, {})[name] = value
    if "skipped" in fmus:
        report["fmu"] = {"skipped": fmus["skipped"]}
    vehicle = report["vehicle"]
    report["ratios"] = {
        "restructured_over_before_at_0.02s": vehicle["sixdof_at_0.02s"]
        / vehicle["sixdof_oracle_at_0.02s"],
        "default_over_before_at_0.02s": vehicle["sixdof"]
        / vehicle["sixdof_oracle_at_0.02s"],
        "rhs_today_over_before": report["rhs"]["rhs_today"] / report["rhs"]["rhs_oracle"]}
    if args.before and "fmu" in report and f"sixdof_{args.before}" in report["fmu"]:
        report["ratios"][f"fmu_default_over_{args.before}"] = (
            report["fmu"]["sixdof"] / report["fmu"][f"sixdof_{args.before}"])
    text = json.dumps(report, indent=2)
    print(text)
    results = ROOT / "results"
    results.mkdir(exist_ok=True)
    (results / "bench_plant.json").write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
