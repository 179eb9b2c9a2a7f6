"""The plant FMU alone, fed the inputs it gets in the mission: its doStep, compiled or Python core.

:func:`plant_inputs` flies the scenario under the plain fmpy master
(:class:`~benchmarks.system_masters.PlainFmpyMaster`) and keeps, step by step, the
values the plant's setters were given; :class:`PlantAlone` is the scenario's plant
component on its own (same FMU, parameters, seed and sample time) replaying them
through fmpy's FMU2Slave: set its inputs, doStep, get its outputs, as the plain
master does. Two of them, ``compiled_core`` true and false, replay the same inputs
in alternating blocks (:func:`time_plant_cores`), so a change of the machine's load
hits both alike; only the doStep calls are timed (thread CPU time).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from fmpy import read_model_description

from seasquirt.master import resolve_fmu
from seasquirt.scenario import Scenario, apply_overrides

from benchmarks.system_masters import PlainFmpyMaster, load_component

PLANT = "plant"  # the plant's component name in the built-in scenarios
BLOCK = 50  # steps each core flies before the other takes over


def compiled_core_parameter(scenario: Scenario, fmu_dir=None) -> bool:
    """Whether the scenario's plant FMU has the Boolean parameter ``compiled_core``."""
    description = read_model_description(str(resolve_fmu(scenario.components[PLANT].fmu,
                                                          fmu_dir)))
    return any(v.name == "compiled_core" for v in description.modelVariables)


def with_core(scenario: Scenario, compiled: bool) -> Scenario:
    """The scenario with its plant's ``compiled_core`` set."""
    return apply_overrides(scenario, [f"{PLANT}.compiled_core={str(compiled).lower()}"])


def plant_inputs(scenario: Scenario, steps: int, fmu_dir=None) -> list:
    """Per step, the values of each of the plant's setters in the scenario's first ``steps``."""
    master = PlainFmpyMaster(scenario.with_experiment(
        stop_time=scenario.experiment.start_time + steps * scenario.experiment.communication_step),
        fmu_dir=fmu_dir)
    try:
        master.initialize()
        flat = master.run(capture=PLANT)
        setters = len(master.plan[master.scenario.order.index(PLANT)][1])
    finally:
        master.close()
    return [flat[n * setters:(n + 1) * setters] for n in range(len(flat) // setters)]


class PlantAlone:
    """The scenario's plant component alone, replaying recorded inputs (module docstring).

    Parameters
    ----------
    scenario : Scenario
        Its plant component is loaded; the experiment gives start time, step and seed.
    fmu_dir : path, optional
        Where the model name is looked up.
    """

    def __init__(self, scenario: Scenario, fmu_dir=None):
        probe = PlainFmpyMaster(scenario, fmu_dir=fmu_dir)  # the plant's wiring, as it flies
        try:
            index = scenario.order.index(PLANT)
            self.setter_vrs = [vrs for _, vrs, _ in probe.plan[index][1]]
            setter_kinds = [set_values.__name__ for set_values, _, _ in probe.plan[index][1]]
            getters = [(get.__name__, vrs) for get, vrs, _ in probe.plan[index][2]]
        finally:
            probe.close()
        experiment = scenario.experiment
        self.h, self.t0 = experiment.communication_step, experiment.start_time
        self._scratch = tempfile.TemporaryDirectory()
        fmu, _ = load_component(scenario, PLANT, Path(self._scratch.name), fmu_dir=fmu_dir)
        self.fmu = fmu
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        self.setters = [getattr(fmu, kind) for kind in setter_kinds]
        self.getters = [(getattr(fmu, kind), vrs) for kind, vrs in getters]
        self.do_step_s = 0.0  # [s] thread CPU time inside doStep, when timed

    def run(self, inputs: list, first: int, last: int, timed: bool = False) -> None:
        """Steps ``first`` ... ``last`` - 1 with ``inputs[n]``; ``timed`` adds doStep's CPU time."""
        clock = time.thread_time
        fmu, h, t0 = self.fmu, self.h, self.t0
        pairs = list(zip(self.setters, self.setter_vrs))
        for n in range(first, last):
            for (set_values, vrs), values in zip(pairs, inputs[n]):
                set_values(vrs, values)
            if timed:
                start = clock()
                fmu.doStep(t0 + n * h, h)
                self.do_step_s += clock() - start
            else:
                fmu.doStep(t0 + n * h, h)
            for get, vrs in self.getters:
                get(vrs)

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        self._scratch.cleanup()


def time_plant_cores(scenario: Scenario, steps: int, fmu_dir=None) -> dict:
    """CPU us per plant doStep, compiled and Python core, the same inputs, blocks alternating.

    Returns
    -------
    dict
        ``compiled_us``, ``python_us`` (per doStep, over all ``steps``), their
        ratio ``compiled_over_python``, and ``steps``.
    """
    inputs = plant_inputs(scenario, steps, fmu_dir)
    plants = {"compiled": PlantAlone(with_core(scenario, True), fmu_dir),
              "python": PlantAlone(with_core(scenario, False), fmu_dir)}
    try:
        for first in range(0, len(inputs), BLOCK):
            for plant in plants.values():
                plant.run(inputs, first, min(first + BLOCK, len(inputs)), timed=True)
        us = {name: plant.do_step_s / len(inputs) * 1e6 for name, plant in plants.items()}
    finally:
        for plant in plants.values():
            plant.close()
    return {"compiled_us": us["compiled"], "python_us": us["python"],
            "compiled_over_python": us["compiled"] / us["python"], "steps": len(inputs)}
