"""The estimator's parameter declarations (config.py) and what is generated from them."""

from dataclasses import fields
import re

import pytest

from seasquirt_fmus.estimator import config, supervisor
from seasquirt_fmus.estimator.config import (CHANNEL_DEFAULTS, SENTINEL, EstimatorConfig,
                                             channel_default)

from tests.design_tables import ESTIMATOR_README, block_pattern, parameter_table, parts_table


def readme_block(name="parameters"):
    match = block_pattern(name).search(ESTIMATOR_README.read_text())
    return None if match is None else match.group(2).rstrip("\n")


def test_readme_options_table_is_current():
    block = readme_block("parts")
    assert block is not None, "fmus/estimator/readme.md lacks its generated:parts block"
    assert block == parts_table(), (
        "fmus/estimator/readme.md's options table is stale: run `python -m tests.design_tables`")


def test_readme_parameter_table_is_current():
    block = readme_block()
    assert block is not None, "fmus/estimator/readme.md lacks its generated:parameters block"
    assert block == parameter_table(), (
        "fmus/estimator/readme.md's parameter table is stale: run "
        "`python -m tests.design_tables`")


def test_every_parameter_has_one_row():
    rows = readme_block().splitlines()[2:]
    assert [re.match(r"\| `(\w+)` \|", row).group(1) for row in rows] == \
        [spec.name for spec in fields(EstimatorConfig)]


def test_channel_defaulted_fields_are_the_sentinel_ones_with_their_values():
    for spec in fields(EstimatorConfig):
        if spec.metadata["channel_default"]:
            assert spec.default == SENTINEL, spec.name
            for channel in CHANNEL_DEFAULTS:
                resolved = EstimatorConfig(channel=channel).resolved()
                assert getattr(resolved, spec.name) == channel_default(spec, channel)


def test_a_stated_depth_default_is_the_declared_one():
    # descriptions carry the depth default for the modelDescription's reader; they
    # drifted from CHANNEL_DEFAULTS once (q_b1 ... q_c, q_forward_error)
    for spec in fields(EstimatorConfig):
        stated = re.search(r"depth (\.?\d[\d.]*)", spec.metadata["description"])
        if spec.metadata["channel_default"] and stated:
            assert float(stated.group(1)) == channel_default(spec, "depth"), spec.name


def _outside(valid):
    """A value just outside a declared range."""
    comparison = re.match(r"^(>=|>) (\S+)$", valid)
    if comparison:
        bound = float(comparison.group(2))
        return bound if comparison.group(1) == ">" else bound - 1.0
    low = float(re.match(r"^[\[(](\S+),", valid).group(1))
    return low if valid.startswith("(") else low - 1.0


@pytest.mark.parametrize("spec", [s for s in fields(EstimatorConfig) if s.metadata["valid"]],
                         ids=lambda spec: spec.name)
def test_each_range_is_enforced_naming_the_parameter_and_value(spec):
    value = _outside(spec.metadata["valid"])
    if isinstance(spec.default, int):
        value = int(value)
    also = spec.metadata["also"]
    if value == SENTINEL and (spec.default == SENTINEL or (also and also[0] == value)):
        value = -2.0  # -1 would take the default or its accepted meaning
    with pytest.raises(ValueError, match=rf"parameter {spec.name} = {re.escape(repr(value))} "):
        EstimatorConfig(**{spec.name: value}).resolved()


def test_supervisor_reexports_the_configuration():
    for name in ("EstimatorConfig", "CHANNEL_DEFAULTS", "THESIS_DEPTH_ESTIMATOR",
                 "LEARNING_Q_DEPTH", "SENTINEL", "RESIDUAL_SOURCES"):
        assert getattr(supervisor, name) is getattr(config, name)
