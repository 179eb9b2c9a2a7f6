"""The estimator's EKF (plain floats, ekf.py) against its oracle, the numpy EKF (tests/oracles).

Recorded missions: the supervisor's inputs (measurement, control, command per
sample) are recorded from closed loops, then replayed through two supervisors,
one with ``filter_class=NumpyExtendedKalmanFilter`` and one with the estimator's own, and
every output, the state and P are compared at every sample. The replay is open loop (both
see the same inputs), so the comparison measures the filters, not a feedback loop's
sensitivity.

Tolerance ``TOLERANCE`` = 1e-12: outputs and x entries |a - b| <= 1e-12 max(1, |a|)
(absolute below 1, relative above); P |a - b| <= 1e-12 max|P| (relative to the
matrix's largest entry, since its cross terms pass through zero). Booleans,
counters and the logged messages are equal. Measured differences are printed
(run with -s): about 1e-14 (readme, "Float EKF").

Records: the reduced-model loop of test_estimator_closed_loop (depth with e_f
identified, Table 5.1 gating on, FBI; bias_when_frozen; a Section 6.2.2
corruption; heading across +-180 deg; heading with a 10 deg compass-noise
burst that trips the divergence guard) and, marked integration, the six-dof
``autonomous`` and ``fault-compass-noise`` missions through the built FMUs.
"""

import math
import pickle

import numpy as np
import pytest

from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.common.ports import ESTIMATOR_OUTPUTS
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, ReducedParameters
from seasquirt_fmus.estimator.ekf import ExtendedKalmanFilter
from seasquirt_fmus.estimator.ekf_model import THESIS_Q_DEPTH, THESIS_R_DEPTH
from seasquirt_fmus.estimator.guards import DEPTH_BOUNDS
from seasquirt_fmus.estimator.supervisor import (CHANNEL_DEFAULTS, EstimatorConfig,
                                                  EstimatorSupervisor)

from tests.oracles.ekf_numpy import NumpyExtendedKalmanFilter

from .test_estimator_closed_loop import Loop, random_square
from tests.support import T

TOLERANCE = 1e-12
HEADING_PLANT = ReducedParameters(b1=0.24, a1=0.95, a2=-0.0073, b2=2.4, c=0.5)
FILTER_OUTPUTS = ("state_estimate", "rate_estimate", "b1", "a1", "a2", "b2", "c",
                  "forward_setpoint_error")
DEPTH_PLANT_WITH_BUOYANCY = ReducedParameters(*DEPTH_IDENTIFIED.as_tuple()[:4], c=-2.05)


class _Recorder:
    """Wraps a supervisor: records the (measurement, control, command) of every sample."""

    def __init__(self, supervisor, measurement_filter=None):
        self._supervisor = supervisor
        self._filter = measurement_filter
        self.rows = []

    def sample(self, measurement, control, command):
        if self._filter is not None:
            measurement = self._filter(len(self.rows), measurement)
        self.rows.append((float(measurement), float(control), float(command)))
        self._supervisor.sample(measurement, control, command)

    def __getattr__(self, name):
        return getattr(self._supervisor, name)


def record_reduced(config, commands, plant=DEPTH_IDENTIFIED, measurement_filter=None,
                   **loop_kwargs):
    """The inputs of the numpy supervisor in the adaptive closed loop on the reduced model."""
    recorder = _Recorder(EstimatorSupervisor(config, filter_class=NumpyExtendedKalmanFilter),
                         measurement_filter)
    Loop(recorder, plant=plant, **loop_kwargs).run(commands)
    return recorder.rows


