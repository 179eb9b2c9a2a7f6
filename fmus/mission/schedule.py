"""A time-tabled mission: piecewise-constant depth, heading and speed commands.

The schedule is text, one row per command change, rows separated by ``;`` or
newlines, each row ``time depth heading speed`` in s, ft, deg, lbf::

    0 5 0 0; 60 6 90 2.5; 120 6 -90 2.5

At time t the commands are those of the last row whose time is <= t (the first
row before its time). Text, because FMI 2.0 has no array parameters and every
host can set a String.
"""

from dataclasses import dataclass
import bisect
import math

from ..common.angles import wrap_deg

__all__ = ["MissionRow", "MissionSchedule", "parse_schedule", "format_schedule"]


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
            time, depth, heading, speed = (float(f) for f in fields)
        except ValueError:
            raise ValueError(f"schedule row {number} {chunk!r}: not numbers") from None
        if not all(math.isfinite(v) for v in (time, depth, heading, speed)):
            raise ValueError(f"schedule row {number} {chunk!r}: values must be finite")
        if time < 0.0:
            raise ValueError(f"schedule row {number} {chunk!r}: time {time} < 0")
        if rows and time <= rows[-1].time:
            raise ValueError(f"schedule row {number} {chunk!r}: times must increase "
                             f"(previous row at {rows[-1].time} s)")
        rows.append(MissionRow(time, depth, wrap_deg(heading), speed))
    if not rows:
        raise ValueError("schedule is empty: give at least one row 'time depth heading speed'")
    return rows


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
