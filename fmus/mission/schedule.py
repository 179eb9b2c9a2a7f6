"""A time-tabled mission: piecewise-constant depth, heading and speed commands.

The schedule is text, one row per command change, rows separated by ``;`` or
newlines, each row ``time depth heading speed`` in s, ft, deg, lbf::

    0 5 0 0; 60 6 90 2.5; 120 6 -90 2.5

At time t the commands are those of the last row whose time is <= t (the first
row before its time). The FMU also takes the rows as numbers
(``schedule_rows`` and ``schedule[i,j]``), for hosts that set no Strings; both
forms obey the rules of :func:`schedule_rows`.
"""

from dataclasses import dataclass
import bisect
import math

from ..common.angles import wrap_deg

__all__ = ["MissionRow", "MissionSchedule", "parse_schedule", "schedule_rows",
           "format_schedule"]


@dataclass(frozen=True)
class MissionRow:
    time: float  # [s]
    depth: float  # [ft] positive down
    heading: float  # [deg] wrapped to (-180, 180]
    speed: float  # [lbf] forward thrust offset per horizontal thruster (eq. 6.2.3)


def parse_schedule(text: str) -> list:
    """Parse schedule text into rows sorted by time; ValueError names the bad row."""
    rows = []
    chunks = [c.strip() for c in text.replace("\n", ";").split(";")]
    for number, chunk in enumerate((c for c in chunks if c), start=1):
        fields = chunk.replace(",", " ").split()
        if len(fields) != 4:
            raise ValueError(f"schedule row {number} {chunk!r}: expected 4 numbers "
                             f"(time depth heading speed), got {len(fields)}")
        try:
            rows.append(tuple(float(f) for f in fields))
        except ValueError:
            raise ValueError(f"schedule row {number} {chunk!r}: not numbers") from None
    return schedule_rows(rows, shown=[c for c in chunks if c])


def schedule_rows(rows, shown=None) -> list:
    """Check rows of (time, depth, heading, speed) and make them MissionRows.

    The text and the numeric form of the FMU obey the same rules: finite values,
    times >= 0 and increasing, at least one row. ``shown`` is how each row is
    named in a message (its text, or its FMU variables); by default the numbers.
    """
    checked = []
    for number, row in enumerate(rows, start=1):
        chunk = shown[number - 1] if shown else " ".join(f"{v:g}" for v in row)
        time, depth, heading, speed = row
        if not all(math.isfinite(v) for v in (time, depth, heading, speed)):
            raise ValueError(f"schedule row {number} {chunk!r}: values must be finite")
        if time < 0.0:
            raise ValueError(f"schedule row {number} {chunk!r}: time {time} < 0")
        if checked and time <= checked[-1].time:
            previous = shown[number - 2] if shown else f"at {checked[-1].time} s"
            raise ValueError(f"schedule row {number} {chunk!r}: times must increase "
                             f"(previous row {previous!r})")
        checked.append(MissionRow(time, depth, wrap_deg(heading), speed))
    if not checked:
        raise ValueError("schedule is empty: give at least one row 'time depth heading speed'")
    return checked


def format_schedule(rows) -> str:
    """Inverse of :func:`parse_schedule` for rows of (time, depth, heading, speed)."""
    return "; ".join(" ".join(f"{v:g}" for v in row) for row in rows)


class MissionSchedule:
    """Commands at time t from a parsed schedule (step changes, no ramps)."""

    def __init__(self, rows):
        self.rows = list(rows)
        self._times = [row.time for row in self.rows]

    def at(self, time: float) -> MissionRow:
        index = bisect.bisect_right(self._times, time) - 1
        return self.rows[max(index, 0)]
