"""Integral action in the holds (controller/hold_integral.py) on a reduced plant with a wrong c.

The plant is eq. 2.2.2 with DEPTH_IDENTIFIED; every controller is told the
true a1, a2, b1, b2 and the true state but a c that is off by DELTA_C, as
the estimator's frozen c is in a hold. Pole placement with the reference
model's feedforward then holds the closed-form offset d - r = -DELTA_C / K1
(at rest u = -c_true and u = -c_hat + K1 (r - d)); the trim must remove it,
with the time constant it is given, for every adaptive law.
"""

import math

import numpy as np
import pytest

from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from seasquirt_fmus.controller.hold_integral import SETTLE_TIME, HoldIntegral
from seasquirt_fmus.controller.lqg_slave import LQGController
from seasquirt_fmus.controller.pole_placement import PolePlacementLaw, pole_placement_gains
from seasquirt_fmus.controller.pole_placement_slave import PolePlacementController
from seasquirt_fmus.controller.sliding_mode_slave import SlidingModeController
from tests.support import T

P = DEPTH_IDENTIFIED
DELTA_C = 0.15  # [lbf] the c error the trim must absorb (0.1-0.2 lbf in the six-dof holds)
ADAPTIVE = (PolePlacementController, LQGController, SlidingModeController)


def reference_model_step(desired, desired_rate, reference):
    """The estimator's reference model, poles .7 and .8 (reference_model.py)."""
    return desired + T * desired_rate, 0.5 * desired_rate + 0.3 * (reference - desired)


def fly(cls, reference_of_time, seconds, **parameters):
    """Close the loop; return the samples' (t, depth, trim, thrust)."""
    slave = cls(instance_name=cls.__name__)
    slave.channel = "depth"
    for name, value in parameters.items():
        setattr(slave, name, value)
    slave.initialize()
    slave.b1, slave.a1, slave.a2, slave.b2 = P.b1, P.a1, P.a2, P.b2
    slave.c = P.c + DELTA_C
    depth = rate = desired = desired_rate = 0.0
    samples = []
    for n in range(int(round(seconds / T))):
        t = n * T
        reference = reference_of_time(t)
        desired_next, desired_rate_next = reference_model_step(desired, desired_rate, reference)
        slave.reference = reference
        slave.desired, slave.desired_rate = desired, desired_rate
        slave.desired_next, slave.desired_rate_next = desired_next, desired_rate_next
        slave.state_estimate = slave.measurement = depth
        slave.rate_estimate = rate
        slave.step(t, T)
        samples.append((t, depth, slave.hold_integral.trim, slave.control))
        depth, rate = reduced_step(depth, rate, slave.control, P, T)
        desired, desired_rate = desired_next, desired_rate_next
    return samples


def hold_at_one_foot(t):
    return 1.0


def test_without_the_trim_pole_placement_holds_the_closed_form_offset():
    k1, _ = pole_placement_gains(P.a1, P.b1, P.b2)
    samples = fly(PolePlacementController, hold_at_one_foot, 120.0, hold_integral_time=0.0)
    assert samples[-1][1] - 1.0 == pytest.approx(-DELTA_C / k1, rel=1e-6)
    assert all(trim == 0.0 for _, _, trim, _ in samples)


@pytest.mark.parametrize("cls", ADAPTIVE, ids=lambda c: c.__name__)
def test_the_trim_removes_the_hold_offset_of_every_law(cls):
    untrimmed = fly(cls, hold_at_one_foot, 150.0, hold_integral_time=0.0)[-1][1] - 1.0
    assert abs(untrimmed) > 0.005  # [ft] the c error shows as an offset
    samples = fly(cls, hold_at_one_foot, 150.0, hold_integral_time=10.0)
    assert abs(samples[-1][1] - 1.0) < 1e-4 * abs(untrimmed) / 0.005
    # z converges to minus the offset the law would hold without it
    assert samples[-1][2] == pytest.approx(-untrimmed, rel=1e-3)


def test_the_offset_decays_at_the_augmented_loops_slowest_eigenvalue():
    """Once the fast modes have died out the offset falls by the slowest eigenvalue
    of the loop augmented with the trim per sample: near 1 - T / tau_I.

    In error coordinates (e = d - r, w, z(N-1)), the trim updated with this
    sample's estimate before the law acts, u + c = -dc + K1 (z(N-1) - (1 + g) e) - K2 w
    with g = T / tau_I, eq. 2.2.2 linearized at rest.
    """
    tau = 10.0  # [s]
    g = T / tau
    k1, k2 = pole_placement_gains(P.a1, P.b1, P.b2)
    augmented = np.array([
        [1.0 - P.b1 * k1 * (1.0 + g), T - P.b1 * k2, P.b1 * k1],
        [-P.b2 * k1 * (1.0 + g), P.a1 - P.b2 * k2, P.b2 * k1],
        [-g, 0.0, 1.0]])
    slowest = max(abs(np.linalg.eigvals(augmented)))
    assert slowest == pytest.approx(1.0 - g, abs=0.005)
    samples = fly(PolePlacementController, hold_at_one_foot, 60.0, hold_integral_time=tau)
    offset = {round(t, 6): depth - 1.0 for t, depth, _, _ in samples}
    start = 20.0  # [s] the reference model and the fast modes are at rest
    ratio = offset[start + tau] / offset[start]
    assert ratio == pytest.approx(slowest ** round(tau / T), rel=1e-3)


