"""Regression tests for the pythonfmu 0.7 loader bug that build_fmus.py works around.

pythonfmu's findClass Py_DECREFs the entry module's dict on every
fmi2Instantiate (a borrowed reference). Unpatched, the second instance in a
process fails ("module has no attribute ...") and the interpreter crashes at
exit while clearing the freed dict. With PYTHONMALLOC=debug freed memory is
poisoned, so a use-after-free crashes deterministically instead of by chance.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

SCRIPT = textwrap.dedent("""
    from seasquirt.run import run_scenario
    from seasquirt.scenario import load_scenario
    scenario = load_scenario("depth-step").with_experiment(stop_time=2.0)
    for attempt in range(4):
        output = run_scenario(scenario, plot=False)
        assert output.error is None, output.error
        assert len(output.result.time) == 10
    print("ran", attempt + 1)
""")


def test_repeated_instantiation_and_clean_exit(built_fmus):
    environment = {**os.environ, "PYTHONMALLOC": "debug"}
    completed = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                               env=environment, timeout=300)
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert "ran 4" in completed.stdout


MISSING_NUMPY = textwrap.dedent("""
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    sys.path.insert(0, sys.argv[2])
    from tests.fmu_harness import LogCapture
    path = sys.argv[1]
    description = read_model_description(path)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(path),
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="plant")
    capture = LogCapture()
    # A host Python without numpy: hide it from the FMU's imports.
    saved = {name: module for name, module in sys.modules.items() if name.split(".")[0] == "numpy"}
    for name in saved:
        sys.modules[name] = None
    try:
        fmu.instantiate(callbacks=capture.callbacks, loggingOn=True)
        print("instantiated")
    except Exception as error:
        print("instantiation failed:", error)
    finally:
        sys.modules.update(saved)
    for status, message in capture.messages:
        print(status, message)
""")


def test_missing_numpy_is_a_clear_instantiation_error(built_fmus):
    root = Path(__file__).resolve().parents[2]
    completed = subprocess.run([sys.executable, "-c", MISSING_NUMPY,
                                str(built_fmus["SeaSquirtPlant"]), str(root)],
                               capture_output=True, text=True, timeout=120)
    assert "instantiation failed" in completed.stdout
    assert "SeaSquirtPlant needs the Python package 'numpy'" in completed.stdout
