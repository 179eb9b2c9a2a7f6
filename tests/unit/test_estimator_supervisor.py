"""Supervisor parts: reference model, safety net, excitation, Table 5.1 gate, FBI, timing."""

import math

import numpy as np
import pytest
from scipy import signal

from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.estimator.config import CORRUPTION_ESTIMATES
from seasquirt_fmus.estimator.excitation import SquareWaveExcitation
from seasquirt_fmus.estimator.fbi import FastBuoyancyIdentification
from seasquirt_fmus.estimator.gating import AdaptationGate, ResidualAverage
from seasquirt_fmus.estimator.reference_model import ReferenceModel
from seasquirt_fmus.estimator.safety_net import SafetyNet
from seasquirt_fmus.estimator.supervisor import (EstimatorConfig, EstimatorSupervisor,
                                                  THESIS_DEPTH_ESTIMATOR)
from tests.support import T


# -- reference model ------------------------------------------------------------------------

def test_reference_model_poles_dc_gain_and_step_match_scipy():
    model = ReferenceModel(0.7, 0.8, T)
    A = np.array([[1.0, T], [-model.beta, model.alpha]])
    B = np.array([[0.0], [model.beta]])
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A).real), [0.7, 0.8], atol=1e-12)
    dc = np.linalg.solve(np.eye(2) - A, B)
    np.testing.assert_allclose(dc.ravel(), [1.0, 0.0], atol=1e-12)  # unit DC gain, rest
    _, y, x = signal.dlsim((A, B, np.eye(2), np.zeros((2, 1)), T), np.ones(60))
    model.reset(0.0, 1.0)
    positions, rates = [model.position], [model.rate]
    for _ in range(59):
        model.advance(1.0)
        positions.append(model.position)
        rates.append(model.rate)
    np.testing.assert_allclose(positions, x[:, 0], atol=1e-12)
    np.testing.assert_allclose(rates, x[:, 1], atol=1e-12)
    # 1 ft step: within 5 % in about 5 s, no overshoot (two real poles)
    settle = np.nonzero(np.abs(np.asarray(positions) - 1.0) > 0.05)[0][-1] + 1
    print(f"reference model 1 ft step: 5 % settling {settle * T:.1f} s, max {max(positions):.4f}")
    assert 3.0 < settle * T < 6.0 and max(positions) <= 1.0


def test_reference_model_look_ahead_is_the_next_sample():
    model = ReferenceModel(0.7, 0.8, T)
    model.reset(2.0, 5.0)
    for reference in (5.0, 5.0, -1.0, 3.0):
        expected = (model.next_position, model.next_rate)
        model.advance(reference)
        assert (model.position, model.rate) == expected


def test_heading_reference_model_turns_the_short_way():
    model = ReferenceModel(0.7, 0.8, T, wrap_period=360.0)
    model.reset(170.0, -170.0)
    for _ in range(200):
        model.advance(-170.0)
    assert wrap_deg(model.position) == pytest.approx(-170.0, abs=1e-6)
    assert model.position == pytest.approx(190.0, abs=1e-6)  # went clockwise through 180


# -- safety net -------------------------------------------------------------------------------

def test_safety_net_hysteresis_and_minimum_hold():
    net = SafetyNet(1.0, release_fraction=0.5, min_hold=5)
    errors = [0.9, 1.01, 0.2, 0.2, 0.2, 0.2, 0.2, 0.9, 0.9, 0.6, 0.49, -1.2]
    states = [net.update(e) for e in errors]
    assert states == [False, True, True, True, True, True, False, False, False, False,
                      False, True]
    net2 = SafetyNet(1.0, 0.5, 0)
    assert [net2.update(e) for e in (1.5, 0.7, 0.4)] == [True, True, False]


# -- excitation ---------------------------------------------------------------------------------

