"""Step-response metrics against closed-form responses."""

import math

import numpy as np
import pytest

from seasquirt.metrics import command_steps, step_metrics

DT = 0.2  # [s]


def _first_order(tau, t_end=60.0, t_step=10.0, size=1.0):
    time = np.arange(0.0, t_end, DT)
    command = np.where(time >= t_step, size, 0.0)
    output = np.where(time >= t_step, size * (1.0 - np.exp(-(time - t_step) / tau)), 0.0)
    return time, output, command


def test_first_order_settling_time_is_tau_ln20():
    time, output, command = _first_order(tau=2.0)
    (m,) = step_metrics(time, output, command)
    expected = 2.0 * math.log(20.0)  # |e^{-t/tau}| <= 0.05
    assert abs(m.settling_time - expected) <= DT
    assert m.overshoot_percent == 0.0
    assert abs(m.steady_state_error) < 1e-6
    # IAE of a first-order step response is tau * size (rectangle rule, O(DT) error)
    assert m.iae == pytest.approx(2.0, abs=DT)


def test_underdamped_overshoot_matches_closed_form():
    zeta, wn = 0.5, 1.0
    time = np.arange(0.0, 60.0, DT)
    command = np.ones_like(time)
    command[0] = 0.0
    t = time - DT
    wd = wn * math.sqrt(1 - zeta ** 2)
    output = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t))
    output[0] = 0.0
    (m,) = step_metrics(time, output, command)
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))  # 16.3 %
    assert m.overshoot_percent == pytest.approx(expected, abs=0.5)


def test_heading_steps_wrap():
    time = np.arange(0.0, 20.0, DT)
    command = np.where(time >= 5.0, -170.0, 170.0)
    steps = command_steps(time, command, angle=True)
    assert steps == [(25, 170.0, -170.0)]
    output = np.where(time >= 5.0, -170.0, 170.0)
    (m,) = step_metrics(time, output, command, angle=True)
    assert m.size == pytest.approx(20.0)
    assert m.settling_time == 0.0 and m.iae == 0.0


def test_never_settling_is_reported_as_none():
    time = np.arange(0.0, 20.0, DT)
    command = np.where(time >= 5.0, 1.0, 0.0)
    output = np.zeros_like(time)
    (m,) = step_metrics(time, output, command)
    assert m.settling_time is None
    assert m.steady_state_error == pytest.approx(-1.0)


# -- the learning study's specification ------------------------------------
from seasquirt.metrics import (LEARNING_COLUMNS, allowed_settling_time, envelope_exceedance,  # noqa: E402
                               late_std, learning_metrics, segment_columns,
                               segment_compliance, segment_metrics, spec_compliance)
from seasquirt.results import Result  # noqa: E402


def _first_order_steps(steps, taus, t_end, initial=0.0, angle=False):
    """Command and a first-order response (time constant per step) from ``initial``.

    ``steps`` is [(time, target)]: each step starts from wherever the output is.
    """
    time = np.round(np.arange(0.0, t_end, DT), 10)
    command = np.full_like(time, initial)
    output = np.full_like(time, initial)
    for (start, target), tau in zip(steps, taus):
        later = time >= start - 1e-9
        command[later] = target
        begin = output[np.argmax(later)]
        size = target - begin
        if angle:
            size = (size + 180.0) % 360.0 - 180.0
        response = begin + size * (1.0 - np.exp(-(time[later] - start) / tau))
        output[later] = response
    if angle:
        output = (output + 180.0) % 360.0 - 180.0
    return time, output, command


def test_allowed_settling_time_is_5_s_per_unit_and_never_less():
    assert allowed_settling_time(1.0) == 5.0
    assert allowed_settling_time(-0.5) == 5.0
    assert allowed_settling_time(2.0) == 10.0
    assert allowed_settling_time(45.0, unit=18.0) == pytest.approx(12.5)
    assert allowed_settling_time(9.0, unit=18.0) == 5.0


def test_first_order_steps_meet_the_spec_when_tau_ln20_is_within_5_s_per_ft():
    # tau ln 20 = 3.0 tau: tau 1.5 -> 4.5 s (a 1 ft step meets 5 s), tau 2 -> 6.0 s
    # (a 1 ft step fails; a 2 ft step, allowed 10 s, meets).
    steps = [(100.0, 6.0), (250.0, 5.0), (300.0, 7.0), (350.0, 6.0)]
    time, output, command = _first_order_steps(steps, [1.0, 2.0, 2.0, 1.5], 400.0, initial=5.0)
    compliance = spec_compliance(time, output, command)
    assert compliance.starts == [250.0, 300.0, 350.0]  # the 100 s step is before 200 s
    assert compliance.met == [False, True, True]
    assert compliance.steps == 3 and compliance.steps_met == 2
    assert compliance.all_met == 0.0
    assert compliance.sizes == [-1.0, 2.0, -1.0]
    assert compliance.steps_up_to(1.0) == (2, 1)  # the 1 ft steps: 250 s fails, 350 s meets
    assert compliance.learned_by == 300.0


