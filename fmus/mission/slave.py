"""FMI face of the mission schedule (thin adapter over schedule.MissionSchedule)."""

from ..common.fmi import SAMPLE_TOLERANCE, SlaveBase
from ..common.ports import MISSION_OUTPUTS
from .schedule import MissionSchedule, parse_schedule

DEFAULT_SCHEDULE = "0 5 0 0; 20 6 0 0; 60 4 0 0; 100 5 0 0"


class MissionScheduleSlave(SlaveBase):
    """Time-tabled depth, heading and speed commands (MissionSchedule FMU)."""

    description = ("Sea Squirt mission schedule: piecewise-constant depth [ft], heading [deg] "
                   "and speed [lbf] commands. Pure Python: needs only the host's Python 3.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("schedule", DEFAULT_SCHEDULE, type_="String",
                           description="Rows 'time depth heading speed' [s ft deg lbf] "
                                       "separated by ';'")
        self.add_parameter("sample_time", 0.2, "s", "Sample period T", bounds=(1e-6, None))
        self.add_ports(MISSION_OUTPUTS, "output")
        self._schedule = None

    def initialize(self):
        self._schedule = MissionSchedule(parse_schedule(self.schedule))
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