def test_the_trim_is_held_through_a_steps_transient_and_carried_into_the_next_hold():
    def step_at_60_s(t):
        return 1.0 if t < 60.0 else 2.0

    samples = fly(PolePlacementController, step_at_60_s, 90.0, hold_integral_time=10.0)
    trim = {round(t, 6): z for t, _, z, _ in samples}
    depth = {round(t, 6): d for t, d, _, _ in samples}
    # the reference model needs about 5 s to come within the 0.01 ft band of a 1 ft step
    assert all(trim[round(60.0 + k * T, 6)] == trim[59.8] for k in range(20))
    # the c error is the same at 2 ft: the trim learned at 1 ft already cancels it
    k1, _ = pole_placement_gains(P.a1, P.b1, P.b2)
    assert abs(depth[70.0] - 2.0) < 0.1 * DELTA_C / k1


def test_no_wind_up_while_the_thrust_saturates():
    """A 1 lbf limit cannot hold the vehicle (it needs 0.5 lbf + DELTA_C plus the
    step): while the law saturates the trim does not move."""
    samples = fly(PolePlacementController, lambda t: 30.0, 40.0, hold_integral_time=10.0,
                  thrust_limit=0.6)
    saturated = [trim for _, _, trim, thrust in samples if abs(thrust) >= 0.6]
    assert saturated and all(trim == 0.0 for trim in saturated)


def test_on_by_default_and_off_leaves_the_law_its_estimate():
    """Default tau_I = 10 s; at 0 the law gets the state estimate itself, so its
    thrust is the law's own on the same inputs, bit for bit."""
    assert PolePlacementController(instance_name="default").hold_integral_time == 10.0
    samples = fly(PolePlacementController, hold_at_one_foot, 30.0, hold_integral_time=0.0)
    assert all(trim == 0.0 for _, _, trim, _ in samples)
    law = PolePlacementLaw(feedforward=True)
    depth = 0.9  # [ft]
    slave = PolePlacementController(instance_name="off")
    slave.hold_integral_time = 0.0
    slave.initialize()
    slave.b1, slave.a1, slave.a2, slave.b2, slave.c = P.as_tuple()
    slave.reference = slave.desired = slave.desired_next = 1.0
    slave.state_estimate = slave.measurement = depth
    slave.step(0.0, T)
    assert slave.control == law.control(depth, 0.0, P.b1, P.a1, P.b2, P.c, 1.0, a2=P.a2,
                                        desired=1.0)


def settled(integral, reference):
    """Feed the reference with no error for the settle time."""
    for _ in range(integral.settle_samples):
        assert integral.update(reference, reference, reference, free=True) == 0.0


def test_heading_differences_are_wrapped():
    integral = HoldIntegral(10.0, T, band=1.0, wrap=True)
    settled(integral, 179.0)
    trim = integral.update(179.0, 179.0, -179.0, free=True)
    assert trim == pytest.approx(T / 10.0 * -2.0)  # desired - state = -2 deg, not 358


def test_without_a_reference_model_the_steps_transient_stays_out_of_the_trim():
    """A host wiring desired = reference: at rest by the band at once, so only the
    settle time keeps the first SETTLE_TIME of every step's transient out of z."""
    def steps(t):
        return 1.0 if t < 30.0 else 2.0

    integral = HoldIntegral(10.0, T)
    assert integral.settle_samples == round(SETTLE_TIME / T)
    trims = []
    for n in range(250):
        reference = steps(n * T)
        trims.append(integral.update(reference, reference, reference - 0.01, free=True))
    change = round(30.0 / T)
    assert trims[0] != 0.0  # the first reference is no step: the band alone decides
    held = trims[change - 1]
    assert all(z == held for z in trims[change:change + integral.settle_samples])
    assert trims[change + integral.settle_samples] != held


def test_the_designed_loop_never_waits_on_the_settle_time():
    """The estimator's reference model (poles .7/.8) takes longer than SETTLE_TIME
    to bring any change above 0.35 ft within the 0.01 band, so there the band
    decides alone: e(N) = delta (3 0.8^N - 2 0.7^N) from rest. The missions'
    changes are 1-2 ft steps and the +-1 ft excitation."""
    samples = round(SETTLE_TIME / T)
    assert 0.35 * (3.0 * 0.8 ** samples - 2.0 * 0.7 ** samples) > 0.01


@pytest.mark.parametrize("arguments, name", [
    (dict(integral_time=-1.0), "hold_integral_time"),
    (dict(integral_time=math.nan), "hold_integral_time"),
    (dict(integral_time=0.1), "hold_integral_time"),
    (dict(integral_time=10.0, band=0.0), "hold_integral_band"),
    (dict(integral_time=10.0, limit=math.inf), "hold_integral_limit"),
])
def test_bad_parameters_raise_naming_them(arguments, name):
    with pytest.raises(ValueError, match=name):
        HoldIntegral(sample_time=T, **arguments)


def test_a_non_finite_input_holds_the_trim():
    integral = HoldIntegral(10.0, T)
    settled(integral, 1.0)
    trim = integral.update(1.0, 1.0, 0.9, free=True)
    assert trim != 0.0
    assert integral.update(1.0, 1.0, math.nan, free=True) == trim


@pytest.mark.parametrize("desired", [math.nan, math.inf, -math.inf])
def test_a_non_finite_desired_position_holds_the_trim(desired):
    integral = HoldIntegral(10.0, T)
    settled(integral, 1.0)
    trim = integral.update(1.0, 1.0, 0.9, free=True)
    assert integral.update(1.0, desired, 0.9, free=True) == trim
    assert not integral.integrating
