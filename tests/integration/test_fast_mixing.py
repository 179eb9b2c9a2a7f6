"""Turns at speed through the FMUs: `autonomous-fast` (3 ft/s), seed 1, 480 s.

With the thesis's heading priority a full turn takes a third of the forward
thrust; the vehicle slows from 2.89 to 2.2 ft/s and no late depth step meets
the spec. Speed priority in the heading controller's mixing keeps the forward
thrust (surge stays above 2.75 ft/s); with the pitch term's rate also fed back
to the depth laws, every late depth step meets it, and every heading step
still does. The runs are bit-reproducible, so the counts are exact;
docs/beyond.md has seeds 1-5 and 200 Monte Carlo vehicles.
"""

import numpy as np
import pytest

from seasquirt.metrics import CHANNELS, SPEC_UNITS, spec_compliance
from tests.support import fly

pytestmark = pytest.mark.integration

OPTIONS = ("controller_heading.mixing_priority=speed", "estimator_depth.pitch_rate_feedback=1")


def _fly(overrides=()):
    result = fly("autonomous-fast", overrides=overrides)
    met = {}
    for channel in ("depth", "heading"):
        measured, command, _, _ = CHANNELS[channel]
        compliance = spec_compliance(result.time, result[measured], result[command],
                                     angle=channel == "heading", unit=SPEC_UNITS[channel])
        assert compliance.steps == 4
        met[channel] = compliance.steps_met
    slowest = float(np.min(result["plant.surge_speed"][result.time >= 200.0]))
    return met, slowest


def test_speed_priority_and_the_pitch_rate_fly_3_ft_s_to_the_spec(built_fmus):
    thesis, thesis_slowest = _fly()
    improved, improved_slowest = _fly(OPTIONS)
    assert thesis == {"depth": 0, "heading": 4} and thesis_slowest < 2.3  # [ft/s]
    assert improved == {"depth": 4, "heading": 4} and improved_slowest > 2.75
