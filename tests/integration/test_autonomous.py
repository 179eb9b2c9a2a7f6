"""The autonomous mission of Section 6.2.2: the loop learns the vehicle (its acceptance criteria).

Six-dof plant, poor initial estimates, 1.8 lbf vertical forward set-point error
(Section 6.1.1) and a 0.5 lbf starboard deficit (6.2.2), adaptive PP on both
channels at 2 ft/s. Tolerances:

- hc settles at the injected mismatch, 0.5 lbf, within 0.15 lbf: the heading
  model has no other bias, and 0.15 lbf is 6 % of the 2.4 lbf needed for a
  1 deg/s^2 yaw acceleration, below what the compass (0.35 deg steps) resolves
  over a 20 s adaptation window.
- the depth estimator identifies the thrust map: e_f -> 1.8 lbf within 0.15
  (measured 1.77-1.86 on seeds 1-5) and c -> minus the thrust the vehicle
  really needs to hold depth at 2 ft/s (the plant's delivered thrust in the
  last quiet hold, about 0.18 lbf; B - W is 0.25, the rest is the pitch trim
  at speed) within 0.1 lbf (measured -0.16 to -0.22).
- the loop flies to Section 3.2's specification after learning: every depth
  step after 200 s of the default mission (seed 1) settles within 5 % of the
  step in 5 s per ft and overshoots under 5 %, on the true depth.
- learning shows as better tracking of the reference model: the normalised
  tracking IAE of the last step of each channel is below that of the first.
"""

import textwrap

import numpy as np
import pytest

from seasquirt.metrics import channel_metrics, summarize
from tests.support import fly

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def autonomous(built_fmus):
    return fly("autonomous")


def _normalised_tracking(result, channel):
    return [m.tracking_iae / abs(m.size) for m in channel_metrics(result, channel)]


def test_heading_bias_learns_the_thruster_mismatch(autonomous):
    assert autonomous["estimator_heading.c"][-1] == pytest.approx(0.5, abs=0.15)


def test_depth_estimator_identifies_the_thrust_map_and_the_buoyancy(autonomous):
    assert autonomous["estimator_depth.forward_setpoint_error"][-1] == pytest.approx(1.8,
                                                                                      abs=0.15)
    late = autonomous.time > autonomous.time[-1] - 20.0
    hold = float(np.mean(autonomous["plant.thrust_vertical_actual"][late]))
    assert autonomous["estimator_depth.c"][-1] == pytest.approx(-hold, abs=0.1)
    # The held command at constant depth is the delivered thrust plus the
    # 1.8 lbf dead band: near 2 lbf (Fig. 6.2's 2 lbf).
    assert np.mean(autonomous["plant.thrust_vertical_held"][late]) == pytest.approx(2.0, abs=0.3)


def late_depth_steps(result, start=200.0):
    """(start, size, settled in time, overshoot %) of every depth step after ``start``,
    on the true depth: band 5 % of the step, 5 s per ft (Section 3.2)."""
    steps = []
    for step in channel_metrics(result, "depth"):
        if step.start - 0.2 < start - 1e-9:
            continue
        limit = 5.0 * max(1.0, abs(step.size))
        in_time = step.settling_time is not None and step.settling_time <= limit + 1e-9
        steps.append((step.start, step.size, in_time, step.overshoot_percent))
    return steps


def test_every_depth_step_after_learning_meets_the_specification(autonomous):
    steps = late_depth_steps(autonomous)
    assert len(steps) == 4
    for start, size, in_time, overshoot in steps:
        assert in_time and overshoot <= 5.0, (start, size, overshoot)


def test_fbi_leaves_c_alone_on_a_vehicle_whose_buoyancy_is_constant(autonomous):
    # The filter identifies c with the map; FBI's windows on this vehicle cross
    # the dead band or the map is right, so no correction is due (before the
    # map, FBI fired 9 times and moved c between -1.2 and -2.0 lbf).
    assert autonomous["estimator_depth.buoyancy_identifications"][-1] == 0


@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_step_responses_improve_from_first_to_last(autonomous, channel):
    tracking = _normalised_tracking(autonomous, channel)
    assert len(tracking) >= 7
    assert tracking[-1] < tracking[0]
    # Depth, measured on seed 1: first 1.10, last three 0.93 with the pitch term the
    # mission turns on; 1.41 and 0.59 with eq. 2.2.2 alone. The heave-only model's
    # larger b2 gives smaller gains, so the depth follows the reference model more
    # loosely while meeting 5 s / 5 % more often (docs/beyond.md: the trade).
    assert np.mean(tracking[-3:]) < (0.9 if channel == "depth" else 0.6) * tracking[0]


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
    result = fly(scenario_file)
    heading = result["plant.heading"]
    turn = result.time >= 30.0
    # 170 -> -170 is 20 deg clockwise through 180: |heading| never drops towards 0.
    assert np.min(np.abs(heading[turn])) > 150.0
    assert np.mean(heading[result.time > 60.0]) == pytest.approx(-170.0, abs=3.0)
