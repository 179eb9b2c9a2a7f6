"""Fuzz every input and parameter of every built FMU through fmpy (hypothesis).

Each FMU is fuzzed in its own child process (tests/fuzz_worker.py), so a
crash of the host (a segfault in a pythonfmu library, an abort) fails the test
with the child's exit status instead of taking pytest down. The variables are
read from each FMU's modelDescription, so a new port or parameter is covered
without touching this file.

A case is one variable set to one bad value:

- parameters: a fresh instance with the value set before initialization, then
  5 steps of 0.2 s; inputs: one long-lived instance per FMU, the value set
  before a doStep, then the input restored to a good value and 2 more steps;
- values: NaN, +-inf, +-1e300, +-DBL_MAX, +-1e20 and out-of-range magnitudes,
  then hypothesis draws (any float; Integer extremes; String garbage). Every
  variable gets the fixed values (``SPECIAL_REALS``) whatever hypothesis draws.

Outcome of a case:

``rejected`` fmi2Error from the call that received the value (its fmi2Set<Type>)
             or, for a parameter that fails only in combination, from
             fmi2ExitInitializationMode, with a log message naming the variable
             (and, for numbers, the value); a rejected parameter's instance then
             answers every doStep with fmi2Error, a rejected input's instance kept
             its last good value and steps on normally once the input is good;
``accepted`` every doStep OK and every Real/Integer output finite: a value the
             FMU handles (thrusts saturate, angles wrap, ...);
``failure``  anything else: fmi2Fatal or fmi2Discard, an exception in the host, a
             non-finite output, an error whose message does not name the variable.

No NaN reaches an output in either good outcome: outputs are read and checked
after every case.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WORKER = ROOT / "tests" / "fuzz_worker.py"  # one FMU's fuzz run, as a script

pytestmark = pytest.mark.integration

WORKER_TIMEOUT = 240  # [s]


# -- tests (parent process) ----------------------------------------------------
# Defects found in others' FMUs: (model, kind, variable) -> reason. A test whose
# only failures are listed here is an xfail naming the owner.
# Every defect the first fuzz run found (plant parameters overflowing the six-dof
# state or failing unnamed, estimator and controller time parameters overflowing
# sample counts) is fixed by range checks at the set; none is expected now.
KNOWN_DEFECTS: dict = {}


@pytest.fixture(scope="module")
def fuzz_results(built_fmus, tmp_path_factory):
    """Run one worker per FMU, two at a time; {model: (returncode, result|None, stderr)}."""
    scratch_root = tmp_path_factory.mktemp("fuzz")
    pending = sorted(built_fmus.items())
    running, results = [], {}
    started = time.perf_counter()
    while pending or running:
        while pending and len(running) < 2:
            model, path = pending.pop(0)
            scratch = scratch_root / model
            scratch.mkdir()
            out = scratch / "result.json"
            process = subprocess.Popen(
                [sys.executable, str(WORKER), str(path), str(out), str(scratch)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=scratch)
            running.append((model, process, out))
        model, process, out = running.pop(0)
        try:
            _, stderr = process.communicate(timeout=WORKER_TIMEOUT)
        except subprocess.TimeoutExpired:
            process.kill()
            _, stderr = process.communicate()
        result = json.loads(out.read_text()) if out.exists() else None
        results[model] = (process.returncode, result, stderr[-3000:])
    results["_wall"] = time.perf_counter() - started
    return results


def _models():
    sys.path.insert(0, str(ROOT))
    import build_fmus
    return sorted(spec.model_name for spec in build_fmus.discover())


@pytest.mark.parametrize("model", _models())
def test_fuzz_every_variable(fuzz_results, model):
    returncode, result, stderr = fuzz_results[model]
    assert returncode == 0 and result is not None, \
        f"the fuzz host of {model} died (exit status {returncode}):\n{stderr}"
    cases = result["cases"]
    counts = {}
    for case in cases:
        counts[case["outcome"]] = counts.get(case["outcome"], 0) + 1
    print(f"{model}: {len(cases)} cases {counts}")
    covered = {(c["kind"], c["variable"]) for c in cases}
    for name in result["parameters"]:
        assert ("parameter", name) in covered
    for name in result["inputs"]:
        assert ("input", name) in covered
    # Every non-finite Real must be rejected, never accepted silently.
    for case in cases:
        if case["value"] in ("nan", "inf", "-inf") and case["outcome"] == "accepted":
            case["outcome"] = "failure"
            case["detail"] = "non-finite value accepted without an error"
    failures = [c for c in cases if c["outcome"] == "failure"]
    unknown = [c for c in failures
               if (model, c["kind"], c["variable"]) not in KNOWN_DEFECTS]
    assert not unknown, f"{model}: {len(unknown)} failing case(s), e.g.\n" + "\n".join(
        f"  {c['kind']} {c['variable']} = {c['value']}: {c['detail']}" for c in unknown[:15])
    if failures:
        reasons = sorted({KNOWN_DEFECTS[(model, c["kind"], c["variable"])] for c in failures})
        pytest.xfail(f"{model}: {len(failures)} known failing case(s): " + "; ".join(reasons))
