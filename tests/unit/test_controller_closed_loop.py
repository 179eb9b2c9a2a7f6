"""Each law closing the loop on the reduced model with true parameters (Section 3.2's spec).

The plant is eq. 2.2.2 with DEPTH_IDENTIFIED (a1 = .9, a2 = -.2, b1 = .002,
b2 = .02, c = -.5 lbf), nonlinear drag included; the laws get the true state
and the true parameters (a perfect estimate). Sliding mode tracks a reference
model with poles .7 and .8 (the estimator's job in the full loop).
"""

import math

import numpy as np
import pytest

from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from seasquirt_fmus.controller.lqg import LQGLaw
from seasquirt_fmus.controller.pole_placement import PolePlacementLaw
from seasquirt_fmus.controller.robust import RobustLaw
from seasquirt_fmus.controller.sliding_mode import SlidingModeLaw
from tests.support import T

P = DEPTH_IDENTIFIED
LIMIT = 5.0  # [lbf]
SETTLING_BAND = 0.05  # [-] 5 % of the step (Section 3.2, specification 1)


def reference_model_step(desired, desired_rate, command):
    """Poles .7 and .8, unity gain, consistent with d_d(N+1) = d_d + T w_d (eq. 3.2.23).

    [[1, T], [-g1, g2]] has trace 1 + g2 = 1.5 and determinant g2 + T g1 = .56.
    """
    return (desired + T * desired_rate,
            0.5 * desired_rate + 0.3 * (command - desired))


def simulate(law_name, step, samples, **law_options):
    law = {"PP": PolePlacementLaw, "LQG": LQGLaw, "SM": SlidingModeLaw}[law_name](**law_options)
    depth = rate = desired = desired_rate = 0.0
    depths, rates, thrusts = (np.empty(samples) for _ in range(3))
    for n in range(samples):
        desired_next, desired_rate_next = reference_model_step(desired, desired_rate, step)
        if law_name == "SM":
            thrust = law.control(depth, rate, P.b1, P.a1, P.a2, P.b2, P.c, desired,
                                 desired_rate, desired_next, desired_rate_next)
        else:
            thrust = law.control(depth, rate, P.b1, P.a1, P.b2, P.c, step)
        assert thrust is not None
        depths[n], rates[n], thrusts[n] = depth, rate, thrust
        depth, rate = reduced_step(depth, rate, thrust, P, T)
        desired, desired_rate = desired_next, desired_rate_next
    return depths, rates, thrusts


def simulate_robust(step, samples):
    law = RobustLaw.for_channel("depth")
    depth = rate = desired = desired_rate = 0.0
    depths, thrusts = np.empty(samples), np.empty(samples)
    for n in range(samples):
        law.observe(depth)
        thrust = law.control(depth, desired, desired_rate)
        depths[n], thrusts[n] = depth, thrust
        depth, rate = reduced_step(depth, rate, thrust, P, T)
        desired, desired_rate = reference_model_step(desired, desired_rate, step)
    return depths, thrusts


def step_metrics(depths, thrusts, step):
    error = depths - step
    outside = np.nonzero(np.abs(error) > SETTLING_BAND * abs(step))[0]
    settling = (outside[-1] + 1) * T if outside.size else 0.0
    overshoot = max(0.0, (depths.max() - step) / step) * 100.0
    iae = float(np.sum(np.abs(error)) * T)
    return dict(settling_time=settling, overshoot_percent=overshoot, iae=iae,
                thrust_variance=float(np.var(thrusts)))


@pytest.mark.parametrize("law_name, options, max_settling", [
    ("PP", {}, 5.0), ("LQG", {}, 6.0), ("SM", {}, 5.0), ("SM", {"include_b1": True}, 5.0)],
    ids=["PP", "LQG", "SM", "SM-exact"])
def test_one_foot_step_settles_in_about_5_s_with_under_5_percent_overshoot(
        law_name, options, max_settling):
    """Spec of Section 3.2: 5 % band in about 5 s, under 5 % overshoot (LQG's Q, R give
    poles .881 +- .079j, slower than .7/.8: 5.8 s here, as the thesis's tuning on the
    6-DOF model, not the reduced one, set them)."""
    depths, _, thrusts = simulate(law_name, 1.0, 200, **options)
    metrics = step_metrics(depths, thrusts, 1.0)
    print(f"\n1 ft step {law_name} {options}: " + ", ".join(
        f"{key} {value:.4g}" for key, value in metrics.items()))
    assert metrics["settling_time"] <= max_settling
    assert metrics["settling_time"] >= 3.6  # the minimum-time bound of Section 3.2
    assert metrics["overshoot_percent"] < 5.0
    assert np.all(np.abs(thrusts) <= LIMIT)
    assert depths[-1] == pytest.approx(1.0, abs=1e-6)  # -c_hat cancels the bias exactly