def test_excitation_square_wave_periods_amplitude_zero_mean_and_seed():
    def sequence(seed, n=3000):
        rng = np.random.default_rng(seed)
        wave = SquareWaveExcitation(1.0, 1.0, 10.0, T)
        wave.start(rng)
        return np.array([wave.next(rng) for _ in range(n)])

    values = sequence(3)
    np.testing.assert_array_equal(values, sequence(3))
    assert not np.array_equal(values, sequence(4))
    assert set(np.unique(values)) == {-1.0, 1.0}
    edges = np.nonzero(np.diff(values))[0] + 1
    runs = np.diff(np.concatenate(([0], edges)))
    # each full period (+ then -) has equal halves and lies in [1, 10] s
    plus, minus = runs[0::2], runs[1::2]
    count = min(len(plus), len(minus))
    np.testing.assert_array_equal(plus[:count], minus[:count])
    periods = 2 * plus[:count] * T
    assert periods.min() >= 1.0 - T and periods.max() <= 10.0 + T
    assert abs(values[:edges[2 * count - 1]].mean()) < 1e-12  # whole cycles: zero mean
    print(f"excitation periods: {count} cycles, {periods.min():.1f}-{periods.max():.1f} s")


# -- Table 5.1 ----------------------------------------------------------------------------------

def test_gate_follows_table_5_1():
    rng = np.random.default_rng(0)
    gate = AdaptationGate(T, hold_time=2.0, average_time=1.0, residual_limit=0.05,
                          excitation=SquareWaveExcitation(1.0, 1.0, 2.0, T))
    log = []
    schedule = [(0.0, 0.0)] * 15 + [(1.0, 0.0)] * 15 + [(1.0, 0.2)] * 30 + [(1.0, 0.0)] * 30
    for n, (command, residual) in enumerate(schedule):
        log.append(gate.decide(n, command, residual, rng))
    adapt = [a for a, _, _ in log]
    exciting = [e for _, e, _ in log]
    # first sample counts as a change: adapt for t = 10 samples, then stop
    assert all(adapt[:10]) and not any(adapt[10:15])
    # command change at 15: adapt 10 samples, no excitation
    assert all(adapt[15:25]) and not any(exciting[:30]) and not any(adapt[25:30])
    # residual .2 from sample 30: the average over p = 5 samples is .04 at 30 and .08
    # at 31 > .05: adapt and excite from 31
    first = exciting.index(True)
    assert first == 31 and all(adapt[31:60]) and not adapt[30]
    # residual back to 0 at 60: the average is .04 < .05 at 63; excitation has
    # been on >= t (10 samples) so it stops there and adaptation with it
    stop = first + exciting[first:].index(False)
    assert stop == 63
    assert not any(adapt[stop:])
    # a command change ends excitation at once (Table 5.1, first column)
    gate2 = AdaptationGate(T, 2.0, 1.0, 0.05, SquareWaveExcitation(1.0, 1.0, 2.0, T))
    for n in range(40):
        result = gate2.decide(n, 0.0 if n < 30 else 1.0, 0.2, rng)
        if n == 29:
            assert result[1]
    assert result == (True, False, 0.0)


def test_residual_average_is_the_float_of_the_numpy_ring_it_replaced():
    # The ring became a list; the average must stay the float the numpy ring
    # gave (running sum, numpy's pairwise sum once per window), bit for bit:
    # the reference below is that implementation, numpy scalars and all.
    rng = np.random.default_rng(2)
    for window in (1, 3, 100, 129):
        average = ResidualAverage(window)
        ring, index, total, filled = np.zeros(window), 0, 0.0, 0
        for n, residual in enumerate(rng.standard_normal(700) * 10.0 ** rng.integers(-6, 3, 700)):
            if n % 251 == 250:
                average.clear()
                ring[:], index, total, filled = 0.0, 0, 0.0, 0
            residual = float(residual)
            old, ring[index] = ring[index], residual
            index = (index + 1) % window
            total = float(ring.sum()) if index == 0 else total + (residual - old)
            filled = min(filled + 1, window)
            mean = average.push(residual)
            assert mean == total / filled and average.filled == filled
            assert math.copysign(1.0, mean) == math.copysign(1.0, total)


