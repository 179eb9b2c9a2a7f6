"""The thruster lag in the model (parts/thrust_lag.py): the sampled lag, the EKF, the fit, the law.

The plant is the tests' own (tests/support.py): eq. 2.2.2's heave with known parameters driven by a
thruster whose thrust follows its command through tau dF/dt = F_s - F,
integrated in fine substeps (the mean thrust of each interval is summed, not
taken from common/thrust_lag.py).
"""

import math

import control
import numpy as np
import pytest
from scipy.integrate import quad

from seasquirt_fmus.common.thrust_lag import lag_factor, mean_fraction, time_constant
from seasquirt_fmus.controller.pole_placement import (PolePlacementLaw,
                                                      lagged_pole_placement_gains,
                                                      pole_placement_gains)
from seasquirt_fmus.estimator.ekf import ExtendedKalmanFilter
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor

from tests.oracles.ekf_numpy import NumpyExtendedKalmanFilter
from tests.support import T, oracle_reduced_step

B1, A1, A2, B2, C = 0.002, 0.9, -0.1, 0.02, -0.3  # eq. 2.2.2 depth parameters (Section 3.2)
TAU = 0.5  # [s] the thrusters' lag
NOISE = 0.02  # [ft] depth gauge noise standard deviation
SAMPLES = 1500


def _lagged_step(d, w, thrust, static, tau, substeps=200):
    """One interval of the test plant: eq. 2.2.2 on the interval's mean lagged thrust.

    Returns (d, w, thrust at the interval's end)."""
    h = T / substeps
    total = 0.0
    for _ in range(substeps):  # the exact lag over each substep, its mean by the midpoint
        middle = static + (thrust - static) * math.exp(-0.5 * h / tau)
        total += middle * h
        thrust = static + (thrust - static) * math.exp(-h / tau)
    forcing = total / T + C
    return (*oracle_reduced_step(d, w, forcing, b1=B1, a1=A1, a2=A2, b2=B2), thrust)


def _square_wave(seed, samples=SAMPLES):
    """Commands [lbf] of a +-1.5 lbf square wave whose period is drawn in 1-10 s."""
    rng = np.random.default_rng(seed)
    commands, level = [], 1.5
    while len(commands) < samples:
        commands += [level] * int(rng.integers(5, 51))
        level = -level
    return commands[:samples]


def _fly(tau, seed=4):
    """Per sample: (true depth, measurement, command held over the last interval, true thrust)."""
    rng = np.random.default_rng(seed)
    d, w, thrust, held = 10.0, 0.0, 0.0, 0.0
    rows = []
    for command in _square_wave(seed):
        rows.append((d, d + NOISE * rng.standard_normal(), held, thrust))
        d, w, thrust = _lagged_step(d, w, thrust, command, tau)
        held = command
    return rows


# -- the sampled lag --------------------------------------------------------------

@pytest.mark.parametrize("tau", [0.05, 0.2, 0.5, 2.0, 5.0])
def test_mean_fraction_is_the_lag_mean_over_a_sample(tau):
    mean, _ = quad(lambda t: math.exp(-t / tau), 0.0, T)
    assert mean_fraction(lag_factor(tau, T)) == pytest.approx(mean / T, rel=1e-12)
    assert time_constant(lag_factor(tau, T), T) == pytest.approx(tau, rel=1e-12)


def test_no_lag_is_alpha_and_beta_zero():
    assert lag_factor(0.0, T) == 0.0 and mean_fraction(0.0) == 0.0 and time_constant(0.0, T) == 0.0


# -- the EKF's lag model ------------------------------------------------------------

def _known_ekf(tau, q_states=(1e-12, 1e-12)):
    return NumpyExtendedKalmanFilter((B1, A1, A2, B2, C), q_diagonal=(0, 0, 0, 0, 0) + q_states,
                                r=NOISE ** 2, sample_time=T,
                                p0_diagonal=(1e-12,) * 5 + (1e-4, 1e-4), thrust_lag=tau)


def test_lag_model_predicts_the_lagged_plant_exactly():
    ekf = _known_ekf(TAU)
    ekf.initialize_state(10.0, 0.1)
    ekf.x[7] = 0.8  # the thrust now [lbf]
    d, w, thrust = _lagged_step(10.0, 0.1, 0.8, -1.2, TAU, substeps=2000)
    ekf.predict(-1.2)
    assert ekf.x[5] == pytest.approx(d, abs=1e-9)
    assert ekf.x[6] == pytest.approx(w, abs=1e-9)
    assert ekf.thrust_state == pytest.approx(thrust, abs=1e-9)