def replay(config, rows, tolerance=TOLERANCE):
    """Both supervisors over ``rows``; asserts the match every sample, returns the worst differences."""
    oracle = EstimatorSupervisor(config, filter_class=NumpyExtendedKalmanFilter)
    tested = EstimatorSupervisor(config)
    assert isinstance(tested.identifier, ExtendedKalmanFilter)
    worst = {"outputs_abs": 0.0, "outputs_scaled": 0.0, "x_scaled": 0.0, "P_rel": 0.0}
    for n, row in enumerate(rows):
        oracle.sample(*row)
        tested.sample(*row)
        for port in ESTIMATOR_OUTPUTS:
            a, b = getattr(oracle, port.name), getattr(tested, port.name)
            if isinstance(a, (bool, int, np.bool_)) and not isinstance(a, float):
                assert a == b, (n, port.name, a, b)
                continue
            if port.name in FILTER_OUTPUTS:  # no numpy scalars leave the float filter
                assert type(b) is float, (port.name, type(b))
            diff = abs(a - b)
            worst["outputs_abs"] = max(worst["outputs_abs"], diff)
            worst["outputs_scaled"] = max(worst["outputs_scaled"], diff / max(1.0, abs(a)))
            assert diff <= tolerance * max(1.0, abs(a)), (n, port.name, a, b)
        xa, xb = oracle.identifier.x, np.array(tested.identifier.x)
        assert np.all(np.abs(xa - xb) <= tolerance * np.maximum(1.0, np.abs(xa))), (n, xa, xb)
        worst["x_scaled"] = max(worst["x_scaled"],
                                float(np.max(np.abs(xa - xb) / np.maximum(1.0, np.abs(xa)))))
        Pa, Pb = oracle.identifier.P, tested.identifier.P
        scale = float(np.max(np.abs(Pa)))
        assert np.max(np.abs(Pa - Pb)) <= tolerance * scale, (n, Pa - Pb)
        worst["P_rel"] = max(worst["P_rel"], float(np.max(np.abs(Pa - Pb))) / scale)
        assert oracle.drain_messages() == tested.drain_messages(), n
    assert oracle.identifier.events.counts == tested.identifier.events.counts
    return worst, oracle.identifier.events.counts


def _report(name, worst, counts):
    print(f"{name}: outputs max |a - b| {worst['outputs_abs']:.2e}, max |a - b| / max(1, |a|) "
          f"{worst['outputs_scaled']:.2e}; x {worst['x_scaled']:.2e}; max |P diff| / max|P| "
          f"{worst['P_rel']:.2e}; events {counts}")


def _depth_commands(seed=11, samples=3000):
    return random_square(seed, samples, 100, 400, amplitude=1.5, offset=5.0)


# -- recorded missions on the reduced model ----------------------------------------------------

def test_depth_with_forward_error_identified_gating_and_fbi():
    config = EstimatorConfig()  # depth defaults: e_f identified, Table 5.1, FBI
    assert CHANNEL_DEFAULTS["depth"]["q_forward_error"] > 0
    rows = record_reduced(config, _depth_commands(), plant=DEPTH_PLANT_WITH_BUOYANCY,
                          noise=0.02, position=5.0)
    worst, counts = replay(config, rows)
    _report("depth e_f", worst, counts)
    sup = EstimatorSupervisor(config)
    assert sup.identifier.n == 8


def test_depth_frozen_with_bias_when_frozen():
    config = EstimatorConfig(bias_when_frozen=True)
    rows = record_reduced(config, _depth_commands(12), plant=DEPTH_PLANT_WITH_BUOYANCY,
                          noise=0.02, position=5.0)
    oracle = EstimatorSupervisor(config, filter_class=NumpyExtendedKalmanFilter)
    frozen = 0
    for row in rows:
        oracle.sample(*row)
        frozen += not oracle.adapting
    assert frozen > 500  # the record does exercise the frozen (gated) mode
    worst, counts = replay(config, rows)
    _report("depth bias_when_frozen", worst, counts)


def test_depth_corruption_resets_covariance():
    config = EstimatorConfig(corruption_time=250.0)
    rows = record_reduced(config, _depth_commands(13), plant=DEPTH_PLANT_WITH_BUOYANCY,
                          noise=0.02, position=5.0)
    worst, counts = replay(config, rows)
    _report("depth corruption", worst, counts)
    assert counts.get("covariance_reset", 0) >= 1


def test_heading_across_the_wrap():
    config = EstimatorConfig(channel="heading")
    commands = np.array([wrap_deg(180.0 + x) for x in random_square(5, 2500, 25, 150, 15.0)])
    rows = record_reduced(config, commands, plant=HEADING_PLANT, quantum=0.1, position=170.0,
                          pd_gains=(0.15, 0.25), wrap=True)
    assert sum(abs(b[0] - a[0]) > 180.0 for a, b in zip(rows, rows[1:])) >= 10
    worst, counts = replay(config, rows)
    _report("heading wrap", worst, counts)