def test_gate_excitation_disabled_still_adapts_on_large_residual():
    gate = AdaptationGate(T, 2.0, 1.0, 0.05, excitation_enabled=False)
    rng = np.random.default_rng(0)
    out = [gate.decide(n, 0.0, 0.1, rng) for n in range(30)]
    assert all(a for a, _, _ in out) and not any(e for _, e, _ in out)


def test_an_oscillation_the_signed_average_cancels_excites_only_with_the_rms_condition():
    """A residual of +-0.2 ft alternating every sample averages to 0 over p = 2 s
    (the table never adapts) while its RMS is 0.2 ft, above a 0.1 ft RMS limit."""
    def swing(n):
        return 0.2 if n % 2 else -0.2

    rng = np.random.default_rng(0)
    table = AdaptationGate(T, 2.0, 2.0, 0.05)
    with_rms = AdaptationGate(T, 2.0, 2.0, 0.05, rms_limit=0.1)
    quiet = AdaptationGate(T, 2.0, 2.0, 0.05, rms_limit=0.25)
    hold = range(1, 60)
    for gate in (table, with_rms, quiet):
        gate.decide(0, 1.0, 0.0, rng)
    first = int(round(2.0 / T))  # the table's t after the command change
    table_out = [table.decide(n, 1.0, swing(n), rng) for n in hold]
    rms_out = [with_rms.decide(n, 1.0, swing(n), rng) for n in hold]
    quiet_out = [quiet.decide(n, 1.0, swing(n), rng) for n in hold]
    assert not any(a or e for a, e, _ in table_out[first:])
    assert not any(a or e for a, e, _ in quiet_out[first:])  # RMS 0.2 ft < 0.25 ft
    assert with_rms.excitation_starts == 1 and rms_out[first][1]
    with pytest.raises(ValueError, match="RMS limit"):
        AdaptationGate(T, 2.0, 1.0, 0.05, rms_limit=-0.1)


def test_heading_gate_command_change_is_wrapped():
    gate = AdaptationGate(T, 2.0, 1.0, 0.9, wrap_period=360.0)
    rng = np.random.default_rng(0)
    gate.decide(0, 180.0, 0.0, rng)
    for n in range(1, 20):
        gate.decide(n, -180.0 if n % 2 else 180.0, 0.0, rng)  # the same heading
    assert gate.last_change == 0


# -- fast buoyancy identification ------------------------------------------------------------------

def test_fbi_average_stillness_and_minimum_change():
    fbi = FastBuoyancyIdentification(window=80, stillness_limit=0.5, min_change=0.2)
    for _ in range(79):
        fbi.push(0.7, 3.0, 0.0)
        assert fbi.check(3.0, 0.0, 0.0) is None or fbi.filled < 80
    fbi.push(0.7, 3.0, 0.0)
    assert fbi.check(3.0, 0.0, -0.6) is None  # change 0.1 lbf <= 0.2
    assert fbi.check(3.6, 0.0, 0.0) is None  # depth range 0.6 ft: not quiet
    assert fbi.check(3.0, 0.6, 0.0) is None  # rate changed 0.6 ft/s: not quiet
    assert fbi.check(3.0, 0.0, 0.0) == pytest.approx(-0.7)
    assert fbi.count == 1 and fbi.filled == 0  # window restarts after a correction


def test_fbi_average_equals_buoyancy_at_rest_on_the_reduced_model():
    from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
    # vehicle held still: thrust exactly balances c, so the average is -c
    d, w = 4.0, 0.0
    fbi = FastBuoyancyIdentification()
    for _ in range(80):
        u = -DEPTH_IDENTIFIED.c
        fbi.push(u, d, w)
        d, w = reduced_step(d, w, u, DEPTH_IDENTIFIED, T)
    assert fbi.check(d, w, 0.0) == pytest.approx(DEPTH_IDENTIFIED.c)


# -- the supervisor's timing and heading outputs --------------------------------------------------

