"""The thruster lag in the model through the FMUs (an option beyond the thesis).

The nominal vehicle of `autonomous` (seed 1) with a 0.5 s lag on every
thruster: ignored by the loop, it meets 2 of the 4 late depth steps and 3 of
the 4 late heading steps; told the lag (`thrust_time_constant_initial`), the
estimators model the lagged thrust, pole placement designs for it, and 3 and 4
are met (the depth step missed, 1 ft at 440 s, settles in 5.2 s of its 5).
The runs are bit-reproducible, so the counts are exact;
docs/beyond.md has seeds 1-5 and the Monte Carlo rows.
"""

import numpy as np
import pytest

from seasquirt.studies.beyond.lag import lag_overrides
from seasquirt.metrics import SPEC_UNITS, spec_compliance
from tests.support import fly

pytestmark = pytest.mark.integration

LAG = 0.5  # [s]


@pytest.fixture(scope="module")
def flights(built_fmus):
    return {mode: fly("autonomous", overrides=list(lag_overrides(LAG, mode)))
            for mode in ("ignored", "known")}


def _in_spec(result, channel):
    output = {"depth": "plant.depth", "heading": "plant.heading"}[channel]
    return sum(spec_compliance(result.time, result[output], result[f"mission.{channel}_command"],
                               angle=channel == "heading", unit=SPEC_UNITS[channel]).met)


def test_told_the_lag_the_loop_meets_the_late_steps_the_lag_cost(flights):
    assert (_in_spec(flights["ignored"], "depth"), _in_spec(flights["ignored"], "heading")) == (2, 3)
    assert (_in_spec(flights["known"], "depth"), _in_spec(flights["known"], "heading")) == (3, 4)


def test_the_estimators_lag_model_follows_the_delivered_thrust(flights):
    result = flights["known"]
    late = result.time >= 200.0
    vertical = result["plant.thrust_vertical_actual"][late]
    differential = (result["plant.thrust_port_actual"]
                    - result["plant.thrust_starboard_actual"])[late]
    vertical_error = result["estimator_depth.thrust_lagged"][late] - vertical
    differential_error = result["estimator_heading.thrust_lagged"][late] - differential
    # measured: 0.068 lbf rms against a spread of 0.47 (the identified map is not exact)
    assert np.sqrt(np.mean(vertical_error ** 2)) < 0.2 * np.std(vertical)
    # the starboard set-point error is a constant differential the heading model's hc
    # carries (estimator readme "Thrust map"), so only the error's variation counts
    assert np.std(differential_error) < 0.2 * np.std(differential)
    np.testing.assert_allclose(result["estimator_depth.thrust_time_constant"], LAG, rtol=1e-12)
    ignored = flights["ignored"]
    assert np.all(ignored["estimator_depth.thrust_time_constant"] == 0.0)
    assert np.all(ignored["estimator_depth.thrust_lagged"] == 0.0)
