"""Speed as a scheduled variable through the FMUs.

`autonomous-speeds`, seed 1, its first two segments: autonomous's schedule at
2 ft/s, then at 1 ft/s. With the estimators not told the speed
(`speed_schedule` = "off"), 2 of the 4 late depth steps of the 1 ft/s segment
meet the spec; told it (the scenario's "recall"), all 4. The runs are
bit-reproducible, so the counts are exact; docs/beyond.md has seeds 1-5.
"""

import pytest

from seasquirt.metrics import spec_compliance
from tests.support import fly

pytestmark = pytest.mark.integration

SEGMENT = 480.0  # [s]


def _slow_segment_in_spec(overrides=()):
    result = fly("autonomous-speeds", stop_time=2 * SEGMENT, overrides=overrides)
    compliance = spec_compliance(result.time, result["plant.depth"],
                                 result["mission.depth_command"], after=SEGMENT + 200.0)
    assert compliance.steps == 4
    return compliance.steps_met, result


@pytest.mark.slow  # four 480 s missions: about 50 s
def test_told_the_speed_the_loop_meets_the_slow_segments_steps(built_fmus):
    frozen, _ = _slow_segment_in_spec([f"estimator_{c}.speed_schedule=off"
                                       for c in ("depth", "heading")])
    told, result = _slow_segment_in_spec()
    assert (frozen, told) == (2, 4)
    # the second segment is flown at 1 ft/s: 0.42 lbf per thruster (eq. 6.2.3)
    assert result["mission.speed_command"][-1] == pytest.approx(0.42)
