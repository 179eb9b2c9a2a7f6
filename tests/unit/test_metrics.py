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
