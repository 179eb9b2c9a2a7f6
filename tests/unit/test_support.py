"""The tests' own helpers (tests/support.py): the eq. 2.2.2 oracle and the scenario changes."""

import numpy as np
import pytest

from seasquirt_fmus.common.reduced_model import (DEPTH_IDENTIFIED, HEADING_NOMINAL,
                                                 reduced_model_step, reduced_step)
from tests.support import T, oracle_reduced_step, scenario_of


@pytest.mark.parametrize("model", [DEPTH_IDENTIFIED, HEADING_NOMINAL], ids=["depth", "heading"])
def test_the_oracle_and_the_product_agree_bit_for_bit_inside_the_drag_range(model):
    """Two writings of eq. 2.2.2: the product's must give the oracle's floats where its
    drag guard (|w| <= a1 / |a2|) does not act."""
    rng = np.random.default_rng(7)
    limit = model.a1 / abs(model.a2)  # [ft/s] or [deg/s]
    for _ in range(2000):
        position, thrust = rng.uniform(-20.0, 20.0), rng.uniform(-6.0, 6.0)
        rate = rng.uniform(-limit, limit)
        parameters = dict(b1=model.b1, a1=model.a1, a2=model.a2, b2=model.b2)
        oracle = oracle_reduced_step(position, rate, thrust + model.c, **parameters)
        product = reduced_model_step(position, rate, thrust + model.c, sample_time=T,
                                     **parameters)
        assert product == (*oracle, True)
        assert reduced_step(position, rate, thrust, model, T) == oracle


def test_the_oracle_is_eq_2_2_2_on_a_hand_worked_step():
    # d = 1 + 0.2 * 0.5 + 0.002 * 2 = 1.104 ft; w = 0.9 * 0.5 - 0.2 * 0.25 + 0.02 * 2 = 0.44 ft/s
    d, w = oracle_reduced_step(1.0, 0.5, 2.0, b1=0.002, a1=0.9, a2=-0.2, b2=0.02)
    assert (d, w) == (pytest.approx(1.104, abs=1e-15), pytest.approx(0.44, abs=1e-15))


def test_scenario_of_applies_overrides_stop_time_and_experiment_changes():
    scenario = scenario_of("depth-step", stop_time=20.0, seed=3,
                           overrides={"plant.initial_depth": 7.0})
    assert scenario.experiment.stop_time == 20.0 and scenario.experiment.seed == 3
    assert scenario.components["plant"].parameters["initial_depth"] == 7.0
    as_strings = scenario_of(scenario, overrides=["plant.initial_depth=8.0"])
    assert as_strings.components["plant"].parameters["initial_depth"] == 8.0
    assert as_strings.experiment == scenario.experiment
