"""Mission schedule parsing and lookup."""

import pytest

from seasquirt_fmus.mission.schedule import MissionSchedule, format_schedule, parse_schedule


def test_commands_hold_until_the_next_row():
    schedule = MissionSchedule(parse_schedule("0 5 0 0; 10 6 170 1\n20 4 190 2"))
    assert schedule.at(0.0).depth == 5
    assert schedule.at(9.999).depth == 5
    assert schedule.at(10.0).depth == 6
    assert schedule.at(25.0).heading == -170  # 190 deg wrapped to (-180, 180]
    assert schedule.at(-1.0).depth == 5  # before the first row: the first row


@pytest.mark.parametrize("text, fragment", [
    ("", "empty"),
    ("0 5 0", "expected 4 numbers"),
    ("0 5 0 0; 10 x 0 0", "row 2"),
    ("0 5 0 0; 0 6 0 0", "times must increase"),
    ("-1 5 0 0", "< 0"),
    ("0 nan 0 0", "finite"),
])
def test_bad_schedules_name_the_row(text, fragment):
    with pytest.raises(ValueError, match=fragment):
        parse_schedule(text)


def test_format_round_trips():
    rows = [(0, 5, 0, 0), (10, 6, 90, 2.5)]
    parsed = parse_schedule(format_schedule(rows))
    assert [(r.time, r.depth, r.heading, r.speed) for r in parsed] == rows
