"""docs/beyond.md's item 4: the nominal missions and the Monte Carlo rows fly the same gyro."""

from seasquirt.beyond import GYRO_MISSIONS, GYRO_ON, GYRO_PLANT, GYRO_ROWS
from seasquirt.campaign import load_campaign
from seasquirt.scenario import builtin_scenarios


def _pairs(overrides):
    return {key: float(value) for key, value in (o.split("=") for o in overrides)}


def test_the_gyro_campaigns_fix_the_nominal_rows_gyro():
    off, on = (load_campaign(name) for _, name in GYRO_ROWS)
    assert {k: float(v) for k, v in off.fixed.items()} == _pairs(GYRO_PLANT)
    assert {k: float(v) for k, v in on.fixed.items()} == {**_pairs(GYRO_PLANT), **_pairs(GYRO_ON)}


def test_the_gyro_missions_are_built_in():
    assert {scenario for scenario, _ in GYRO_MISSIONS} <= set(builtin_scenarios())