def test_first_sample_initialises_from_the_measurement():
    sup = EstimatorSupervisor(EstimatorConfig())
    sup.sample(7.3, 0.0, 10.0)
    assert sup.state_estimate == 7.3 and sup.rate_estimate == 0.0 and sup.residual == 0.0
    assert sup.desired == 7.3 and sup.desired_rate == 0.0
    assert sup.desired_next == 7.3 and sup.desired_rate_next == pytest.approx(0.3 * 2.7)
    assert sup.adapting and not sup.exciting and not sup.safety_net_active
    assert sup.reference == 10.0
    sup.sample(7.3, 0.5, 10.0)
    assert sup.desired == 7.3 and sup.desired_rate == pytest.approx(0.81)


def test_heading_outputs_wrapped_estimate_continuous():
    config = EstimatorConfig(channel="heading", b1_initial=0.24, a1_initial=0.95,
                             a2_initial=-0.0073, b2_initial=2.4, c_initial=0.0)
    sup = EstimatorSupervisor(config)
    headings = [175.0, 178.0, -179.0, -176.0, -173.0, -170.0]
    for y in headings:
        sup.sample(y, 0.0, -170.0)
        assert -180.0 < sup.state_estimate <= 180.0
        assert -180.0 < sup.desired <= 180.0 and -180.0 < sup.desired_next <= 180.0
        assert abs(sup.residual) < 10.0  # never the 357 deg of an unwrapped difference
    assert sup.measurement_rate == pytest.approx(15.0)
    assert sup.identifier.position > 180.0  # internal estimate unwrapped
    assert sup.desired_rate > 0  # the reference model turns clockwise, the short way


def test_config_sentinels_and_validation():
    depth = EstimatorConfig().resolved()
    heading = EstimatorConfig(channel="heading").resolved()
    assert (depth.residual_limit, depth.safety_net_limit, depth.excitation_amplitude) == (0.05, 1.0, 1.0)
    assert heading.safety_net_limit == 18.0 and heading.excitation_amplitude == 10.0
    assert heading.residual_limit == pytest.approx(0.9) and heading.r == pytest.approx(3240.0)
    # depth: the thesis's Q (Section 4.1) with b1..b2 about / 3 and c / 10 (supervisor.py)
    assert (depth.q_b1, depth.q_a1, depth.q_a2, depth.q_b2, depth.q_c, depth.q_d, depth.q_w) == \
        (0.003, 0.3, 0.15, 0.03, 0.1, 1.0, 1.0)
    assert (depth.q_forward_error, heading.q_forward_error) == (10.0, 0.0)
    thesis = EstimatorConfig(**THESIS_DEPTH_ESTIMATOR).resolved()
    assert (thesis.q_b1, thesis.q_a1, thesis.q_a2, thesis.q_b2, thesis.q_c, thesis.q_d,
            thesis.q_w, thesis.q_forward_error) == (0.01, 1.0, 0.5, 0.1, 1.0, 1.0, 1.0, 0.0)
    for bad, match in ((dict(channel="roll"), "channel"), (dict(method="lms"), "method"),
                       (dict(r=0.0), "r"), (dict(nlms_mu=2.5), "nlms_mu"),
                       (dict(excitation_period_max=0.5), "excitation_period_max"),
                       (dict(q_a1=math.nan), "q_a1"), (dict(q_forward_error=-2.0), "q_forward"),
                       (dict(forward_setpoint_error_initial=9.0), "forward_setpoint"),
                       (dict(b2_floor_fraction=1.0), "b2_floor"),
                       (dict(fbi_thrust_spread_limit=0.0), "fbi_thrust_spread")):
        with pytest.raises(ValueError, match=match):
            EstimatorConfig(**bad).resolved()