def test_lag_model_jacobian_is_the_finite_difference():
    """G's rows d, w, F against central differences of the prediction (b1..c, d, w, F)."""
    ekf = _known_ekf(TAU)
    ekf.x[:] = [B1, A1, A2, B2, C, 10.0, 0.15, 0.6]
    base = ekf.x.copy()
    ekf.predict(1.4)
    G = ekf.G.copy()
    for j in range(8):
        step = 1e-6 * max(1.0, abs(base[j]))
        ends = []
        for sign in (1.0, -1.0):
            probe = _known_ekf(TAU)
            probe.x[:] = base
            probe.x[j] += sign * step
            probe.predict(1.4)
            ends.append(probe.x[[5, 6, 7]].copy())
        np.testing.assert_allclose(G[:, j], (ends[0] - ends[1]) / (2 * step), rtol=1e-5,
                                   atol=1e-9)


def test_known_lag_tracks_the_thrust_and_learns_b2_unbiased():
    """Told the lag, the EKF follows the true thrust and learns b2 from the poor start
    better than the filter that takes the command as the thrust."""
    rows = _fly(TAU)

    def learn(tau):
        ekf = NumpyExtendedKalmanFilter((0.0, 0.5, 0.0, 0.0, 0.0), q_diagonal=(
            1e-6, 1e-3, 1e-3, 1e-4, 1e-2, 1e-4, 1e-4), r=10.0 * NOISE ** 2, sample_time=T,
            thrust_lag=tau)
        ekf.initialize_state(rows[0][1])
        thrust_errors = []
        for n, (_, measurement, held, thrust) in enumerate(rows[1:], start=1):
            ekf.predict(held)
            ekf.update(measurement, adapt=True, sample=n)
            if tau > 0.0 and n > 500:
                thrust_errors.append(ekf.thrust_state - thrust)
        return ekf.theta, thrust_errors

    theta, thrust_errors = learn(TAU)
    theta_ignored, _ = learn(0.0)
    assert float(np.sqrt(np.mean(np.square(thrust_errors)))) < 0.05  # [lbf]
    assert abs(theta[3] - B2) < 0.15 * B2
    assert abs(theta[3] - B2) < abs(theta_ignored[3] - B2)


@pytest.mark.parametrize("filter_class", [NumpyExtendedKalmanFilter, ExtendedKalmanFilter])
def test_a_lag_out_of_range_is_refused(filter_class):
    for tau in (9.0, -0.5, 0.01, math.nan):
        with pytest.raises(ValueError, match=f"thrust_lag = {tau!r} s is outside"):
            filter_class((B1, A1, A2, B2, C), thrust_lag=tau)
    ekf = filter_class((B1, A1, A2, B2, C))
    with pytest.raises(ValueError, match="no lag model"):
        ekf.set_thrust_lag(0.5)
    assert math.isnan(ekf.thrust_state) and ekf.thrust_time_constant == 0.0
    lagged = filter_class((B1, A1, A2, B2, C), thrust_lag=0.5)
    with pytest.raises(ValueError, match="thrust_lag = 6.0 s is outside"):
        lagged.set_thrust_lag(6.0)


# -- the lag fitted on line (lag_identification.py) ----------------------------------

def _supervisor(**changes):
    config = dict(channel="depth", q_b1=0.0, q_a1=0.0, q_a2=0.0, q_b2=0.0, q_c=0.0,
                  b1_initial=B1, a1_initial=A1, a2_initial=A2, b2_initial=B2, c_initial=C,
                  q_forward_error=0.0, forward_setpoint_error_initial=0.0, fbi_enable=False,
                  excitation_enable=False)
    config.update(changes)
    return EstimatorSupervisor(EstimatorConfig(**config))


@pytest.mark.parametrize("tau", [0.3, 0.5, 1.0])
def test_the_fit_finds_the_lag_of_a_plant_eq_222_describes(tau):
    """With the model's structure right, the output-error fit finds tau from a 0.2 s guess."""
    supervisor = _supervisor(thrust_time_constant_initial=0.2, identify_thrust_lag=True)
    for _, measurement, held, _ in _fly(tau):
        supervisor.sample(measurement, held, 10.0)
    assert supervisor.thrust_time_constant == pytest.approx(tau, rel=0.15)
    assert supervisor.part("thrust_lag").identifier.windows > 50


def test_a_steady_thrust_teaches_the_fit_nothing():
    supervisor = _supervisor(thrust_time_constant_initial=0.2, identify_thrust_lag=True)
    rng = np.random.default_rng(1)
    for _ in range(600):
        supervisor.sample(10.0 + NOISE * rng.standard_normal(), -C, 10.0)
    assert supervisor.part("thrust_lag").identifier.windows == 0
    assert supervisor.thrust_time_constant == 0.2