def oracle_sensitivity(config, rows, seed=0):
    """How far the oracle moves from itself under one-ulp changes of P at every sample.

    Inside a burst of bad measurements the filter amplifies round-off (the
    rate estimate and P grow through F's a2 |w| terms), so a difference of
    order 1e-12 there says nothing about the arithmetic. This reruns the
    oracle with every entry of P scaled by (1 +- 2^-52) (random signs,
    symmetric) after every sample, the size of the float filter's round-off
    differences, and returns the largest scaled deviation of x: the scale
    against which the float filter is judged in the burst records.
    """
    rng = np.random.default_rng(seed)
    reference = EstimatorSupervisor(config, filter_class=NumpyExtendedKalmanFilter)
    perturbed = EstimatorSupervisor(config, filter_class=NumpyExtendedKalmanFilter)
    n_states = reference.identifier.n
    worst = 0.0
    for row in rows:
        reference.sample(*row)
        perturbed.sample(*row)
        signs = np.triu(rng.choice([-1.0, 1.0], size=(n_states, n_states)))
        perturbed.identifier.P *= 1.0 + 2.0 ** -52 * (signs + np.triu(signs, 1).T)
        xa, xb = reference.identifier.x, perturbed.identifier.x
        worst = max(worst, float(np.max(np.abs(xa - xb) / np.maximum(1.0, np.abs(xa)))))
    return worst


def _burst_record(config, commands, amplitude, plant, **loop_kwargs):
    rng = np.random.default_rng(3)
    wrap = config.channel == "heading"

    def burst(n, measurement):
        if BURST[0] <= n < BURST[1]:
            measurement += amplitude * rng.standard_normal()
            return wrap_deg(measurement) if wrap else measurement
        return measurement

    return record_reduced(config, commands, plant=plant, measurement_filter=burst, **loop_kwargs)


BURST = (300, 400)  # samples: 20 s of bad measurements


@pytest.mark.parametrize("amplitude", [60.0, 120.0])
def test_heading_compass_burst(amplitude):
    """A compass-noise burst (fault-compass-noise's kind, larger) drives w to the rate limit."""
    config = EstimatorConfig(channel="heading")
    commands = np.array([wrap_deg(x) for x in random_square(6, 1500, 50, 200, 30.0)])
    rows = _burst_record(config, commands, amplitude, HEADING_PLANT, quantum=0.1,
                         pd_gains=(0.15, 0.25), wrap=True)
    sensitivity = oracle_sensitivity(config, rows)
    tolerance = max(TOLERANCE, 10.0 * sensitivity)
    worst, counts = replay(config, rows, tolerance)
    _report(f"heading burst {amplitude:g} deg (oracle's round-off sensitivity {sensitivity:.1e})",
            worst, counts)


def test_depth_gauge_burst_trips_the_divergence_guard():
    """A 20 s burst of 10 ft depth noise: the NIS window exceeds its threshold, P is reset."""
    config = EstimatorConfig()
    rows = _burst_record(config, _depth_commands(15, 1500), 10.0, DEPTH_PLANT_WITH_BUOYANCY,
                         noise=0.02, position=5.0)
    sensitivity = oracle_sensitivity(config, rows)
    worst, counts = replay(config, rows, max(TOLERANCE, 10.0 * sensitivity))
    _report(f"depth burst (oracle's round-off sensitivity {sensitivity:.1e})", worst, counts)
    assert counts.get("divergence", 0) >= 1


# -- filter-level cases the missions rarely reach ------------------------------------------------

def _pair(**kwargs):
    args = ((0.0, 0.5, 0.0, 0.0, 0.0), THESIS_Q_DEPTH, THESIS_R_DEPTH, T)
    return NumpyExtendedKalmanFilter(*args, **kwargs), ExtendedKalmanFilter(*args, **kwargs)


def _assert_filters_match(a, b):
    np.testing.assert_allclose(b.x, a.x, rtol=TOLERANCE, atol=TOLERANCE)
    np.testing.assert_allclose(b.P, a.P, rtol=0, atol=TOLERANCE * np.max(np.abs(a.P)))
    np.testing.assert_allclose(b.K, a.K, rtol=TOLERANCE, atol=TOLERANCE)
    assert b.y == pytest.approx(a.y, rel=TOLERANCE, abs=TOLERANCE)
    assert a.events.counts == b.events.counts


