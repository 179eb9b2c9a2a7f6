"""The built-in fault scenarios (orchestrator/scenarios/fault-*.toml), with asserted outcomes.

Each scenario is the autonomous mission (``extends = "autonomous"``) with one
fault; every run here is cut to 200 s (over-range: 240 s). Common to all: the
run completes, no recorded output is NaN or inf, and before the fault starts
the rows are bit-identical to the nominal mission's (the fault injector passes
values through exactly and adds no delay).

Margin on the safety net: the depth net engages at |depth - desired| > 1 ft
(estimator ``safety_net_limit``); the robust law then has to stop a vehicle
moving at up to ~0.5 ft/s with at most 5 lbf minus the trim thrust (~2 lbf),
i.e. ~3 lbf on ~5 slug (mass plus heave added mass): about 0.6 ft/s^2, a
stopping distance w^2 / 2a of ~0.2 ft, plus one sample of motion and the
thruster dead zone. We allow 0.5 ft: |depth - desired| <= 1.5 ft wherever the
vehicle can physically follow. For the 2 lbf buoyancy jump the margin is 1 ft
(the jump takes 40 % of the thrust authority until FBI corrects c).
"""

import math

import numpy as np
import pytest

from seasquirt.scenario import builtin_scenarios
from tests.support import copy_built_fmus, fly

pytestmark = pytest.mark.integration

STOP = 200.0  # [s] every run here
DEPTH_LIMIT = 1.0  # [ft] estimator safety_net_limit (depth default)
DEPTH_MARGIN = 0.5  # [ft] see the module docstring
HEADING_LIMIT = 18.0  # [deg] estimator safety_net_limit (heading default)
HEADING_MARGIN = 6.0  # [deg] nominal heading steps already reach 16.7 deg (desired poles .7/.8)


def _run(fmu_dir, name, stop=STOP, **overrides):
    return fly(name, stop_time=stop, overrides=overrides, fmu_dir=fmu_dir, finite=True)


@pytest.fixture(scope="module")
def fmu_dir(built_fmus, tmp_path_factory):
    """Every run of this module uses the same build even if build/fmus is rebuilt meanwhile."""
    return copy_built_fmus(built_fmus, tmp_path_factory.mktemp("fmus"))


@pytest.fixture(scope="module")
def nominal(fmu_dir):
    return _run(fmu_dir, "autonomous")


@pytest.fixture(scope="module")
def runs(fmu_dir):
    cache = {}

    def get(name, **overrides):
        key = (name, tuple(sorted(overrides.items())))
        if key not in cache:
            cache[key] = _run(fmu_dir, name,
                              240.0 if name == "fault-depth-over-range" else STOP, **overrides)
        return cache[key]
    return get


def _window(result, start, end=math.inf):
    return (result.time >= start - 1e-9) & (result.time < end - 1e-9)


def _depth_error(result):
    return np.abs(result["plant.depth"] - result["estimator_depth.desired"])


def _heading_error(result, column="estimator_heading.desired"):
    return np.abs((result["plant.heading"] - result[column] + 180.0) % 360.0 - 180.0)


def _same_prefix(result, nominal, until):
    rows = _window(nominal, 0.0, until)
    for column in ("plant.depth", "plant.heading", "estimator_depth.state_estimate",
                   "estimator_heading.state_estimate", "controller_depth.control",
                   "controller_heading.control"):
        np.testing.assert_array_equal(result[column][rows], nominal[column][rows],
                                      err_msg=f"{column} differs before the fault")


def test_every_fault_scenario_is_built_in_and_extends_autonomous():
    names = {n for n in builtin_scenarios() if n.startswith("fault-")}
    assert names >= {"fault-depth-dropout", "fault-depth-stuck", "fault-thruster-failed",
                     "fault-thruster-stuck", "fault-buoyancy-jump", "fault-compass-noise",
                     "fault-depth-over-range", "fault-corrupted-estimates",
                     "fault-corrupted-b2-link", "fault-compass-dropout"}
    for name in names:
        text = builtin_scenarios()[name].read_text()
        assert 'extends = "autonomous"' in text, name


def test_depth_dropout_holds_the_reading_and_the_net_recovers(runs, nominal):
    result = runs("fault-depth-dropout")
    _same_prefix(result, nominal, 60.0)
    window = _window(result, 60.0, 75.0)
    np.testing.assert_array_equal(result["faults_depth.fault_active"], window.astype(float))
    held = result["faults_depth.signal_out"][window]
    assert np.all(held == held[0]), "the dropout must hold one reading"
    assert held[0] == result["plant.depth_measured"][_window(result, 59.8, 60.0)][0]
    # Blind for 15 s the vehicle drifts (0.7 to 3.1 ft with this session's estimator
    # builds), but near trim it cannot run away ...
    assert _depth_error(result)[window].max() < 5.0
    # ... and within 10 s of the gauge coming back the loop is within limit + margin.
    after = _window(result, 85.0)
    assert _depth_error(result)[after].max() <= DEPTH_LIMIT + DEPTH_MARGIN