def test_lag_off_leaves_the_estimator_as_it_was():
    rows = _fly(TAU)
    plain, explicit = _supervisor(), _supervisor(thrust_time_constant_initial=0.0)
    for _, measurement, held, _ in rows[:300]:
        plain.sample(measurement, held, 10.0)
        explicit.sample(measurement, held, 10.0)
        assert (plain.state_estimate, plain.b2) == (explicit.state_estimate, explicit.b2)
    assert plain.thrust_time_constant == 0.0 and plain.thrust_lagged == 0.0
    assert isinstance(plain.identifier, ExtendedKalmanFilter)
    assert plain.identifier.n == explicit.identifier.n == 7  # z as before: no F


@pytest.mark.parametrize("changes, message", [
    (dict(thrust_time_constant_initial=7.0), "thrust_time_constant_initial = 7.0"),
    (dict(identify_thrust_lag=True), "identify_thrust_lag = True needs"),
    (dict(thrust_time_constant_initial=0.5, method="rls"), "needs method 'ekf'"),
])
def test_bad_lag_parameters_are_refused_by_name(changes, message):
    with pytest.raises(ValueError, match=message):
        EstimatorConfig(channel="depth", **changes).resolved()


# -- pole placement with the lag ------------------------------------------------------

def _lagged_matrices(a1, b1, b2, alpha):
    beta = mean_fraction(alpha)
    A = np.array([[1.0, T, b1 * beta], [0.0, a1, b2 * beta], [0.0, 0.0, alpha]])
    B = np.array([[b1 * (1 - beta)], [b2 * (1 - beta)], [1 - alpha]])
    return A, B


@pytest.mark.parametrize("a1, b1, b2, tau, lag_pole", [
    (0.9, 0.002, 0.02, 0.5, None), (0.95, 0.004, 0.05, 0.2, None), (0.8, 0.0, 0.03, 1.0, None),
    (0.9, 0.002, 0.02, 0.5, 0.3), (0.95, 0.24, 2.4, 0.5, None)])
def test_lagged_gains_are_pythoncontrols_acker(a1, b1, b2, tau, lag_pole):
    alpha = lag_factor(tau, T)
    gains = lagged_pole_placement_gains(a1, b1, b2, alpha, (0.7, 0.8), lag_pole, T)
    A, B = _lagged_matrices(a1, b1, b2, alpha)
    poles = [0.7, 0.8, alpha if lag_pole is None else lag_pole]
    np.testing.assert_allclose(gains, np.ravel(control.acker(A, B, poles)), rtol=1e-9)
    closed = np.sort(np.linalg.eigvals(A - B @ np.array([gains])).real)
    np.testing.assert_allclose(closed, np.sort(poles), atol=1e-9)


def test_lagged_k1_is_the_unlagged_k1_and_no_lag_gives_the_unlagged_gains():
    k1, k2 = pole_placement_gains(0.9, 0.002, 0.02)
    assert lagged_pole_placement_gains(0.9, 0.002, 0.02, lag_factor(0.5, T))[0] == \
        pytest.approx(k1, rel=1e-12)
    np.testing.assert_allclose(lagged_pole_placement_gains(0.9, 0.002, 0.02, 0.0),
                               (k1, k2, 0.0), atol=1e-12)


def _regulated_depth(law, tau, informed):
    """The law on the lagged linear plant (true states), a 1 ft step: the depth trace."""
    alpha = lag_factor(tau, T)
    A, B = _lagged_matrices(A1, B1, B2, alpha)
    x = np.zeros(3)
    depths = []
    for _ in range(150):
        thrust = law.control(x[0], x[1], B1, A1, B2, 0.0, 1.0,
                             thrust_time_constant=tau if informed else 0.0, thrust_lagged=x[2])
        x = A @ x + B[:, 0] * thrust
        depths.append(x[0])
    return np.array(depths)


def test_the_law_told_the_lag_steps_without_the_overshoot_the_lag_causes():
    """A 1 s lag: ignored, the poles 0.7, 0.8 become a lightly damped pair (19 % overshoot)."""
    law = PolePlacementLaw(limit=100.0)  # unsaturated: the linear design itself
    informed = _regulated_depth(law, 1.0, informed=True)
    ignored = _regulated_depth(law, 1.0, informed=False)
    assert informed.max() - 1.0 < 0.001 and abs(informed[-1] - 1.0) < 1e-3
    assert ignored.max() - 1.0 > 0.15