@pytest.mark.parametrize("method", ["ekf", "rls", "nlms", "oem"])
@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_every_method_and_channel_runs_finite_with_the_output_conventions(method, channel):
    from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL, reduced_step
    plant = DEPTH_IDENTIFIED if channel == "depth" else HEADING_NOMINAL
    wrap = channel == "heading"
    sup = EstimatorSupervisor(EstimatorConfig(channel=channel, method=method))
    messages = sup.drain_messages()
    assert any("initial b2 = 0.0 is outside its bounds" in text for _, text in messages)
    d, w, u = (175.0 if wrap else 3.0), 0.0, 0.0
    rng = np.random.default_rng(1)
    for n in range(600):
        y = wrap_deg(d) if wrap else d
        command = (175.0 if (n // 75) % 2 else -175.0) if wrap else 3.0 + (n // 75) % 2
        sup.sample(y, u, command)
        values = [getattr(sup, name) for name in ("state_estimate", "rate_estimate", "b1", "a1",
                                                  "a2", "b2", "c", "desired", "desired_next",
                                                  "residual", "residual_average")]
        assert all(math.isfinite(v) for v in values)
        if method != "ekf":
            assert sup.state_estimate == pytest.approx(y, abs=1e-9)
        if wrap:
            assert -180.0 < sup.state_estimate <= 180.0 and -180.0 < sup.reference <= 180.0
        error = wrap_deg(sup.reference - y) if wrap else sup.reference - y
        gain = 0.15 if wrap else 4.0
        u = float(np.clip(gain * error - gain * 1.5 * sup.measurement_rate
                          + 0.1 * rng.standard_normal(), -5.0, 5.0))
        d, w = reduced_step(d, w, u, plant, 0.2)


# -- residual settle rule, corruption, FBI while frozen -------------------------------------------

def test_gate_settle_time_restarts_the_average_at_changes_and_needs_a_full_window():
    rng = np.random.default_rng(0)
    # t = 2 s (10 samples), p = 1 s (5 samples), settle 2 s (10 samples)
    gate = AdaptationGate(T, hold_time=2.0, average_time=1.0, residual_limit=0.05,
                          excitation=SquareWaveExcitation(1.0, 1.0, 2.0, T), settle_time=2.0)
    log = [gate.decide(n, 0.0, 1.0 if n < 10 else 0.0, rng) for n in range(30)]
    # residuals of the first 10 samples (the transient) never enter the average
    assert gate.average.mean == 0.0 and not any(e for _, e, _ in log)
    # a large residual after the settle time: counted from sample 10 + 10 = 20 (after the
    # change at 0, settle ends at 10); window full at 14 -> excitation when it exceeds
    gate2 = AdaptationGate(T, 2.0, 1.0, 0.05, SquareWaveExcitation(1.0, 1.0, 2.0, T),
                           settle_time=2.0)
    out = [gate2.decide(n, 0.0, 0.2, rng) for n in range(20)]
    first = [e for _, e, _ in out].index(True)
    assert first == 14  # samples 10..14 fill the 5-sample window
    # a command change clears the window; excitation ends at once
    assert gate2.decide(20, 1.0, 0.2, rng) == (True, False, 0.0)
    assert gate2.average.filled == 0


def test_gate_excitation_end_restarts_the_average():
    rng = np.random.default_rng(0)
    gate = AdaptationGate(T, 2.0, 1.0, 0.05, SquareWaveExcitation(1.0, 1.0, 2.0, T),
                          settle_time=2.0)
    residuals = [0.2] * 30 + [0.0] * 40
    out = [gate.decide(n, 0.0, r, rng) for n, r in enumerate(residuals)]
    exciting = [e for _, e, _ in out]
    stop = 14 + exciting[14:].index(False)
    assert stop >= 14 + 10  # kept at least t
    assert gate.settle_start == stop and not any(exciting[stop:])


def test_corruption_overwrites_estimates_and_resets_covariance_at_its_sample():
    config = EstimatorConfig(b1_initial=0.002, a1_initial=0.9, a2_initial=-0.2, b2_initial=0.02,
                             c_initial=-0.5, corruption_time=1.0)
    sup = EstimatorSupervisor(config)
    for n in range(8):
        sup.sample(3.0, 0.5, 3.0)
        if n == 4:
            assert sup.parameters != (0.0, 0.5, 0.0, 0.01, -1.0)
    assert sup.corruptions == 1
    # overwritten at sample 5 (t = 1 s), then the filter moved on with P = P0
    assert abs(sup.c - (-1.0)) < 0.2 and abs(sup.a1 - 0.5) < 0.1
    assert any("estimates corrupted" in text for _, text in sup.drain_messages())
    custom = EstimatorConfig(corruption_estimates=(0.001, 0.8, -0.1, 0.03, 0.5)).resolved()
    assert custom.corruption_parameters == (0.001, 0.8, -0.1, 0.03, 0.5)
    for bad in ((0.0, 0.5, 0.0, 0.01), (0.0, 0.5, 0.0, 0.01, math.nan)):
        with pytest.raises(ValueError, match="corruption_estimates"):
            EstimatorConfig(corruption_estimates=bad).resolved()
    # the FMU's text form: the same five numbers, or a message naming the parameter
    assert CORRUPTION_ESTIMATES.text_to_values("0.001, 0.8, -0.1, 0.03, 0.5") == {
        f"corruption_estimates[{j}]": v for j, v in enumerate((0.001, 0.8, -0.1, 0.03, 0.5), 1)}
    for bad in ("0 0.5 0 0.01", "a b c d e", "0 0.5 0 0.01 nan"):
        with pytest.raises(ValueError, match="corruption_estimates"):
            CORRUPTION_ESTIMATES.text_to_values(bad)
    with pytest.raises(ValueError, match="corruption_time"):
        EstimatorConfig(corruption_time=-2.0).resolved()
    with pytest.raises(ValueError, match="residual_source"):
        EstimatorConfig(residual_source="bias").resolved()


def test_residual_sources_and_settle_defaults():
    assert EstimatorConfig().resolved().residual_source == "tracking_output_error"
    assert EstimatorConfig().resolved().residual_settle_time == 20.0
    assert EstimatorConfig(residual_source="innovation").resolved().residual_settle_time == 0.0
    # tracking residual = measurement - desired at N (the reference model's look-ahead of N-1)
    sup = EstimatorSupervisor(EstimatorConfig(residual_source="tracking"))
    sup.sample(2.0, 0.0, 3.0)
    expected_desired = sup.desired_next
    sup.sample(2.1, 0.0, 3.0)
    assert sup.residual == pytest.approx(2.1 - expected_desired)
    assert sup.desired == pytest.approx(expected_desired)
    # innovation residual = the EKF's own
    sup2 = EstimatorSupervisor(EstimatorConfig(residual_source="innovation"))
    sup2.sample(2.0, 0.0, 3.0)
    sup2.sample(2.1, 0.0, 3.0)
    assert sup2.residual == pytest.approx(sup2.innovation) and sup2.residual == sup2.identifier.y


def test_fbi_while_frozen_uses_the_stricter_bound():
    fbi = FastBuoyancyIdentification(window=80, stillness_limit=0.5, min_change=0.2)
    for k in range(80):
        fbi.push(1.0, 3.0 + 0.1 * (k % 2), 0.0)  # 0.1 ft range
    assert fbi.check(3.0, 0.0, 0.0, stillness_limit=0.05) is None
    assert fbi.check(3.0, 0.0, 0.0) == pytest.approx(-1.0)
    depth = EstimatorConfig().resolved()
    assert (depth.fbi_stillness_limit, depth.fbi_frozen_stillness_limit) == (0.5, 0.15)
    assert depth.fbi_when_frozen and not depth.fbi_restarts_adaptation


def test_depth_commands_stay_inside_the_gauge_range():
    """A 65 ft command is limited to 59 ft (0-60 ft gauge, 1 ft margin), logged once."""
    sup = EstimatorSupervisor(EstimatorConfig())
    for _ in range(10):
        sup.sample(58.0, 0.0, 65.0)
        assert sup.reference == 59.0
    assert sum("outside the gauge's measurable 0-60" in text for _, text in sup.messages) == 1
    sup.sample(58.0, 0.0, -3.0)
    assert sup.reference == 0.0  # the surface: the gauge reads 0 above it
    unlimited = EstimatorSupervisor(EstimatorConfig(gauge_range=0.0))
    unlimited.sample(58.0, 0.0, 65.0)
    assert unlimited.reference == 65.0


def test_heading_commands_are_not_limited():
    sup = EstimatorSupervisor(EstimatorConfig(channel="heading"))
    sup.sample(100.0, 0.0, 170.0)
    assert sup.reference == 170.0
