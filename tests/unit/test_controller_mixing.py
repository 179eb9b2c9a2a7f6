"""Eq. 6.2.3 with heading priority at the per-thruster limit (Section 6.2.1)."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.controller.law_common import position_error
from seasquirt_fmus.controller.mixing import mix_heading

LIMIT = 5.0  # [lbf] per thruster


@settings(max_examples=2000, deadline=None)
@given(differential=st.floats(-5.0, 5.0), speed=st.floats(-1e6, 1e6),
       limit=st.floats(0.1, 20.0))
def test_never_exceeds_the_thruster_limit_and_keeps_delta_t(differential, speed, limit):
    differential = max(-2 * limit, min(2 * limit, differential))
    applied, port, starboard = mix_heading(differential, speed, limit)
    assert abs(port) <= limit and abs(starboard) <= limit
    assert applied == port - starboard
    assert applied == pytest.approx(differential, abs=1e-12 * max(1.0, limit))
    offset = (port + starboard) / 2
    # Speed yields: same sign, never larger, and untouched when it fits.
    assert offset * speed >= 0 and abs(offset) <= abs(speed) + 1e-12
    if abs(differential) / 2 + abs(speed) <= limit:
        assert offset == pytest.approx(speed, abs=1e-12)
    else:
        assert abs(port) == pytest.approx(limit) or abs(starboard) == pytest.approx(limit)


@settings(max_examples=500, deadline=None)
@given(differential=st.floats(-1e6, 1e6), speed=st.floats(-1e6, 1e6))
def test_even_an_oversized_delta_t_stays_within_each_thruster(differential, speed):
    applied, port, starboard = mix_heading(differential, speed, LIMIT)
    assert abs(port) <= LIMIT and abs(starboard) <= LIMIT
    assert abs(applied) <= 2 * LIMIT


def test_thesis_example_half_speed_and_a_turn():
    """speed 2.5 lbf (50 %, Section 6.2.1): dT = 5 fits exactly; dT = 5 at speed 4 makes
    speed yield to 2.5 so the turn keeps its full differential."""
    assert mix_heading(5.0, 2.5, LIMIT) == (5.0, 5.0, 0.0)
    assert mix_heading(5.0, 4.0, LIMIT) == (5.0, 5.0, 0.0)
    assert mix_heading(-3.0, -4.0, LIMIT) == (-3.0, -5.0, -2.0)  # speed -4 yields to -3.5
    assert mix_heading(1.0, 1.0, LIMIT) == (1.0, 1.5, 0.5)


def test_heading_error_wraps_the_short_way():
    """From 170 deg to -170 deg is a 20 deg clockwise turn (Section 6.2.1)."""
    assert position_error(-170.0, 170.0, wrap=True) == pytest.approx(20.0)
    assert position_error(170.0, -170.0, wrap=True) == pytest.approx(-20.0)
    assert position_error(180.0, -180.0, wrap=True) == 0.0
    assert position_error(-170.0, 170.0, wrap=False) == -340.0
    assert wrap_deg(position_error(90.0, -90.0, wrap=True)) == 180.0


@settings(max_examples=2000, deadline=None)
@given(differential=st.floats(-1e3, 1e3), speed=st.floats(-1e3, 1e3),
       limit=st.floats(0.1, 20.0), reserve_share=st.floats(0.01, 1.0))
def test_speed_priority_keeps_the_offset_and_limits_delta_t(differential, speed, limit,
                                                            reserve_share):
    reserve = reserve_share * limit
    applied, port, starboard = mix_heading(differential, speed, limit, priority="speed",
                                           turn_reserve=reserve)
    tolerance = 1e-12 * max(1.0, limit, abs(speed), abs(differential))
    assert abs(port) <= limit and abs(starboard) <= limit
    assert applied == port - starboard
    offset = (port + starboard) / 2
    # the offset is the speed, up to leaving the reserve for the turn
    assert offset == pytest.approx(max(-(limit - reserve), min(limit - reserve, speed)),
                                   abs=tolerance)
    # Delta T is what was asked, up to what fits beside the offset (never less than 2 R)
    room = limit - abs(offset)
    assert applied == pytest.approx(max(-2 * room, min(2 * room, differential)), abs=2 * tolerance)
    assert abs(applied) >= min(abs(differential), 2 * reserve) - 2 * tolerance


def test_both_priorities_split_alike_when_everything_fits():
    for differential, speed in ((1.0, 1.68), (-5.0, 1.68), (2.4, 3.78), (0.0, 4.0)):
        assert mix_heading(differential, speed, LIMIT, priority="speed") == \
            mix_heading(differential, speed, LIMIT)


def test_a_full_turn_at_3_ft_s_under_each_priority():
    """3.78 lbf per thruster (eq. 6.2.3 at 3 ft/s) beside a full turn, Delta T = -5 lbf."""
    # the thesis's rule: the offset yields to 2.5 lbf, a third of the forward thrust lost
    assert mix_heading(-5.0, 3.78, LIMIT) == (-5.0, 0.0, 5.0)
    # speed priority: the offset stays, the turn gets 2 (5 - 3.78) lbf
    applied, port, starboard = mix_heading(-5.0, 3.78, LIMIT, priority="speed")
    assert (port + starboard) / 2 == pytest.approx(3.78)
    assert applied == pytest.approx(-2.44) and starboard == pytest.approx(5.0)
    # at 4 ft/s (6.72 lbf, beyond the limit) the reserve still turns: 1 lbf each side
    assert mix_heading(-5.0, 6.72, LIMIT, priority="speed") == (-2.0, 3.0, 5.0)
