"""The spread of a signal in the holds, against closed-form signals."""

import math

import numpy as np
import pytest

from seasquirt.holds import HOLD_SETTLE, holds_std

DT = 0.2  # [s]
AMPLITUDE = 0.25  # [lbf] of the sinusoid in the holds
PERIOD = 2.0  # [s]: 10 samples a period
# Late command changes 50.2 s apart, the run's last sample 50 s after the last one:
# every late hold then counts 200 samples (from 10.2 s after its change on), 20 whole
# periods, so the sinusoid's sampled mean square is exactly A^2 / 2.
CHANGES = [(150.0, 6.0), (200.0, 4.0), (250.2, 7.0), (300.4, 5.0)]  # (time [s], depth [ft])
TRIMS = [9.0, 2.0, -1.0, 3.0, 0.5]  # [lbf] each hold's mean thrust, from the start on


def _steps_with_sinusoid():
    """Depth command steps; thrust: each hold's trim plus A sin, and a transient after
    each change that is large until, and including, 10 s after it."""
    time = np.round(np.arange(0, 1753) * DT, 10)  # 0 .. 350.4 s
    command = np.full(time.size, 5.0)
    thrust = np.full(time.size, TRIMS[0])
    hold_start = np.zeros(time.size)
    for (start, depth), trim in zip(CHANGES, TRIMS[1:]):
        after = time >= start - 1e-9
        command[after], thrust[after], hold_start[after] = depth, trim, start
    since = time - hold_start
    thrust += AMPLITUDE * np.sin(2.0 * math.pi * since / PERIOD)
    transient = (since <= HOLD_SETTLE + 1e-9) & (hold_start > 0.0)
    thrust[transient] += 40.0 * np.exp(-since[transient] / 30.0)  # 29 lbf still at 10 s
    thrust[time < 200.0] += 100.0 * np.sin(time[time < 200.0])  # early: must not count
    return time, thrust, command


def test_a_sinusoid_in_the_holds_gives_its_rms_whatever_the_trims_and_transients():
    time, thrust, command = _steps_with_sinusoid()
    assert holds_std(time, thrust, command, after=200.0) == pytest.approx(
        AMPLITUDE / math.sqrt(2.0), abs=1e-12)
    # The whole late run's std is the trims' and transients' spread, not smoothness.
    assert np.std(thrust[time >= 200.0]) > 10.0 * AMPLITUDE


def test_a_hold_started_before_the_late_part_counts_from_it():
    # Late part from 230 s: the hold from 200 s counts its samples 230.0 .. 250.0 s
    # (101, 10 whole periods and one sample); the others count in full.
    time, thrust, command = _steps_with_sinusoid()
    late = time >= 230.0 - 1e-9
    first = late & (time < 250.1)
    assert np.count_nonzero(first) == 101
    squares = np.sum((thrust[first] - np.mean(thrust[first])) ** 2) + 400 * AMPLITUDE ** 2 / 2
    assert holds_std(time, thrust, command, after=230.0) == pytest.approx(
        math.sqrt(squares / 501), abs=1e-12)


def test_without_a_command_change_the_run_start_is_left_out_too():
    time = np.round(np.arange(0, 300) * DT, 10)  # 0 .. 59.8 s
    signal = np.where(time <= HOLD_SETTLE, 50.0, 1.0 + 0.4 * (-1.0) ** np.arange(time.size))
    # Counted: 10.2 .. 59.8 s, 249 samples alternating 1 -/+ 0.4 (one more 0.6 than 1.4).
    mean = 1.0 - 0.4 / 249
    expected = math.sqrt(0.16 - (mean - 1.0) ** 2)
    assert holds_std(time, signal, np.full(time.size, 5.0), after=0.0) == pytest.approx(
        expected, abs=1e-12)


def test_no_counted_sample_is_nan():
    time, thrust, command = _steps_with_sinusoid()
    assert math.isnan(holds_std(time, thrust, command, after=400.0))
    # Late part entirely within 10 s of the last change (300.4 s).
    assert math.isnan(holds_std(time[:1553], thrust[:1553], command[:1553], after=301.0))
    assert math.isnan(holds_std([], [], [], after=0.0))
