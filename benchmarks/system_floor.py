"""The FMI floor of the autonomous system: pass-through FMUs with the real port tables.

The same six components, ports and connections as the scenario, built from trivial
pythonfmu slaves (ports from fmus/common/ports.py, built like tests/probe.py from a
throw-away source tree): what the FMI boundary and a master cost with no model behind.
"""

from __future__ import annotations

from pathlib import Path

from seasquirt.scenario import Component, Scenario


FLOOR_SLAVES = '''\
"""Pass-through FMUs with the port tables of the real ones: the cost of FMI alone."""
from pythonfmu.enums import Fmi2Variability

from ..common.fmi import SlaveBase
from ..common.ports import (CONTROLLER_INPUTS, CONTROLLER_OUTPUTS, ESTIMATOR_INPUTS,
                            ESTIMATOR_OUTPUTS, MISSION_OUTPUTS, PLANT_INPUTS, PLANT_OUTPUTS)


class FloorMission(SlaveBase):
    description = "Floor: the mission's ports, constant commands"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(MISSION_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.depth_command = 5.0


class FloorEstimator(SlaveBase):
    description = "Floor: the estimator's ports, measurement passed through"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(ESTIMATOR_INPUTS, "input")
        self.add_ports(ESTIMATOR_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.state_estimate = self.measurement


class FloorController(SlaveBase):
    description = "Floor: the controllers' ports, estimate passed through"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(CONTROLLER_INPUTS, "input")
        self.add_ports(CONTROLLER_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.control = self.state_estimate


class FloorPlant(SlaveBase):
    description = "Floor: the plant's ports, command echoed"
    input_variability = Fmi2Variability.continuous
    output_variability = Fmi2Variability.continuous

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_ports(PLANT_INPUTS, "input")
        self.add_ports(PLANT_OUTPUTS, "output")

    def step(self, current_time, step_size):
        self.thrust_vertical_held = self.thrust_vertical
'''

FLOOR_MODELS = {"MissionSchedule": "FloorMission", "SeaSquirtEstimator": "FloorEstimator",
                "PolePlacementController": "FloorController", "SeaSquirtPlant": "FloorPlant"}


def build_floor(tmp: Path) -> dict:
    """Build the four floor FMUs in a child process (as tests/probe.py does)."""
    from tests.probe import build_in_subprocess, source_tree

    source = tmp / "floor_src" / "fmus"
    floor = source_tree(source, "floor")
    (floor / "slave.py").write_text(FLOOR_SLAVES)
    (floor / "fmus.toml").write_text("".join(
        f'[[fmu]]\nmodel_name = "{name}"\nslave = "floor.slave:{name}"\n'
        f'packages = ["common", "floor"]\n\n' for name in FLOOR_MODELS.values()))
    return build_in_subprocess(dest_dir=tmp / "floor_fmus", source_dir=source)


def floor_scenario(scenario: Scenario, floor: dict) -> Scenario:
    """The same components, order and connections on the floor FMUs, no parameters."""
    components = {n: Component(n, str(floor[FLOOR_MODELS[c.fmu]]), {})
                  for n, c in scenario.components.items()}
    return Scenario(scenario.name + "-floor", "FMI floor", scenario.experiment, components,
                    scenario.connections, scenario.order, scenario.record, scenario.source)


