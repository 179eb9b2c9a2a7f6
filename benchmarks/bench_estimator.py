"""One estimator step for the EKF and each alternative, beside Table 3.1's flop counts.

Measured, never asserted:
- the identification step alone (predict with u(N-1) + update with y(N)), in-process,
  for the EKF (4.1.3-4.1.14, sparse F, Joseph form) and RLS, NLMS, OEM (3.1.13 regressor);
- the whole supervisor sample (identification + FBI + Table 5.1 + reference model + safety
  net) per method, in-process;
- one communication step of the built FMU through fmpy (set 3 inputs, doStep, get the 19
  outputs), EKF, if SeaSquirtEstimator.fmu is built where the runs look it up.

- the numpy EKF (tests/oracles/ekf_numpy.py, the oracle) against the estimator's
  plain-float one (ekf.py), CPU time per sample, best of interleaved rounds (the two
  variants alternate within each round, so a loaded machine slows both alike; compare
  the same-run ratios): predict, update (with its guards), the guards alone, the
  identification step, the whole supervisor sample; with e_f (8 states) and without (7).
  Each part runs from the states a normal run went through (restored before every
  call; the cost of the restore is measured alone and subtracted).
- the FBI window (fbi.py) against its numpy oracle, CPU time per sample of the pushes,
  checks and clears a supervisor run made, replayed on each, interleaved rounds.

Table 3.1 (Matlab flop counts, unoptimised code, 5 parameters + 2 states): RLS 623,
NLMS 42, OEM 47, KF 2389. Writes results/bench_estimator.json.
Usage: ``python benchmarks/bench_estimator.py [--quick]``.
"""

import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step  # noqa: E402
from seasquirt_fmus.estimator.fbi import (FastBuoyancyIdentification,  # noqa: E402
                                          NumpyFastBuoyancyIdentification)
from seasquirt_fmus.estimator.ekf import ExtendedKalmanFilter  # noqa: E402
from seasquirt_fmus.estimator.supervisor import (EstimatorConfig, EstimatorSupervisor,
                                                 RESIDUAL_SOURCES)  # noqa: E402
from tests.oracles.ekf_numpy import NumpyExtendedKalmanFilter  # noqa: E402

TABLE_3_1_FLOPS = {"rls": 623, "nlms": 42, "oem": 47, "ekf": 2389}
# the EKF each label names: the oracle and the estimator's own
FILTERS = {"numpy": NumpyExtendedKalmanFilter, "float": ExtendedKalmanFilter}
T = 0.2


