"""The autonomous mission of Section 6.2.2: the loop learns the vehicle (issue 6's done criteria).

Six-dof plant, poor initial estimates, 1.8 lbf vertical forward set-point error
(Section 6.1.1) and a 0.5 lbf starboard deficit (6.2.2), adaptive PP on both
channels at 2 ft/s. Tolerances:

- hc settles at the injected mismatch, 0.5 lbf, within 0.15 lbf: the heading
  model has no other bias, and 0.15 lbf is 6 % of the 2.4 lbf needed for a
  1 deg/s^2 yaw acceleration, below what the compass (0.35 deg steps) resolves
  over a 20 s adaptation window.
- depth c absorbs the set-point error: the thrust needed to hold depth is
  0.25 lbf (B - W) plus the 1.8 lbf dead band, so c -> -2.05 lbf, within
  0.35 lbf: the quadratic drag and pitch coupling that eq. 2.2.2 lacks bias c
  by a few tenths (the reduced fit of the six-dof plant gives c within 0.1 of
  B - W at hover, and 0.1 lbf more at 1.5 ft/s).
- learning shows as better tracking of the reference model: the normalised
  tracking IAE of the last step of each channel is below that of the first.
"""

import textwrap

import numpy as np
import pytest

from seasquirt.metrics import channel_metrics, summarize
from seasquirt.run import run_scenario
from seasquirt.scenario import load_scenario

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def autonomous(built_fmus):
    output = run_scenario(load_scenario("autonomous"), plot=False)
    assert output.error is None, output.error
    return output.result


def _normalised_tracking(result, channel):
    return [m.tracking_iae / abs(m.size) for m in channel_metrics(result, channel)]


def test_heading_bias_learns_the_thruster_mismatch(autonomous):
    assert autonomous["estimator_heading.c"][-1] == pytest.approx(0.5, abs=0.15)


def test_depth_bias_absorbs_the_set_point_error(autonomous):
    assert autonomous["estimator_depth.c"][-1] == pytest.approx(-2.05, abs=0.35)
    # The held thrust at constant depth settles near 2 lbf (Fig. 6.2's 2 lbf).
    late = autonomous.time > autonomous.time[-1] - 20.0
    assert np.mean(autonomous["plant.thrust_vertical_held"][late]) == pytest.approx(2.05, abs=0.4)


@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_step_responses_improve_from_first_to_last(autonomous, channel):
    tracking = _normalised_tracking(autonomous, channel)
    assert len(tracking) >= 7
    assert tracking[-1] < tracking[0]
    assert np.mean(tracking[-3:]) < 0.6 * tracking[0]


def test_heading_converges_to_the_specification(autonomous):
    last = channel_metrics(autonomous, "heading")[-3:]
    for step in last:
        assert step.overshoot_percent < 5.0  # Section 3.2's specification
        assert step.settling_time is not None and step.settling_time < 8.0


def test_summary_is_finite_and_reports_coupling(autonomous):
    summary = summarize(autonomous)
    assert summary["non_finite_values"] == 0
    assert len(summary["turn_coupling"]) >= 5
    for turn in summary["turn_coupling"]:
        assert abs(turn["depth_excursion"]) < 1.0  # never near the 1 ft safety net


def test_heading_turns_the_short_way_across_180(tmp_path, built_fmus):
    scenario_file = tmp_path / "wrap.toml"
    scenario_file.write_text(textwrap.dedent('''\
        extends = "autonomous"
        name = "wrap"
        [experiment]
        stop_time = 70.0
        [components.mission.parameters]
        schedule = "0 5 170 1.68; 30 5 -170 1.68"
        [components.plant.parameters]
        initial_heading = 170.0
        starboard_forward_setpoint_error = 0.0
        '''))
    output = run_scenario(load_scenario(str(scenario_file)), plot=False)
    assert output.error is None, output.error
    heading = output.result["plant.heading"]
    turn = output.result.time >= 30.0
    # 170 -> -170 is 20 deg clockwise through 180: |heading| never drops towards 0.
    assert np.min(np.abs(heading[turn])) > 150.0
    assert np.mean(heading[output.result.time > 60.0]) == pytest.approx(-170.0, abs=3.0)