def test_robust_law_step_is_slower_and_keeps_the_bias_error():
    depths, thrusts = simulate_robust(1.0, 300)
    metrics = step_metrics(depths, thrusts, 1.0)
    print("\n1 ft step robust: " + ", ".join(f"{k} {v:.4g}" for k, v in metrics.items()))
    # No bias estimate: the steady-state error is -c / kp = .5 / 3.571 = .14 ft.
    assert depths[-1] == pytest.approx(1.0 + P.c / 3.5714286, abs=2e-3)
    assert np.all(np.abs(thrusts) <= LIMIT)


def terminal_rate(thrust):
    """w with w = a1 w + a2 w|w| + b2 (u + c), w > 0: the saturated descent rate."""
    force = P.b2 * (thrust + P.c)
    # -a2 w^2 + (1 - a1) w - force = 0 with a2 < 0.
    a, b = -P.a2, 1.0 - P.a1
    return (-b + math.sqrt(b * b + 4 * a * force)) / (2 * a)


@pytest.mark.parametrize("law_name", ["PP", "LQG", "SM"])
def test_twenty_foot_step_descends_at_the_saturated_rate(law_name):
    """Section 3.2.1: full thrust until near the target, then the linear response."""
    depths, rates, thrusts = simulate(law_name, 20.0, 400)
    saturated = np.nonzero(thrusts >= LIMIT - 1e-9)[0]
    last = saturated[-1]
    assert np.all(np.diff(saturated) == 1)  # one saturated phase from the start
    takeover_distance = 20.0 - depths[last + 1]
    w_terminal = terminal_rate(LIMIT)
    assert rates[last] == pytest.approx(w_terminal, rel=1e-3)
    metrics = step_metrics(depths, thrusts, 20.0)
    print(f"\n20 ft step {law_name}: terminal rate {rates[last]:.4f} ft/s "
          f"(analytic {w_terminal:.4f}), linear response takes over {takeover_distance:.3f} ft "
          f"out, settling {metrics['settling_time']:.1f} s, overshoot "
          f"{metrics['overshoot_percent']:.3f} %")
    assert 0.5 < takeover_distance < 2.5  # the thesis: "about 2 feet" on its 6-DOF model
    assert metrics["overshoot_percent"] < 5.0
    if law_name == "PP":
        # Where K1 e - K2 w - c_hat = L at the terminal rate: e = (L + c + K2 w) / K1.
        k1, k2 = 14.285714, 18.571429
        boundary = (LIMIT + P.c + k2 * w_terminal) / k1
        assert boundary - 0.11 < takeover_distance <= boundary  # within one sample's travel


@pytest.mark.parametrize("law_name", ["PP", "LQG", "SM", "RB"])
def test_heading_170_to_minus_170_turns_20_deg_clockwise_in_closed_loop(law_name):
    """Reduced heading model (HEADING_NOMINAL), speed 4 lbf: the short way through 180 deg."""
    from seasquirt_fmus.common.angles import wrap_deg
    from seasquirt_fmus.common.reduced_model import HEADING_NOMINAL as H
    from seasquirt_fmus.controller.mixing import mix_heading

    law = {"PP": PolePlacementLaw, "LQG": LQGLaw, "SM": SlidingModeLaw,
           "RB": None}[law_name]
    law = law(wrap=True) if law else RobustLaw.for_channel("heading")
    heading, rate, command = 170.0, 0.0, -170.0
    desired, desired_rate = heading, 0.0
    unwrapped = [heading]
    for _ in range(300):
        desired_next, desired_rate_next = reference_model_step(
            desired, desired_rate, desired + wrap_deg(command - desired))
        if law_name == "SM":
            dt = law.control(heading, rate, H.b1, H.a1, H.a2, H.b2, H.c, desired,
                             desired_rate, wrap_deg(desired_next), desired_rate_next)
        elif law_name == "RB":
            law.observe(heading)
            dt = law.control(heading, desired, desired_rate)
        else:
            dt = law.control(heading, rate, H.b1, H.a1, H.b2, H.c, command)
        applied, port, starboard = mix_heading(dt, 4.0, 5.0)
        assert abs(port) <= 5.0 and abs(starboard) <= 5.0
        assert applied == pytest.approx(dt)
        new_heading, rate = reduced_step(heading, rate, applied, H, T)
        unwrapped.append(unwrapped[-1] + (new_heading - heading))
        heading = wrap_deg(new_heading)
        desired, desired_rate = wrap_deg(desired_next), desired_rate_next
    unwrapped = np.array(unwrapped)
    assert unwrapped.min() >= 170.0 - 1e-9  # never turned counter-clockwise toward 0
    assert unwrapped[-1] == pytest.approx(190.0, abs=0.5)  # 20 deg clockwise
    assert wrap_deg(heading) == pytest.approx(-170.0, abs=0.5)