def _data(samples):
    """(measurement, control, command) from a closed loop on the reduced model."""
    sup = EstimatorSupervisor(EstimatorConfig(gating_enable=False))
    rng = np.random.default_rng(0)
    commands = np.repeat(rng.choice([-1.0, 1.0], size=samples // 50 + 1), 50)[:samples]
    d = w = u = 0.0
    rows = []
    for n in range(samples):
        y = 0.05 * round(d / 0.05)
        rows.append((y, u, commands[n]))
        sup.sample(y, u, commands[n])
        u_new = min(5.0, max(-5.0, 14.29 * (sup.reference - y) - 18.57 * sup.measurement_rate + 0.5))
        d, w = reduced_step(d, w, u_new, DEPTH_IDENTIFIED, T)
        u = u_new
    return rows


def _best_of(repeats, function):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        calls = function()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6  # [us]


def bench_identification(method, rows, repeats):
    def run():
        sup = EstimatorSupervisor(EstimatorConfig(method=method, gating_enable=False,
                                                  fbi_enable=False))
        ident = sup.identifier
        ident.initialize_state(rows[0][0])
        for n, (y, u, _) in enumerate(rows[1:], start=1):
            ident.predict(u)
            ident.update(y, True, n)
        return len(rows) - 1
    return _best_of(repeats, run)


def bench_supervisor(method, rows, repeats, residual_source="tracking_output_error"):
    def run():
        sup = EstimatorSupervisor(EstimatorConfig(method=method,
                                                  residual_source=residual_source))
        for row in rows:
            sup.sample(*row)
        return len(rows)
    return _best_of(repeats, run)


def _cpu_per_call(function, calls):
    start = time.process_time()
    function()
    return (time.process_time() - start) / calls * 1e6  # [us]


def _ekf_snapshots(ekf, rows, adapts):
    """The filter's (x, P) before each predict, before each update and before each guard."""
    float_filter = hasattr(ekf, "P_packed")

    def snapshot():
        if float_filter:
            return list(ekf.x), list(ekf.P_packed), ekf.updates
        return ekf.x.copy(), ekf.P.copy(), ekf.updates

    before_guard = []
    guard = ekf._guard

    def recording_guard(sample):
        before_guard.append(snapshot())
        guard(sample)

    ekf._guard = recording_guard
    ekf.initialize_state(rows[0][0])
    before_predict, before_update = [], []
    for n, ((y, u, _), adapt) in enumerate(zip(rows[1:], adapts[1:]), start=1):
        before_predict.append(snapshot())
        ekf.predict(u)
        before_update.append(snapshot())
        ekf.update(y, adapt, n)
    del ekf._guard
    return before_predict, before_update, before_guard


def _ekf_part_runs(kind, config, rows, adapts):
    """{part: function running it over the record} for one EKF implementation."""
    sup = EstimatorSupervisor(config, filter_class=FILTERS[kind])
    ekf = sup.identifier
    before_predict, before_update, before_guard = _ekf_snapshots(ekf, rows, adapts)
    samples = list(zip(range(1, len(rows)), rows[1:], adapts[1:]))
    x = ekf.x
    if kind == "float":
        def restore(state):
            x[:] = state[0]
            ekf.P_packed = state[1][:]
            ekf.updates = state[2]
    else:
        P = ekf.P

        def restore(state):
            x[:] = state[0]
            P[:] = state[1]
            ekf.updates = state[2]

    def restores():
        for state in before_predict:
            restore(state)

    def predicts():
        for state, (_, (_, u, _), _) in zip(before_predict, samples):
            restore(state)
            ekf.predict(u)

    def updates():
        for state, (n, (y, _, _), adapt) in zip(before_update, samples):
            restore(state)
            ekf.update(y, adapt, n)

    def guards():
        for state, (n, _, _) in zip(before_guard, samples):
            restore(state)
            ekf._guard(n)

    def steps():
        fresh = EstimatorSupervisor(config, filter_class=FILTERS[kind]).identifier
        fresh.initialize_state(rows[0][0])
        for n, (y, u, _), adapt in samples:
            fresh.predict(u)
            fresh.update(y, adapt, n)

    def whole():
        supervisor = EstimatorSupervisor(config, filter_class=FILTERS[kind])
        for row in rows:
            supervisor.sample(*row)

    return {"restore": restores, "predict": predicts, "update": updates, "guard": guards,
            "identification_step": steps, "whole_sample": whole}


def bench_ekf_float_vs_numpy(rows, repeats, config):
    """CPU time [us] per sample of each part, numpy vs float EKF, best of interleaved rounds."""
    oracle = EstimatorSupervisor(config, filter_class=NumpyExtendedKalmanFilter)
    adapts = []
    for row in rows:
        oracle.sample(*row)
        adapts.append(oracle.adapting)
    runs = {kind: _ekf_part_runs(kind, config, rows, adapts) for kind in ("numpy", "float")}
    calls = {"restore": len(rows) - 1, "predict": len(rows) - 1, "update": len(rows) - 1,
             "guard": len(rows) - 1, "identification_step": len(rows) - 1,
             "whole_sample": len(rows)}
    best = {kind: dict.fromkeys(calls, float("inf")) for kind in runs}
    for _ in range(repeats):
        for part in calls:
            for kind in runs:  # alternate within the round: same load for both
                cost = _cpu_per_call(runs[kind][part], calls[part])
                best[kind][part] = min(best[kind][part], cost)
    result = {}
    for kind in runs:
        restore = best[kind].pop("restore")
        for part in ("predict", "update", "guard"):
            best[kind][part] = max(best[kind][part] - restore, 0.0)
        best[kind]["restore_subtracted"] = restore
        result[kind] = best[kind]
    result["ratio_numpy_over_float"] = {part: result["numpy"][part] / result["float"][part]
                                        for part in calls if part != "restore"
                                        and result["float"][part] > 0}
    result["adapting_fraction"] = sum(adapts) / len(adapts)
    return result


def _fbi_calls(config, rows):
    """The (method, arguments) a supervisor's FBI window received over ``rows``."""
    supervisor = EstimatorSupervisor(config)
    fbi = supervisor.fbi
    calls = []

    def recording(name):
        method = getattr(fbi, name)

        def call(*arguments):
            calls.append((name, arguments))
            return method(*arguments)
        return call

    for name in ("push", "check", "clear"):
        setattr(fbi, name, recording(name))
    for row in rows:
        supervisor.sample(*row)
    return (fbi.window, fbi.stillness_limit, fbi.min_change, fbi.thrust_spread_limit), calls


def bench_fbi_window(rows, repeats, config):
    """CPU time [us] per sample of the FBI window, fast vs numpy oracle, interleaved rounds."""
    arguments, calls = _fbi_calls(config, rows)
    samples = sum(name == "push" for name, _ in calls)
    kinds = {"fast": FastBuoyancyIdentification, "numpy": NumpyFastBuoyancyIdentification}

    def replayer(window_class):
        def replay():
            fbi = window_class(*arguments)
            methods = {name: getattr(fbi, name) for name in ("push", "check", "clear")}
            for name, call_arguments in calls:
                methods[name](*call_arguments)
        return replay

    runs = {kind: replayer(window_class) for kind, window_class in kinds.items()}
    best = dict.fromkeys(kinds, float("inf"))
    for _ in range(repeats):
        for kind, run in runs.items():  # alternate within the round: same load for both
            best[kind] = min(best[kind], _cpu_per_call(run, samples))
    best["ratio_numpy_over_fast"] = best["numpy"] / best["fast"] if best["fast"] > 0 else None
    best["samples"] = samples
    return best


def bench_fmu(rows, repeats):
    from seasquirt.build import default_fmu_dir
    # where the runs look FMUs up ($SEASQUIRT_FMU_DIR, else build/fmus)
    path = default_fmu_dir() / "SeaSquirtEstimator.fmu"
    if not path.exists():
        return None
    import tempfile
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from seasquirt_fmus.common.ports import ESTIMATOR_OUTPUTS
    description = read_model_description(str(path))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    reals = [refs[p.name] for p in ESTIMATOR_OUTPUTS if p.type == "Real"]
    bools = [refs[p.name] for p in ESTIMATOR_OUTPUTS if p.type == "Boolean"]
    ints = [refs["buoyancy_identifications"]]
    inputs = [refs[n] for n in ("measurement", "control", "command")]
    with tempfile.TemporaryDirectory() as tmp:
        unzipped = extract(str(path), unzipdir=tmp)
        best = float("inf")
        for _ in range(repeats):
            fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                            modelIdentifier=description.coSimulation.modelIdentifier,
                            instanceName="bench")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            start = time.perf_counter()
            for n, row in enumerate(rows):
                fmu.setReal(inputs, list(row))
                fmu.doStep(n * T, T)
                fmu.getReal(reals)
                fmu.getBoolean(bools)
                fmu.getInteger(ints)
            best = min(best, (time.perf_counter() - start) / len(rows))
            fmu.terminate()
            fmu.freeInstance()
    return best * 1e6


def main(argv=None):
    quick = "--quick" in (argv if argv is not None else sys.argv[1:])
    samples, repeats = (500, 2) if quick else (4000, 5)
    rows = _data(samples)
    results = {"python": platform.python_version(), "machine": platform.machine(),
               "samples": samples, "repeats": repeats, "methods": {}}
    print(f"{'method':<6} {'Table 3.1 flops':>16} {'identification [us]':>20} "
          f"{'whole sample [us]':>18}")
    for method in ("ekf", "rls", "nlms", "oem"):
        ident = bench_identification(method, rows, repeats)
        whole = bench_supervisor(method, rows, repeats)
        results["methods"][method] = {"table_3_1_flops": TABLE_3_1_FLOPS[method],
                                      "identification_step_us": ident,
                                      "supervisor_sample_us": whole}
        print(f"{method:<6} {TABLE_3_1_FLOPS[method]:>16} {ident:>20.1f} {whole:>18.1f}")
    results["ekf_supervisor_sample_us_by_residual_source"] = {}
    for source in RESIDUAL_SOURCES:
        cost = bench_supervisor("ekf", rows, repeats, source)
        results["ekf_supervisor_sample_us_by_residual_source"][source] = cost
        print(f"EKF whole sample, residual_source = {source}: {cost:.1f} us")
    results["ekf_float_vs_numpy"] = {}
    for label, config in (("depth, e_f identified (8 states)", EstimatorConfig()),
                          ("depth, e_f fixed (7 states)", EstimatorConfig(q_forward_error=0.0))):
        parts = bench_ekf_float_vs_numpy(rows, repeats, config)
        results["ekf_float_vs_numpy"][label] = parts
        print(f"EKF {label}, CPU time per sample [us], best of {repeats} interleaved rounds "
              f"(adapting {100 * parts['adapting_fraction']:.0f} % of the samples):")
        print(f"  {'part':<20} {'numpy':>8} {'float':>8} {'numpy / float':>14}")
        for part, ratio in parts["ratio_numpy_over_float"].items():
            print(f"  {part:<20} {parts['numpy'][part]:>8.1f} {parts['float'][part]:>8.1f} "
                  f"{ratio:>14.2f}")
    fbi = bench_fbi_window(rows, repeats, EstimatorConfig())
    results["fbi_window_us"] = fbi
    print(f"FBI window (push + check per sample), CPU time, best of {repeats} interleaved "
          f"rounds: fast {fbi['fast']:.1f} us, numpy oracle {fbi['numpy']:.1f} us, "
          f"numpy / fast {fbi['ratio_numpy_over_fast']:.2f}")
    fmu = bench_fmu(rows[: min(samples, 2000)], max(1, repeats // 2))
    results["fmu_step_ekf_us"] = fmu
    if fmu is not None:
        print(f"FMU communication step through fmpy (EKF, 3 inputs, 19 outputs): {fmu:.1f} us")
    out = ROOT / "results" / "bench_estimator.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
