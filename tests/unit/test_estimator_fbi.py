"""The fast FBI window (fbi.py) against its oracle, the former numpy implementation.

:class:`FastBuoyancyIdentification` keeps the window's extremes in monotonic
deques and the regime test as a run length; :class:`NumpyFastBuoyancyIdentification`
reduces numpy rings at every check, as the supervisor did before. Both must give
the same floats, bit for bit (not to a tolerance: the average becomes c, and the
accept/reject decisions follow from the extremes), so every comparison here is
exact, signed zeros and NaN included:

- random push/check/clear sequences, with NaN, infinities and signed zeros in the
  thrust, the positions and the rates, for windows shorter and longer than numpy's
  pairwise-summation block;
- two supervisors over recorded missions, one with the oracle window swapped in:
  every output, the FBI's diagnostics and the logged messages at every sample.
"""

import math
import random
from pathlib import Path

import numpy as np
import pytest

from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.common.ports import ESTIMATOR_OUTPUTS
from seasquirt_fmus.estimator.fbi import (FastBuoyancyIdentification,
                                          NumpyFastBuoyancyIdentification)
from seasquirt_fmus.estimator.supervisor import (EstimatorConfig, EstimatorSupervisor,
                                                  THESIS_DEPTH_ESTIMATOR)

from .test_estimator_ekf_float import (DEPTH_PLANT_WITH_BUOYANCY, HEADING_PLANT, _depth_commands,
                                       record_reduced)
from .test_estimator_closed_loop import random_square

ESTIMATOR_INPUT = (Path(__file__).resolve().parents[2] / "fmus" / "estimator"
                   / "SeaSquirtEstimator_in.csv")
_SPECIALS = (math.nan, math.inf, -math.inf, 0.0, -0.0)


def same(a, b) -> bool:
    """Bit-identical for floats (NaN equals NaN, 0.0 differs from -0.0); == otherwise."""
    if isinstance(a, float) or isinstance(b, float):
        a, b = float(a), float(b)
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b


def _diagnostics(fbi):
    return (fbi.last_average, fbi.last_stillness, fbi.last_rejection, fbi.last_regime,
            fbi.count, fbi.filled, fbi.index)


@pytest.mark.parametrize("seed", range(6))
def test_random_sequences_match_the_oracle_bit_for_bit(seed):
    rnd = random.Random(seed)
    for _ in range(25):
        window = rnd.choice((2, 3, 8, 9, 80, 129, 300))
        arguments = (window, rnd.choice((0.5, 1e9)), rnd.choice((0.0, 0.2)),
                     rnd.choice((math.inf, 2.0)))
        fast = FastBuoyancyIdentification(*arguments)
        oracle = NumpyFastBuoyancyIdentification(*arguments)
        special_share = rnd.choice((0.0, 0.001, 0.02))
        regime = rnd.choice((1, -1))

        def value(scale):
            if rnd.random() < special_share:
                return rnd.choice(_SPECIALS)
            # rounded values give ties in the extremes
            return rnd.choice((rnd.gauss(0.0, scale), round(rnd.gauss(0.0, scale), 1)))

        for n in range(rnd.randint(1, 1500)):
            if rnd.random() < 0.01:
                fast.clear()
                oracle.clear()
                continue
            pushed = (value(1.0), value(0.1), value(0.1),
                      rnd.choice((1, -1, 0)) if rnd.random() < 0.05 else regime)
            checked = (value(0.1), value(0.1), value(1.0), rnd.choice((None, 0.15, 1e9)))
            with np.errstate(invalid="ignore"):  # the oracle's reductions of inf - inf
                fast.push(*pushed)
                oracle.push(*pushed)
                results = fast.check(*checked), oracle.check(*checked)
            assert (results[0] is None) == (results[1] is None), (n, pushed, checked)
            assert results[0] is None or same(results[0], results[1]), n
            assert same(_diagnostics(fast), _diagnostics(oracle)), n


def test_the_average_is_numpys_mean_of_the_ring():
    # The fast path divides numpy's sum by the count; np.mean does the same in
    # double precision. A running sum would not be this float (pairwise summation).
    rng = np.random.default_rng(3)
    for window in (2, 7, 80, 128, 129, 1000):
        values = rng.standard_normal(window) * 10.0 ** rng.integers(-8, 8, window)
        fbi = FastBuoyancyIdentification(window, 1e9, 0.0)
        for v in values:
            fbi.push(float(v), 0.0, 0.0)
        fbi.check(0.0, 0.0, 0.0)
        assert same(fbi.last_average, float(np.mean(values)))


# -- two supervisors over recorded missions, one with the oracle window -----------------------

def _with_oracle_window(supervisor):
    fbi = supervisor.fbi
    supervisor.fbi = NumpyFastBuoyancyIdentification(fbi.window, fbi.stillness_limit,
                                                     fbi.min_change, fbi.thrust_spread_limit)
    return supervisor


def replay_against_oracle_window(config, rows):
    """Both supervisors over ``rows``; asserts every output equal bit for bit, returns FBI counts."""
    tested = EstimatorSupervisor(config)
    oracle = _with_oracle_window(EstimatorSupervisor(config))
    assert type(tested.fbi) is FastBuoyancyIdentification
    names = [port.name for port in ESTIMATOR_OUTPUTS]
    for n, row in enumerate(rows):
        tested.sample(*row)
        oracle.sample(*row)
        for name in names:
            assert same(getattr(tested, name), getattr(oracle, name)), (n, name)
        assert same(_diagnostics(tested.fbi), _diagnostics(oracle.fbi)), n
        assert tested.drain_messages() == oracle.drain_messages(), n
    assert tested.fbi_times == oracle.fbi_times
    return tested.fbi.count


def _estimator_input():
    table = np.genfromtxt(ESTIMATOR_INPUT, delimiter=",", names=True)
    return list(zip(*(table[name].tolist() for name in ("measurement", "control", "command"))))


def test_the_reference_run_matches_with_the_oracle_window():
    replay_against_oracle_window(EstimatorConfig(channel="depth"), _estimator_input())


@pytest.mark.parametrize("label, config, corrections", [
    ("defaults", EstimatorConfig(), 0),  # the windows cross the dead band or are not still
    ("thesis estimator, FBI on every quiet window", EstimatorConfig(**THESIS_DEPTH_ESTIMATOR), 1),
    ("FBI restarts adaptation, frozen bound .5",
     EstimatorConfig(fbi_restarts_adaptation=True, fbi_frozen_stillness_limit=0.5), 0),
])
def test_depth_missions_match_with_the_oracle_window(label, config, corrections):
    rows = record_reduced(config, _depth_commands(samples=2000), plant=DEPTH_PLANT_WITH_BUOYANCY,
                          noise=0.02, position=5.0)
    made = replay_against_oracle_window(config, rows)
    print(f"{label}: {made} FBI corrections over {len(rows)} samples")
    assert made >= corrections


def test_heading_mission_matches_with_the_oracle_window():
    config = EstimatorConfig(channel="heading")
    commands = np.array([wrap_deg(180.0 + x) for x in random_square(5, 2000, 100, 400, 15.0)])
    rows = record_reduced(config, commands, plant=HEADING_PLANT, quantum=0.1, position=170.0,
                          pd_gains=(0.15, 0.25), wrap=True)
    made = replay_against_oracle_window(config, rows)
    print(f"heading: {made} FBI corrections over {len(rows)} samples")