@pytest.mark.parametrize("thrust_lag", [0.0, 0.5])  # 0.5: the lag model's rows d, w, F
@pytest.mark.parametrize("q_forward_error", [0.0, 10.0])
def test_predict_and_update_match_on_random_covariances(q_forward_error, thrust_lag):
    rng = np.random.default_rng(4)
    a, b = _pair(q_forward_error=q_forward_error, thrust_map=(1.0, 0.0), bounds=DEPTH_BOUNDS,
                 thrust_lag=thrust_lag)
    n = a.n
    lagged = thrust_lag > 0.0
    assert n == b.n == 7 + (q_forward_error > 0) + lagged
    for k in range(50):
        A = rng.standard_normal((n, n))
        P = A @ A.T + n * np.eye(n)
        x = np.r_[0.003, 0.8, -0.3, 0.02, -0.4, rng.normal(), rng.normal(),
                  [1.2][:n - 7 - lagged], rng.normal(size=int(lagged))]
        a.x[:] = x
        b.x[:] = x.tolist()
        a.P[:] = P
        b.P = P
        u, measurement, adapt = rng.normal(0.0, 3.0), rng.normal(), k % 3 != 0
        a.step(measurement, u, adapt, k)
        b.step(measurement, u, adapt, k)
        _assert_filters_match(a, b)
        np.testing.assert_allclose(b.G, a.G, rtol=TOLERANCE, atol=TOLERANCE)


def test_depth_with_the_lag_model_and_its_fit():
    """A recorded mission replayed with the lag model and the on-line fit of tau."""
    config = EstimatorConfig(thrust_time_constant_initial=0.3, identify_thrust_lag=True)
    rows = record_reduced(config, _depth_commands(13), plant=DEPTH_PLANT_WITH_BUOYANCY,
                          noise=0.02, position=5.0)
    worst, counts = replay(config, rows)
    _report("depth lag", worst, counts)
    tested = EstimatorSupervisor(config)
    assert tested.identifier.n == 9


def test_frozen_block_is_held_exactly():
    a, b = _pair(bounds=DEPTH_BOUNDS)
    b.x[:] = [0.002, 0.9, -0.2, 0.02, -0.5, 0.0, 0.0]
    b.initialize_state(0.0)
    block = b.P[:5, :5]
    theta = b.theta
    for n in range(300):
        b.step(0.3 + 0.001 * n, 1.0 if n < 150 else -0.5, adapt=False, sample=n)
    np.testing.assert_array_equal(b.P[:5, :5], block)
    assert b.theta == theta
    assert all(k == 0.0 for k in b.K[:5]) and b.K[5] > 0


def test_psd_repair_and_nonfinite_recovery_match_the_oracle():
    a, b = _pair()
    for f in (a, b):
        f.initialize_state(1.0)
    # an indefinite P with a positive diagonal: only the periodic Cholesky finds it
    P = np.eye(7)
    P[0, 1] = P[1, 0] = 2.0
    for k in range(1, 26):
        if k == 25:
            a.P[:] = P
            b.P = P
            a.Q[:] = 0.0
            b.Q[:] = [0.0] * 7
        a.step(1.0, 0.0, False, k)
        b.step(1.0, 0.0, False, k)
        _assert_filters_match(a, b)
    assert b.events.count("psd_repair") == 1
    good = list(b.x)
    a.P[0, 0] = math.inf
    P = b.P
    P[0, 0] = math.inf
    b.P = P
    with np.errstate(invalid="ignore", over="ignore"):
        a.step(1.0, 0.0, sample=26)
        b.step(1.0, 0.0, sample=26)
    assert b.x == good and b.events.count("nonfinite") == 1
    _assert_filters_match(a, b)


def test_set_buoyancy_shares_a_forward_correction_like_the_oracle():
    a, b = _pair(q_forward_error=10.0, bounds=DEPTH_BOUNDS)
    rng = np.random.default_rng(9)
    A = rng.standard_normal((8, 8))
    P = A @ A.T + 8 * np.eye(8)
    a.P[:] = P
    b.P = P
    for forward in (True, False):
        a.set_buoyancy(-1.3, 5, forward)
        b.set_buoyancy(-1.3, 5, forward)
        np.testing.assert_allclose(b.x, a.x, rtol=TOLERANCE, atol=TOLERANCE)


# -- FMU state: the supervisor pickles completely and restores bit for bit ----------------------

