"""The standard run of every FMU and its committed reference result, as the Reference-FMUs keep.

Each FMU has one standard run here: its parameters, its input (a committed ``*_in.csv``
where it has inputs) and the outputs kept. :func:`simulate` runs it through fmpy's
``simulate_fmu`` at T = 0.2 s; ``fmus/<dir>/<Model>_ref.csv`` holds the result, in the
FMI cross-check CSV format (``"time","name",...``, read by ``fmpy.util.read_csv``).
tests/integration/test_reference_results.py compares a fresh run with it.

After a change that is meant to change an FMU's behaviour, build the FMUs and regenerate
(inputs and references, printing what changed)::

    .venv/bin/python build_fmus.py && .venv/bin/python -m tests.reference_results

The inputs:

- MissionSchedule: no input; a three-row schedule.
- SeaSquirtPlant: the six-dof model with its parameters set explicitly (the autonomous
  scenario's M_uw, N_uv calibration, RK4 at 0.02 s, no noise), driven by a thrust table:
  2 lbf down and 1.68 lbf ahead on each horizontal thruster, a turn from 10 s (port
  +0.5 lbf) and 1 lbf up from 20 s.
- SeaSquirtEstimator (depth): the sampled record of eq. 2.2.2 with the identified
  parameters under pole-placement feedback on the true state, the depth quantized as the
  gauge's 10-bit A/D does, commands 5 -> 6 ft at 10 s and -> 5.5 ft at 20 s.
- the four controllers (depth): the estimator's reference outputs as their inputs (the
  depth loop opened at the controller), with the measurement of the estimator's input.
- SignalFaultInjector: a 0.2 Hz sine through a stuck fault from 5 s to 10 s.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv

from seasquirt_fmus.common.ports import ESTIMATOR_TO_CONTROLLER
from tests.fmu_harness import start_values
from tests.support import T

ROOT = Path(__file__).resolve().parents[1]
FMU_SOURCES = ROOT / "fmus"
CONTROLLERS = ("PolePlacementController", "LQGController", "SlidingModeController",
               "RobustController")


@dataclass(frozen=True)
class StandardRun:
    folder: str  # under fmus/
    stop_time: float  # [s]
    start_values: dict = field(default_factory=dict)
    input_file: str | None = None  # under fmus/<folder>/
    outputs: tuple | None = None  # None: every output

    def reference_path(self, model: str) -> Path:
        return FMU_SOURCES / self.folder / f"{model}_ref.csv"

    def input_path(self) -> Path | None:
        return FMU_SOURCES / self.folder / self.input_file if self.input_file else None


PLANT_OUTPUTS = ("depth", "depth_rate", "heading", "yaw_rate", "pitch", "roll", "surge_speed",
                 "north", "east", "thrust_vertical_actual", "thrust_port_actual",
                 "thrust_starboard_actual", "thrust_vertical_held", "thrust_differential_held")

RUNS = {
    "MissionSchedule": StandardRun(
        "mission", 30.0, {"schedule": "0 5 0 0; 10 6 90 1.68; 20 4 -90 0"}),
    # The true outputs only: the sensors' A/D would turn a last-bit difference into a
    # whole quantization step.
    "SeaSquirtPlant": StandardRun(
        "plant", 30.0, {"dynamics": "sixdof", "coefficient_overrides": "M_uw=0.29; N_uv=-0.05",
                        "internal_step": 0.02, "initial_depth": 5.0, "depth_noise_std": 0.0,
                        "heading_noise_std": 0.0},
        "SeaSquirtPlant_in.csv", PLANT_OUTPUTS),
    "SeaSquirtEstimator": StandardRun(
        "estimator", 30.0, {"channel": "depth"}, "SeaSquirtEstimator_in.csv"),
    **{model: StandardRun("controller", 30.0, {"channel": "depth"}, "controller_in.csv")
       for model in CONTROLLERS},
    "SignalFaultInjector": StandardRun(
        "faults", 30.0, {"mode": "stuck", "start_time": 5.0, "end_time": 10.0},
        "SignalFaultInjector_in.csv"),
}


def _times(stop_time):
    # n T computed as fmpy computes its communication points, so each input row is
    # the value at exactly that point
    return np.arange(int(round(stop_time / T)) + 1) * T


def _table(columns: dict) -> np.ndarray:
    names = list(columns)
    table = np.zeros(len(next(iter(columns.values()))), dtype=[(n, np.float64) for n in names])
    for name in names:
        table[name] = columns[name]
    return table


def plant_input():
    time = _times(RUNS["SeaSquirtPlant"].stop_time)
    turning = (time >= 10.0 - 1e-9) & (time < 20.0 - 1e-9)
    return _table({"time": time,
                   "thrust_vertical": np.where(time < 20.0 - 1e-9, 2.0, -1.0),
                   "thrust_port": 1.68 + 0.5 * turning,
                   "thrust_starboard": np.full_like(time, 1.68)})


def estimator_input():
    from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED as truth, reduced_step
    from seasquirt_fmus.controller.pole_placement import PolePlacementLaw

    time = _times(RUNS["SeaSquirtEstimator"].stop_time)
    command = np.where(time < 10.0 - 1e-9, 5.0, np.where(time < 20.0 - 1e-9, 6.0, 5.5))
    step = 60.0 / 1023.0  # [ft] the 10-bit A/D over the 0-60 ft gauge
    law = PolePlacementLaw()
    d, w, u = 5.0, 0.0, 0.0
    measurement, control = [], []
    for target in command:
        measurement.append(math.floor(d / step + 0.5) * step)
        control.append(u)  # u(N-1), what the plant held over the last step
        u = law.control(d, w, truth.b1, truth.a1, truth.b2, truth.c, target)
        d, w = reduced_step(d, w, u, truth, T)
    return _table({"time": time, "measurement": measurement, "control": control,
                   "command": command})


def controller_input():
    estimator = read_csv(RUNS["SeaSquirtEstimator"].reference_path("SeaSquirtEstimator"))
    measured = read_csv(RUNS["SeaSquirtEstimator"].input_path())
    columns = {"time": estimator["time"]}
    columns.update({name: estimator[name] for name in ESTIMATOR_TO_CONTROLLER})
    columns["measurement"] = measured["measurement"]
    columns["speed"] = np.zeros(len(estimator))
    return _table(columns)


def fault_input():
    time = _times(RUNS["SignalFaultInjector"].stop_time)
    return _table({"time": time, "signal_in": np.sin(2.0 * math.pi * 0.2 * time)})


INPUTS = {"SeaSquirtPlant": plant_input, "SeaSquirtEstimator": estimator_input,
          "controller_in.csv": controller_input, "SignalFaultInjector": fault_input}


def write_table(path: Path, table: np.ndarray) -> None:
    """The FMI cross-check CSV, every value as the shortest text that reads back exactly."""
    with open(path, "w", newline="") as stream:
        stream.write(",".join(f'"{name}"' for name in table.dtype.names) + "\n")
        for row in table:
            stream.write(",".join(repr(float(value)) for value in row) + "\n")


def simulate(model: str, fmu_path: Path) -> np.ndarray:
    """The standard run of ``model`` as a structured array of floats (Booleans as 0/1)."""
    run = RUNS[model]
    signals = read_csv(run.input_path()) if run.input_file else None
    outputs = run.outputs
    if outputs is None:
        outputs = [v.name for v in read_model_description(str(fmu_path)).modelVariables
                   if v.causality == "output"]
    description = read_model_description(str(fmu_path))
    result = simulate_fmu(str(fmu_path), start_time=0.0, stop_time=run.stop_time,
                          output_interval=T,
                          start_values=start_values(description, run.start_values),
                          input=signals, output=list(outputs), fmi_type="CoSimulation")
    return _table({name: np.asarray(result[name], dtype=float)
                   for name in ("time",) + tuple(outputs)})


def regenerate(fmu_dir: Path, stream=sys.stdout) -> None:
    """Write every input and reference CSV from the FMUs in ``fmu_dir``, saying what changed."""
    def write(path, table):
        old = path.read_text() if path.exists() else None
        write_table(path, table)
        print(f"{path.relative_to(ROOT)}: {'unchanged' if old == path.read_text() else 'written'}",
              file=stream)

    for model in ("SeaSquirtPlant", "SeaSquirtEstimator", "SignalFaultInjector"):
        write(RUNS[model].input_path(), INPUTS[model]())
    for model in ("MissionSchedule", "SeaSquirtPlant", "SeaSquirtEstimator",
                  "SignalFaultInjector"):
        write(RUNS[model].reference_path(model), simulate(model, fmu_dir / f"{model}.fmu"))
    # the controllers' input is the estimator's reference: written after it
    write(RUNS[CONTROLLERS[0]].input_path(), controller_input())
    for model in CONTROLLERS:
        write(RUNS[model].reference_path(model), simulate(model, fmu_dir / f"{model}.fmu"))


if __name__ == "__main__":
    regenerate(ROOT / "build" / "fmus")
    sys.stdout.flush()
    import os
    os._exit(0)  # as seasquirt does: pythonfmu can crash an interpreter that finalizes