def test_depth_stuck_reading_is_frozen_and_the_loop_is_not_lost(runs, nominal):
    result = runs("fault-depth-stuck")
    _same_prefix(result, nominal, 75.0)
    window = _window(result, 75.0, 95.0)
    frozen = result["faults_depth.signal_out"][window]
    assert np.all(frozen == frozen[0])
    # The vehicle never runs away: within 5 ft of the desired depth, and it
    # never leaves the water by more than a wave-top (depth > -0.5 ft).
    assert _depth_error(result).max() < 5.0
    assert result["plant.depth"].min() > -0.5


def test_depth_stuck_estimator_recovers_after_the_fault(runs):
    result = runs("fault-depth-stuck")
    late = _window(result, 125.0)
    estimate_error = np.abs(result["estimator_depth.state_estimate"] - result["plant.depth"])
    assert estimate_error[late].max() < 0.5
    assert _depth_error(result)[late].max() <= DEPTH_LIMIT + DEPTH_MARGIN


def test_thruster_failure_delivers_nothing_and_the_net_recovers(runs, nominal):
    result = runs("fault-thruster-failed")
    _same_prefix(result, nominal, 60.0)
    # The plant rows record the thrust held over the previous step: (60, 90].
    failed = _window(result, 60.2, 90.2)
    assert np.all(result["plant.thrust_vertical_held"][failed] == 0.0)
    assert np.abs(result["plant.thrust_vertical_actual"][failed]).max() <= 1e-12
    # Positively buoyant (0.25 lbf) and unpowered, the vehicle rises ...
    depth = result["plant.depth"]
    assert depth[_window(result, 89.0, 90.0)].max() < depth[_window(result, 60.0, 61.0)].min()
    # ... and 10 s after the thruster returns the loop is within limit + margin.
    assert _depth_error(result)[_window(result, 100.0)].max() <= DEPTH_LIMIT + DEPTH_MARGIN


def test_thruster_stuck_holds_its_command_and_the_net_recovers(runs, nominal):
    result = runs("fault-thruster-stuck")
    _same_prefix(result, nominal, 75.0)
    stuck = _window(result, 75.2, 95.2)
    held = result["plant.thrust_vertical_held"][stuck]
    assert np.all(held == held[0])
    # The 80 s command 6 -> 4 ft cannot be followed while stuck; 20 s after the
    # thruster frees the loop is within limit + margin.
    assert _depth_error(result)[_window(result, 115.0)].max() <= DEPTH_LIMIT + DEPTH_MARGIN


def test_buoyancy_jump_is_held_and_the_trim_thrust_absorbs_2_lbf(runs, nominal):
    result = runs("fault-buoyancy-jump")
    _same_prefix(result, nominal, 100.0)
    # The vehicle physically can hold depth (2 lbf < 5 lbf): limit + 1 ft everywhere.
    assert _depth_error(result).max() <= DEPTH_LIMIT + 1.0
    # Steady thrust at 6 ft before (40-50 s) and after (150-200 s): 2 lbf more upward
    # (negative) thrust carries the 2 lbf of lost buoyancy, within 0.5 lbf (pitch, speed).
    thrust = result["plant.thrust_vertical_actual"]
    change = thrust[_window(result, 150.0)].mean() - thrust[_window(result, 40.0, 50.0)].mean()
    assert change == pytest.approx(-2.0, abs=0.5)
    # The estimator's bias c = W - B (lbf) moved up by about the jump.
    c = result["estimator_depth.c"]
    assert c[-1] - c[_window(result, 99.0, 100.0)][-1] > 1.0


def test_compass_noise_burst_is_survived(runs, nominal):
    result = runs("fault-compass-noise")
    _same_prefix(result, nominal, 60.0)
    burst = _window(result, 60.0, 80.0)
    noise = (result["faults_heading.signal_out"] - result["plant.heading_measured"] + 180.0) \
        % 360.0 - 180.0
    assert 3.0 < np.std(noise[burst]) < 7.0  # 5 deg standard deviation requested
    assert np.all(noise[~burst] == 0.0)
    assert np.all(np.abs(result["faults_heading.signal_out"]) <= 180.0)
    late = _window(result, 100.0)
    estimate_error = _heading_error(result, "estimator_heading.state_estimate")
    assert estimate_error[late].max() < 2.0, "the heading filter must recover after the burst"
    # The rest of the 45 deg hold after the burst (up to the 110 s step to -45 deg).
    hold = _window(result, 90.0, 110.0)
    assert _heading_error(result)[hold].max() <= HEADING_LIMIT + HEADING_MARGIN
    assert _depth_error(result).max() <= DEPTH_LIMIT + DEPTH_MARGIN


def test_compass_noise_burst_heading_stays_within_the_net_on_the_next_step(runs):
    result = runs("fault-compass-noise")
    assert _heading_error(result)[_window(result, 90.0)].max() <= HEADING_LIMIT + HEADING_MARGIN