def test_pickled_state_restores_bit_identically():
    config = EstimatorConfig()
    rows = record_reduced(config, _depth_commands(14, 1200), plant=DEPTH_PLANT_WITH_BUOYANCY,
                          noise=0.02, position=5.0)
    sup = EstimatorSupervisor(config)  # the default: the float filter
    assert isinstance(sup.identifier, ExtendedKalmanFilter)
    for row in rows[:600]:
        sup.sample(*row)
    restored = pickle.loads(pickle.dumps(sup, protocol=pickle.HIGHEST_PROTOCOL))
    assert restored.identifier.P_packed == sup.identifier.P_packed
    for row in rows[600:]:
        sup.sample(*row)
        restored.sample(*row)
        for port in ESTIMATOR_OUTPUTS:
            assert getattr(restored, port.name) == getattr(sup, port.name), port.name
    assert restored.identifier.P_packed == sup.identifier.P_packed
    assert restored.identifier.x == sup.identifier.x


def test_numpy_scalar_inputs_leave_plain_floats():
    _, b = _pair(q_forward_error=10.0, bounds=DEPTH_BOUNDS)
    b.initialize_state(np.float64(1.0))
    b.step(np.float64(1.1), np.float64(2.5), True, 1)
    b.set_buoyancy(np.float64(-0.5), 1, forward=True)
    assert all(type(v) is float for v in b.x + b.P_packed + b.K)


def test_rejects_what_the_oracle_rejects():
    for kwargs in (dict(r=0.0), dict(q_diagonal=(1, 1, 1)), dict(q_forward_error=-1.0),
                   dict(p0_diagonal=(0, 1, 1, 1, 1, 1, 1))):
        args = dict(theta0=(0.0, 0.5, 0.0, 0.0, 0.0), **kwargs)
        with pytest.raises(ValueError):
            NumpyExtendedKalmanFilter(**args)
        with pytest.raises(ValueError):
            ExtendedKalmanFilter(**args)


# -- the six-dof autonomous missions through the built FMUs --------------------------------------

SIXDOF_CHANNELS = {
    "depth": ("plant.depth_measured", "plant.thrust_vertical_held", "mission.depth_command"),
    "heading": ("plant.heading_measured", "plant.thrust_differential_held",
                "mission.heading_command"),
}


@pytest.mark.integration
@pytest.mark.parametrize("scenario", ["autonomous", "fault-compass-noise"])
def test_sixdof_mission_records_replay_identically(built_fmus, scenario):
    from pathlib import Path

    from tests.support import fly

    result = fly(scenario, fmu_dir=Path(built_fmus["SeaSquirtEstimator"]).parent)
    for channel, (measured, control, command) in SIXDOF_CHANNELS.items():
        if scenario == "fault-compass-noise" and channel == "heading":
            measured = "faults_heading.signal_out"
        rows = list(zip(*(np.asarray(result[name], dtype=float).tolist()
                          for name in (measured, control, command))))
        worst, counts = replay(EstimatorConfig(channel=channel), rows)
        _report(f"six-dof {scenario} {channel} ({len(rows)} samples)", worst, counts)


@pytest.mark.parametrize("filter_class", [NumpyExtendedKalmanFilter, ExtendedKalmanFilter])
def test_known_parameters_give_the_steady_state_kalman_gain(filter_class):
    """Adaptation off (P0 ~ 0, no parameter Q): the states' gain converges to the
    two-state Kalman filter's, from scipy's Riccati solution, and P is never reset.
    (A ceiling tied to P0 alone once reset P at every update: K_w stayed 0.)"""
    import scipy.linalg
    T, a1, b1, b2, c = 0.2, 0.9, 0.002, 0.02, -0.5
    ekf = filter_class((b1, a1, 0.0, b2, c), q_diagonal=(0, 0, 0, 0, 0, 1.0, 1.0), r=10.0,
                       sample_time=T, p0_diagonal=(1e-12,) * 7)
    for n in range(300):
        ekf.predict(0.5)  # holds: u + c = 0, the model at rest
        ekf.update(0.0, adapt=False, sample=n)
    A = np.array([[1.0, T], [0.0, a1]])
    H = np.array([[1.0, 0.0]])
    P = scipy.linalg.solve_discrete_are(A.T, H.T, np.diag([1.0, 1.0]), np.array([[10.0]]))
    gain = (P @ H.T / (H @ P @ H.T + 10.0)).ravel()
    assert np.allclose([ekf.K[5], ekf.K[6]], gain, rtol=1e-9)
    assert gain[1] > 0.05  # the rate is corrected by the measurement
    assert ekf.events.count("covariance_reset") == 0
