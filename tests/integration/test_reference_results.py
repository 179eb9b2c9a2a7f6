"""Each FMU, built and run through fmpy, reproduces its committed reference result.

The references are ``fmus/<dir>/<Model>_ref.csv`` (tests/reference_results.py describes
each standard run and regenerates them). Tolerance: Reals within rtol 1e-7 and atol 1e-9
of the reference, Booleans and Integers exactly. The same code on the same platform
reproduces a run bit for bit (tests/integration/test_determinism.py), so the tolerance is
only room for another platform's libm and numpy rounding, which stays near 1e-15 relative
over these 30 s runs of stable dynamics; every change the test is there to catch (an
equation, a default, the timing) moves the outputs by orders of magnitude more, as the
last test shows for a one-step delay.
"""

from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from tests.reference_results import RUNS, T, simulate

pytestmark = pytest.mark.integration

RTOL, ATOL = 1e-7, 1e-9


def _exact(fmu_path):
    """Names of the outputs that must match exactly: the Booleans and Integers."""
    return {v.name for v in read_model_description(str(fmu_path)).modelVariables
            if v.causality == "output" and v.type in ("Boolean", "Integer")}


@pytest.mark.parametrize("model", list(RUNS))
def test_fresh_run_reproduces_the_reference(model, built_fmus):
    reference = read_csv(RUNS[model].reference_path(model))
    fresh = simulate(model, Path(built_fmus[model]))
    assert fresh.dtype.names == reference.dtype.names
    np.testing.assert_array_equal(fresh["time"], reference["time"])
    assert reference["time"][-1] == pytest.approx(RUNS[model].stop_time)
    exact = _exact(built_fmus[model])
    for name in reference.dtype.names[1:]:
        if name in exact:
            np.testing.assert_array_equal(fresh[name], reference[name], err_msg=name)
        else:
            np.testing.assert_allclose(fresh[name], reference[name], rtol=RTOL, atol=ATOL,
                                       err_msg=name)


@pytest.mark.parametrize("model", list(RUNS))
def test_the_tolerance_would_see_a_one_step_delay(model):
    # The reference is not a flat line the tolerance could not tell from its own shift:
    # delaying it by one step T moves some output by far more than the tolerance.
    reference = read_csv(RUNS[model].reference_path(model))
    assert np.all(np.diff(reference["time"]) == pytest.approx(T))
    moved = max(float(np.max(np.abs(np.diff(reference[name]))))
                for name in reference.dtype.names[1:])
    assert moved > 1e3 * (ATOL + RTOL * max(float(np.max(np.abs(reference[name])))
                                            for name in reference.dtype.names[1:]))