def test_a_step_counts_only_if_the_sample_before_it_is_at_or_after_200_s():
    steps = [(200.0, 6.0), (240.2, 5.0)]
    time, output, command = _first_order_steps(steps, [1.0, 1.0], 300.0, initial=5.0)
    assert spec_compliance(time, output, command).starts == [240.2]
    time, output, command = _first_order_steps([(200.2, 6.0)], [1.0], 300.0, initial=5.0)
    assert spec_compliance(time, output, command).starts == [200.2]  # previous sample 200.0


def test_overshoot_above_5_percent_fails_even_when_settled():
    # Second-order step responses: overshoot exp(-zeta pi / sqrt(1 - zeta^2)),
    # 16.3 % at zeta 0.5 and 1.5 % at zeta 0.8 (wn 2 rad/s: both settle in 5 s).
    def response(zeta, wn=2.0, start=250.0):
        time = np.round(np.arange(0.0, 300.0, DT), 10)
        command = np.where(time >= start, 1.0, 0.0)
        t = np.clip(time - start, 0.0, None)
        wd = wn * math.sqrt(1 - zeta ** 2)
        y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2)
                                            * np.sin(wd * t))
        return time, np.where(time >= start, y, 0.0), command
    assert spec_compliance(*response(0.8)).met == [True]
    (m,) = step_metrics(*response(0.5))
    assert m.settling_time <= 5.0 and m.overshoot_percent > 15.0
    compliance = spec_compliance(*response(0.5))
    assert compliance.met == [False] and math.isnan(compliance.learned_by)


def test_never_settling_fails_and_no_late_step_gives_nan():
    time = np.round(np.arange(0.0, 300.0, DT), 10)
    command = np.where(time >= 250.0, 1.0, 0.0)
    compliance = spec_compliance(time, np.zeros_like(time), command)
    assert compliance.met == [False] and compliance.all_met == 0.0
    quiet = spec_compliance(time, np.zeros_like(time), np.zeros_like(time))
    assert quiet.steps == 0 and math.isnan(quiet.all_met) and math.isnan(quiet.learned_by)


def test_heading_steps_are_wrapped_and_allowed_5_s_per_18_deg():
    # 170 -> -154 deg is a 36 deg clockwise turn: allowed 10 s. tau 3 s settles in
    # 3 ln 20 = 9.0 s: meets. The 18 deg turn back with the same tau fails (5 s).
    steps = [(250.0, -154.0), (300.0, -172.0)]
    time, output, command = _first_order_steps(steps, [3.0, 3.0], 350.0, initial=170.0,
                                               angle=True)
    compliance = spec_compliance(time, output, command, angle=True, unit=18.0)
    assert compliance.met == [True, False]


def test_envelope_exceedance_is_the_excess_over_the_limit_floored_at_zero():
    desired = np.linspace(5.0, 6.0, 50)
    output = desired.copy()
    output[20] += 1.3
    assert envelope_exceedance(output, desired, 1.0) == pytest.approx(0.3)
    assert envelope_exceedance(desired + 0.5, desired, 1.0) == 0.0
    # 179 deg against -179 deg desired is 2 deg apart, not 358.
    assert envelope_exceedance([179.0], [-179.0], 18.0, angle=True) == 0.0
    assert envelope_exceedance([179.0], [-161.0], 18.0, angle=True) == pytest.approx(2.0)


def test_late_std_counts_only_samples_from_200_s():
    time = np.round(np.arange(0.0, 300.0, DT), 10)
    signal = 100.0 * np.sin(time)  # large before 200 s: must not count
    signal[time >= 200.0] = 2.0 + 0.5 * (-1.0) ** np.arange(np.count_nonzero(time >= 200.0))
    assert late_std(time, signal) == pytest.approx(0.5)
    assert math.isnan(late_std(time, signal, after=400.0))