def test_compass_noise_burst_of_10_deg_is_survived(runs):
    result = runs("fault-compass-noise", **{"faults_heading.noise_std": 10.0})
    estimate_error = _heading_error(result, "estimator_heading.state_estimate")
    assert estimate_error[_window(result, 110.0)].max() < 2.0


def test_compass_dropout_through_a_turn_is_flown_on_the_gyro(runs):
    # the yaw-rate gyro's case: the compass holds 45 deg from 108 to 123 s while the
    # mission turns to -45 deg at 110 s; the gyro-aided heading carries the turn
    result = runs("fault-compass-dropout")
    window = _window(result, 108.0, 123.0)
    held = result["faults_heading.signal_out"][window]
    assert np.all(held == held[0])
    estimate_error = _heading_error(result, "estimator_heading.state_estimate")
    assert estimate_error[_window(result, 1.0)].max() < 4.0  # 3.3 deg measured, at 130 s
    turn = _window(result, 110.0, 170.0)
    assert _heading_error(result)[turn].max() <= HEADING_LIMIT + HEADING_MARGIN
    assert not result["estimator_heading.safety_net_active"][turn].any()
    assert np.all(_heading_error(result, "mission.heading_command")[_window(result, 120.0, 170.0)]
                  < 3.0), "the turn to -45 deg is flown and held"


def test_compass_dropout_without_the_gyro_loses_the_heading(runs):
    # the thesis's estimator reads the held compass as "no turn": what the gyro is for
    result = runs("fault-compass-dropout", **{"estimator_heading.gyro_noise": 0.0})
    estimate_error = _heading_error(result, "estimator_heading.state_estimate")
    assert estimate_error[_window(result, 108.0, 123.0)].max() > 90.0


def test_depth_beyond_the_gauge_reads_full_scale(runs):
    # With the estimator's gauge rule off, the loop drives on past 60 ft: the
    # gauge pins at its full scale and the safety net engages.
    result = runs("fault-depth-over-range", **{"estimator_depth.gauge_range": 0.0})
    measured, depth = result["plant.depth_measured"], result["plant.depth"]
    assert measured.max() == 60.0 and measured.min() >= 0.0
    beyond = depth > 60.0 + 60.0 / 1023.0
    assert beyond.any()
    assert np.all(measured[beyond] == 60.0), "a deeper vehicle reads the full scale"
    # The supervisor sees the error stay at desired - 60 ft > 1 ft: the net engages.
    assert result["estimator_depth.safety_net_active"][beyond].mean() > 0.9


def test_depth_beyond_the_gauge_does_not_run_away(runs):
    # The estimator limits the 65 ft command to 59 ft, what the 0-60 ft gauge can
    # measure with a 1 ft margin (without the rule the vehicle reached ~126 ft).
    result = runs("fault-depth-over-range")
    # The 55 -> 59 ft step overshoots by about 1 ft, briefly to the full scale.
    assert result["plant.depth"].max() < 61.0
    assert np.all(result["estimator_depth.reference"] <= 59.0 + 1e-12)
    held = _window(result, 100.0) & (result.time < 150.0)
    assert abs(np.mean(result["plant.depth"][held]) - 59.0) < 0.3


def test_corrupted_estimates_are_overwritten_and_the_net_holds(runs, nominal, fmu_dir):
    from fmpy import read_model_description
    variables = {v.name for v in read_model_description(
        str(fmu_dir / "SeaSquirtEstimator.fmu")).modelVariables}
    if "corruption_time" not in variables:
        pytest.skip("the estimator FMU has no corruption_time parameter yet (owner estimator)")
    result = runs("fault-corrupted-estimates")
    _same_prefix(result, nominal, 100.0)
    at = np.flatnonzero(_window(result, 100.0))[0]
    corrupted = [result[f"estimator_depth.{k}"][at] for k in ("b1", "a1", "a2", "b2", "c")]
    assert corrupted == [0.0, 0.5, 0.0, 0.01, -1.0]
    assert _depth_error(result)[_window(result, 100.0)].max() <= DEPTH_LIMIT + DEPTH_MARGIN
    # Re-identified: a1 back near the vehicle's (0.8-0.99), b2 above the 0.002 floor of use.
    assert 0.8 < result["estimator_depth.a1"][-1] < 0.99
    assert result["estimator_depth.b2"][-1] > 0.002


def test_corrupted_b2_on_the_link_is_caught_by_the_net(runs, nominal):
    result = runs("fault-corrupted-b2-link")
    _same_prefix(result, nominal, 60.0)
    window = _window(result, 60.0, 120.0)
    assert np.all(result["faults_b2.signal_out"][window] == 0.5)
    assert result["estimator_depth.safety_net_active"][window].any()
    assert _depth_error(result).max() <= DEPTH_LIMIT + DEPTH_MARGIN
