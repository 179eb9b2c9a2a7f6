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