def test_learning_metrics_on_a_recorded_mission():
    steps = [(250.0, 6.0), (300.0, 5.0)]
    time, depth, depth_command = _first_order_steps(steps, [1.0, 1.0], 350.0, initial=5.0)
    heading = np.zeros_like(time)
    desired = depth.copy()
    desired[10] -= 1.2  # the only envelope excursion: 0.2 ft past the 1 ft limit
    held = np.where(time >= 200.0, 2.0 + 0.3 * (-1.0) ** np.arange(time.size), 9.0)
    columns = {"plant.depth": depth, "mission.depth_command": depth_command,
               "estimator_depth.desired": desired, "plant.heading": heading,
               "mission.heading_command": heading, "estimator_heading.desired": heading,
               "plant.thrust_vertical_held": held, "plant.thrust_vertical_actual": held - 1.0,
               "estimator_depth.c": np.linspace(0.0, -0.3, time.size),
               "estimator_depth.forward_setpoint_error": np.linspace(0.0, 1.7, time.size)}
    result = Result(time, list(columns), [""] * len(columns), np.column_stack(list(columns.values())))
    row = learning_metrics(result)
    assert list(row) == list(LEARNING_COLUMNS)
    assert row["depth.late_steps"] == 2 and row["depth.late_steps_in_spec"] == 2
    assert row["depth.late_all_in_spec"] == 1.0 and row["depth.learned_by"] == 250.0
    assert row["depth.late_unit_steps"] == 2 and row["depth.late_unit_steps_in_spec"] == 2
    assert row["depth.envelope_exceedance"] == pytest.approx(0.2)
    assert row["heading.late_steps"] == 0 and math.isnan(row["heading.learned_by"])
    assert row["heading.envelope_exceedance"] == 0.0
    assert row["depth.thrust_held_std_late"] == pytest.approx(0.3)
    assert row["depth.thrust_actual_std_late"] == pytest.approx(0.3)
    # In the holds (200-250 s; 260.2-299.8 s and 310.2-349.8 s, 199 samples each) the
    # 0.3 lbf alternation around each hold's mean; an odd count shifts the mean by 0.3/199.
    odd = 0.3 * math.sqrt(1.0 - 1.0 / 199 ** 2)
    assert row["depth.thrust_actual_std_holds"] == pytest.approx(
        math.sqrt((250 * 0.3 ** 2 + 2 * 199 * odd ** 2) / 648), abs=1e-12)
    assert row["estimator_depth.final_c"] == pytest.approx(-0.3)
    assert row["estimator_depth.final_forward_setpoint_error"] == pytest.approx(1.7)
    assert learning_metrics(result, {"depth": 1.5})["depth.envelope_exceedance"] == 0.0


def test_segment_metrics_restart_the_late_rule_in_each_segment():
    # Two 400 s segments. Segment 1: an early step (100 s) and a late one (250 s,
    # tau 1 s: 3.0 s to 5 %). Segment 2: a step 50 s into it (early there, late by
    # the whole run's rule), then 650 s (tau 1 s, in spec) and 700 s (tau 4 s:
    # 4 ln 20 = 12.0 s > 5 s, out of spec).
    steps = [(100.0, 6.0), (250.0, 5.0), (450.0, 6.0), (650.0, 5.0), (700.0, 6.0)]
    time, depth, command = _first_order_steps(steps, [1.0, 1.0, 1.0, 1.0, 4.0], 800.0,
                                              initial=5.0)
    heading = np.zeros_like(time)
    columns = {"plant.depth": depth, "mission.depth_command": command,
               "plant.heading": heading, "mission.heading_command": heading}
    result = Result(time, list(columns), [""] * len(columns), np.column_stack(list(columns.values())))
    segments = segment_compliance(result, 400.0)
    assert len(segments) == 2
    assert segments[0]["depth"].starts == [250.0] and segments[0]["depth"].met == [True]
    assert segments[1]["depth"].starts == [650.0, 700.0]
    assert segments[1]["depth"].met == [True, False]
    row = segment_metrics(result, 400.0, count=3)
    assert list(row) == list(segment_columns(3))
    assert (row["segment1.depth.late_steps"], row["segment1.depth.late_steps_in_spec"]) == (1, 1)
    assert (row["segment2.depth.late_steps"], row["segment2.depth.late_steps_in_spec"]) == (2, 1)
    assert row["segment2.heading.late_steps"] == 0
    assert math.isnan(row["segment3.depth.late_steps"])  # the run ends before segment 3
    # the whole run's rule counts the 450 s step too
    assert spec_compliance(time, depth, command).starts == [250.0, 450.0, 650.0, 700.0]
    with pytest.raises(ValueError, match="segment length"):
        segment_compliance(result, 0.0)
