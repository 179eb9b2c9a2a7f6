"""The accelerometer-aided depth through the FMUs: a noisy-gauge vehicle flies to the spec.

Learning vehicle 51 (`learning-pp`, gauge noise 0.045 ft, almost the band of a
1 ft step) meets three of its four late depth steps with the laws fed the EKF's
depth and rate (one with the EKF's R fixed, before it followed the gauge's noise
in the holds); with the plant's vertical accelerometer wired to the depth
estimator (`learning-accelerometer`: 0.003 ft/s^2 noise, 0.03 ft/s^2 bias) it
meets all four, as the state oracle does. The runs are bit-reproducible, so the
counts are exact; docs/learning.md has the 60-vehicle rows.
"""

import numpy as np
import pytest

from seasquirt.campaign import load_campaign, plan_runs, scenario_for
from seasquirt.metrics import spec_compliance
from tests.support import fly

pytestmark = pytest.mark.integration

VEHICLE = 51


def _fly(spec_name):
    spec = load_campaign(spec_name)
    return fly(scenario_for(spec, plan_runs(spec)[VEHICLE]))


@pytest.fixture(scope="module")
def flights(built_fmus):
    return {name: _fly(name) for name in ("learning-pp", "learning-accelerometer")}


def _in_spec(result):
    """Late depth steps meeting 5 s per ft / 5 % on the true depth (what the campaigns count)."""
    return sum(spec_compliance(result.time, result["plant.depth"],
                               result["mission.depth_command"]).met)


def test_the_noisy_gauge_vehicle_meets_every_late_depth_step_with_the_accelerometer(flights):
    spec = load_campaign("learning-pp")
    assert plan_runs(spec)[VEHICLE]["values"]["plant.depth_noise_std"] > 0.04
    assert _in_spec(flights["learning-pp"]) == 3
    assert _in_spec(flights["learning-accelerometer"]) == 4


def test_the_laws_get_the_aided_state_and_it_beats_the_ekf(flights):
    errors = {}
    for name, result in flights.items():
        late = result.time >= 200.0
        errors[name] = [float(np.std(result[f"estimator_depth.{estimate}"][late]
                                     - result[f"plant.{truth}"][late]))
                        for estimate, truth in (("state_estimate", "depth"),
                                                ("rate_estimate", "depth_rate"))]
    # measured: depth 0.021 -> 0.012 ft, rate 0.026 -> 0.003 ft/s
    assert errors["learning-accelerometer"][0] < 0.6 * errors["learning-pp"][0]
    assert errors["learning-accelerometer"][1] < 0.25 * errors["learning-pp"][1]


def test_the_calmer_loop_learns_the_thrust_map_closer_to_the_truth(flights):
    """The identification is the gauge's either way; holding still teaches it e_f better."""
    truth = plan_runs(load_campaign("learning-pp"))[VEHICLE]["values"][
        "plant.vertical_forward_setpoint_error"]  # 1.617 lbf
    errors = {name: abs(result["estimator_depth.forward_setpoint_error"][-1] - truth)
              for name, result in flights.items()}
    # measured: 0.57 lbf with the EKF's states (e_f 1.05), 0.05 aided (1.57)
    assert errors["learning-accelerometer"] < 0.15 < errors["learning-pp"]
