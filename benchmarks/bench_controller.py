"""Each control law's cost per sample, in one run (the thesis: LQG about 10x PP's and SM's CPU).

Measured, never asserted:
- the law alone (design from the estimates + control), in-process, per call;
- the LQG design by scipy's numerical solve_discrete_are instead of the closed form, for scale;
- the whole controller slave's sample (robust-law update, law, limits) in-process;
- one communication step through fmpy (set the 16 inputs, doStep, get the 4 outputs).

Writes results/bench_controller.json and prints a table.
Usage: ``python benchmarks/bench_controller.py [--quick]``.
"""

import json
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
import scipy.linalg

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from seasquirt_fmus.common.ports import CONTROLLER_INPUTS, CONTROLLER_OUTPUTS  # noqa: E402
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED as P  # noqa: E402
from seasquirt_fmus.controller.lqg import LQGLaw  # noqa: E402
from seasquirt_fmus.controller.lqg_slave import LQGController  # noqa: E402
from seasquirt_fmus.controller.pole_placement import PolePlacementLaw  # noqa: E402
from seasquirt_fmus.controller.pole_placement_slave import PolePlacementController  # noqa: E402
from seasquirt_fmus.controller.robust import RobustLaw  # noqa: E402
from seasquirt_fmus.controller.robust_slave import RobustController  # noqa: E402
from seasquirt_fmus.controller.sliding_mode import SlidingModeLaw  # noqa: E402
from seasquirt_fmus.controller.sliding_mode_slave import SlidingModeController  # noqa: E402

T = 0.2  # [s]
RESULTS = ROOT / "results" / "bench_controller.json"


def per_call_us(function, number, repeat=7):
    """Best-of-``repeat`` mean time of one call [us]."""
    return min(timeit.repeat(function, number=number, repeat=repeat)) / number * 1e6


def law_calls():
    pp, lqg, sm = PolePlacementLaw(), LQGLaw(), SlidingModeLaw()
    robust = RobustLaw.for_channel("depth")
    b1, a1, a2, b2, c = P.as_tuple()
    A = np.array([[1.0, T], [0.0, a1]])
    B = np.array([[b1], [b2]])
    Q = np.diag([4.0, 1.0])

    def scipy_lqg():
        X = scipy.linalg.solve_discrete_are(A, B, Q, 0.15)
        K = np.linalg.solve(0.15 + B.T @ X @ B, B.T @ X @ A).ravel()
        return max(-5.0, min(5.0, K[0] * (1.0 - 0.3) - K[1] * 0.1 - c))

    def robust_call():
        robust.observe(0.3)
        return robust.control(0.3, 1.0, 0.0)

    return {
        "PP": lambda: pp.control(0.3, 0.1, b1, a1, b2, c, 1.0),
        "LQG": lambda: lqg.control(0.3, 0.1, b1, a1, b2, c, 1.0),
        "SM": lambda: sm.control(0.3, 0.1, b1, a1, a2, b2, c, 0.35, 0.1, 0.37, 0.09),
        "robust": robust_call,
        "LQG via scipy solve_discrete_are": scipy_lqg,
    }


SLAVES = {"PP": PolePlacementController, "LQG": LQGController, "SM": SlidingModeController,
          "robust": RobustController}


def slave_sample(cls):
    slave = cls(instance_name="bench")
    slave.initialize()
    slave.b1, slave.a1, slave.a2, slave.b2, slave.c = P.as_tuple()
    slave.state_estimate, slave.rate_estimate, slave.reference = 0.3, 0.1, 1.0
    slave.desired, slave.desired_next, slave.measurement = 0.35, 0.37, 0.3
    counter = iter(range(10**9))

    def call():
        slave.step(next(counter) * T, T)

    return call


def fmpy_steps(quick):
    """us per communication step through fmpy, or None when build_fmus is unavailable."""
    try:
        import build_fmus
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
    except ImportError as missing:  # the benchmark still reports the in-process numbers
        print(f"fmpy part skipped: {missing}")
        return None
    paths = build_fmus.build_all()
    names = {"PP": "PolePlacementController", "LQG": "LQGController",
             "SM": "SlidingModeController", "robust": "RobustController"}
    real_inputs = [p.name for p in CONTROLLER_INPUTS if p.type == "Real"]
    real_outputs = [p.name for p in CONTROLLER_OUTPUTS if p.type == "Real"]
    values = dict(zip(("b1", "a1", "a2", "b2", "c"), P.as_tuple()))
    values.update(state_estimate=0.3, rate_estimate=0.1, reference=1.0, desired=0.35,
                  desired_next=0.37, measurement=0.3)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for key, model in names.items():
            path = paths[model]
            description = read_model_description(str(path))
            refs = {v.name: v.valueReference for v in description.modelVariables}
            fmu = FMU2Slave(guid=description.guid,
                            unzipDirectory=extract(str(path), unzipdir=f"{tmp}/{model}"),
                            modelIdentifier=description.coSimulation.modelIdentifier,
                            instanceName=key)
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            in_refs = [refs[n] for n in real_inputs]
            in_values = [values.get(n, 0.0) for n in real_inputs]
            out_refs = [refs[n] for n in real_outputs]
            counter = iter(range(10**9))

            def call():
                fmu.setReal(in_refs, in_values)
                fmu.doStep(next(counter) * T, T)
                fmu.getReal(out_refs)

            results[key] = per_call_us(call, 500 if quick else 3000, repeat=5)
            fmu.terminate()
            fmu.freeInstance()
    return results


def main(argv=None):
    quick = "--quick" in (argv if argv is not None else sys.argv[1:])
    number = 5000 if quick else 50000
    law = {name: per_call_us(fn, number if "scipy" not in name else number // 50)
           for name, fn in law_calls().items()}
    slave = {name: per_call_us(slave_sample(cls), number // 2) for name, cls in SLAVES.items()}
    through_fmpy = fmpy_steps(quick)
    report = {
        "law_us_per_call": law,
        "slave_sample_us": slave,
        "fmpy_step_us": through_fmpy,
        "ratio_LQG_to_PP_law": law["LQG"] / law["PP"],
        "ratio_LQG_to_SM_law": law["LQG"] / law["SM"],
        "ratio_scipy_to_analytic_LQG": law["LQG via scipy solve_discrete_are"] / law["LQG"],
        "thesis": "LQG about 10 times the CPU time of PP and SM (Section 4.2)",
        "python": sys.version.split()[0],
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(report, indent=2) + "\n")
    print(f"{'law':36s} {'law us':>9s} {'slave us':>9s} {'fmpy us':>9s}")
    for name, cost in law.items():
        fmpy_cost = through_fmpy.get(name) if through_fmpy else None
        print(f"{name:36s} {cost:9.2f} {slave.get(name, float('nan')):9.2f} "
              f"{fmpy_cost if fmpy_cost is not None else float('nan'):9.2f}")
    print(f"LQG / PP = {report['ratio_LQG_to_PP_law']:.2f}, LQG / SM = "
          f"{report['ratio_LQG_to_SM_law']:.2f}, scipy DARE / closed form = "
          f"{report['ratio_scipy_to_analytic_LQG']:.1f}  -> {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
