"""The learning study's ceiling: fit-and-fix on a synthetic record with known parameters."""

import math

import numpy as np
import pytest

from seasquirt.studies.ceiling import (CALIBRATED_PLANT, FIXED_ESTIMATOR, calibrated, fit_ceiling,
                               fixed_at)
from seasquirt.scenario import load_scenario
from seasquirt_fmus.common.reduced_model import ReducedParameters, reduced_step
from tests.support import T

TRUE = ReducedParameters(b1=0.003, a1=0.92, a2=-0.15, b2=0.045, c=-0.27)


def _record(parameters=TRUE, stop=400.0, seed=4, hold_pattern=(0.0,)):
    """A closed loop on eq. 2.2.2: PD with a known bias, dithered so every regressor varies.

    Rows as the plant records them: ``held[N + 1]`` is the command held over
    [N T, (N+1) T); the random dither stops 20 s into each hold, so the last part
    of every hold is quiet (w -> 0, u -> -c exactly), or carries the repeating
    thrust offsets ``hold_pattern``.
    """
    rng = np.random.default_rng(seed)
    time = np.round(np.arange(0.0, stop, T), 10)
    command = np.select([time < 50, time < 150, time < 250, time < 330],
                        [5.0, 6.0, 4.0, 7.0], 5.0)
    depth, rate, held = np.zeros(time.size), np.zeros(time.size), np.zeros(time.size)
    depth[0], last_change = 5.0, 0.0
    for n in range(time.size - 1):
        if n and command[n] != command[n - 1]:
            last_change = time[n]
        dither = (rng.normal(0.0, 0.5) if time[n] - last_change < 20.0
                  else hold_pattern[n % len(hold_pattern)])
        u = 6.0 * (command[n] - depth[n]) - 12.0 * rate[n] - parameters.c + dither
        u = float(np.clip(u, -5.0, 5.0))
        depth[n + 1], rate[n + 1] = reduced_step(depth[n], rate[n], u, parameters, T)
        held[n + 1] = u
    return time, depth, rate, held, command


def test_fit_recovers_the_reduced_parameters_and_c_from_the_quiet_holds():
    fit = fit_ceiling(*_record())
    assert fit.b1 == pytest.approx(TRUE.b1, rel=1e-6)
    assert fit.a1 == pytest.approx(TRUE.a1, rel=1e-6)
    assert fit.a2 == pytest.approx(TRUE.a2, rel=1e-4)
    assert fit.b2 == pytest.approx(TRUE.b2, rel=1e-6)
    assert fit.c == pytest.approx(TRUE.c, abs=1e-3)  # median hold thrust: u + c = 0
    assert fit.c_intercept == pytest.approx(TRUE.c, abs=1e-6)  # exact model: both agree
    assert fit.quiet_samples > 100


def test_c_comes_from_the_holds_not_the_intercept():
    # A thruster bias the model does not have (a dead band crossing, say) shifts the
    # intercept; the holds still give the thrust that holds the vehicle.
    time, depth, rate, held, command = _record()
    skewed = held.copy()
    moving = np.abs(rate) > 0.02
    skewed[1:][moving[:-1]] += 0.05  # recorded commands while moving, 0.05 lbf off
    fit = fit_ceiling(time, depth, rate, skewed, command)
    assert fit.c == pytest.approx(TRUE.c, abs=1e-3)
    # The intercept is 0.008 lbf off here: about 0.04 ft of steady error with a1 near 1.
    assert abs(fit.c_intercept - TRUE.c) > 0.005


def test_c_is_the_mean_hold_thrust_not_the_median():
    # A loop that dithers during holds, one sample up by 0.2 lbf and four down by
    # 0.05 (zero mean), as the adaptive loop toggles between thrust levels: the
    # median hold thrust is a level, 0.03 lbf off; the mean is the hold thrust.
    time, depth, rate, held, command = _record(hold_pattern=(0.2, -0.05, -0.05, -0.05, -0.05))
    fit = fit_ceiling(time, depth, rate, held, command)
    assert fit.c == pytest.approx(TRUE.c, abs=2e-3)
    quiet_median = -np.median(held[1:][(np.abs(rate[:-1]) < 0.01) & (time[:-1] >= 100.0)])
    assert abs(quiet_median - TRUE.c) > 0.02


def test_rows_before_fit_start_are_not_used():
    time, depth, rate, held, command = _record()
    garbage = held.copy()
    garbage[time <= 100.0] = 99.0  # only u(N) for N at t >= 100 s (held[N + 1]) counts
    fit = fit_ceiling(time, depth, rate, garbage, command)
    assert fit.b2 == pytest.approx(TRUE.b2, rel=1e-6) and fit.c == pytest.approx(TRUE.c, abs=1e-3)


def test_without_a_quiet_hold_c_falls_back_to_the_intercept():
    time, depth, rate, held, command = _record()
    fit = fit_ceiling(time, depth, rate, held, command, quiet_rate=0.0)
    assert fit.quiet_samples == 0 and fit.c == fit.c_intercept


def test_fixed_scenario_starts_at_the_fit_with_adaptation_off():
    scenario = load_scenario("autonomous")
    fit = fit_ceiling(*_record())
    fixed = fixed_at(calibrated(scenario), fit)
    plant = fixed.components["plant"].parameters
    estimator = fixed.components["estimator_depth"].parameters
    assert plant["vertical_forward_setpoint_error"] == CALIBRATED_PLANT[
        "vertical_forward_setpoint_error"] == 0.0
    assert plant["net_buoyancy"] == scenario.components["plant"].parameters["net_buoyancy"]
    for name, value in FIXED_ESTIMATOR.items():
        assert estimator[name] == value
    assert estimator["b2_initial"] == fit.b2 and estimator["c_initial"] == fit.c
    assert all(estimator[f"q_{p}"] == 0.0 for p in ("b1", "a1", "a2", "b2", "c"))
    # The input scenario is not changed.
    assert "q_b1" not in scenario.components["estimator_depth"].parameters
    assert scenario.components["plant"].parameters["vertical_forward_setpoint_error"] == 1.8
    assert not math.isnan(fit.a1)
