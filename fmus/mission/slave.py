"""FMI face of the mission schedule (thin adapter over schedule.MissionSchedule)."""

from ..common.fmi import SAMPLE_TOLERANCE, SlaveBase
from ..common.parameters import Column, Parameter, Table
from ..common.ports import MISSION_OUTPUTS
from .schedule import MissionSchedule, parse_schedule, schedule_rows

__all__ = ["MissionScheduleSlave", "SCHEDULE", "DEFAULT_ROWS"]

DEFAULT_ROWS = ((0.0, 5.0, 0.0, 0.0), (20.0, 6.0, 0.0, 0.0), (60.0, 4.0, 0.0, 0.0),
                (100.0, 5.0, 0.0, 0.0))  # [s, ft, deg, lbf]
MAX_ROWS = 64  # [-] rows of the numeric form; the text form has no limit


def _parse(text, _name):
    return [(r.time, r.depth, r.heading, r.speed) for r in parse_schedule(text)]


SCHEDULE = Table(
    "schedule", "Mission rows (time, depth, heading, speed) [s, ft, deg, lbf]",
    columns=(Column("time", "s", bounds=(0.0, None)), Column("depth", "ft"),
             Column("heading", "deg"), Column("speed", "lbf")),
    parse=_parse, max_rows=MAX_ROWS, default_rows=DEFAULT_ROWS,
    text_form="'time depth heading speed' rows separated by ';'")


class MissionScheduleSlave(SlaveBase):
    """Time-tabled depth, heading and speed commands (MissionSchedule FMU)."""

    description = ("Sea Squirt mission schedule: piecewise-constant depth [ft], heading [deg] "
                   "and speed [lbf] commands. Pure Python: needs only the host's Python 3.")

    parameters = (Parameter("sample_time", 0.2, "Sample period T", unit="s",
                            bounds=(1e-6, None)),)
    tables = (SCHEDULE,)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters()
        self.add_ports(MISSION_OUTPUTS, "output")
        self._schedule = None

    def initialize(self):
        rows = self.table_rows(SCHEDULE)
        # a row of the numeric form is named by its variables, so a host sees which to fix
        shown = None if self.schedule.strip() else [
            ", ".join(f"{SCHEDULE.cell_name(i, j)} = {v!r}" for j, v in enumerate(row, 1))
            for i, row in enumerate(rows, 1)]
        self._schedule = MissionSchedule(schedule_rows(rows, shown=shown))
        self._publish(self._schedule.at(0.0))

    def _publish(self, row):
        self.depth_command = row.depth
        self.heading_command = row.heading
        self.speed_command = row.speed

    def step(self, current_time, step_size):
        # Commands valid at the start of the step, as the timing contract asks.
        # Hosts that accumulate time in floats reach 20 s as 19.999999999999996 s;
        # a 1e-6 T tolerance (as every seasquirt FMU uses for sample instants)
        # keeps a row at 20 s from arriving one step late.
        self._publish(self._schedule.at(current_time + SAMPLE_TOLERANCE * self.sample_time))
