"""The live part of ``seasquirt check``: run an FMU for a few steps in a child process.

:func:`live_test` starts ``python -m seasquirt.check_live`` on the FMU and
ends it after ``timeout`` seconds, so a doStep that never returns gives a
message, not a hung check. The child instantiates the FMU, sets ``channel``
when the FMU has it (a choice by its item's value, as the master sets it),
initializes, and steps it with contract-typical inputs (:class:`TypicalInputs`),
reading every output after each step; it writes one JSON line per FMI call it
starts, per logged message and per problem, so the parent knows where a child
that was ended or crashed had got to.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL
from seasquirt_fmus.estimator.reference_model import ReferenceModel

__all__ = ["LiveResult", "TypicalInputs", "live_test", "command_response", "COMMANDS",
           "COMMAND_STEP_TIME", "STEP_SIZE", "STEPS"]

STEP_SIZE = 0.2  # [s] T, the sample period of every built-in FMU
STEPS = 40  # doSteps of the live test: 8 s, a command step at 1 s and its settling
COMMAND_STEP_TIME = 1.0  # [s]
# (before, after) the command step: depth [ft], heading [deg]
COMMANDS = {"depth": (5.0, 6.0), "heading": (0.0, 45.0)}
SPEED_OFFSET = 1.68  # [lbf] per horizontal thruster: the autonomous mission's 2 ft/s
STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


class TypicalInputs:
    """Contract inputs as a loop flying a command step on the nominal model would give them.

    Per channel: the command steps at :data:`COMMAND_STEP_TIME`; ``desired``
    and its rate follow the estimator's reference model (poles .7, .8); the
    vehicle (``state_estimate``, ``measurement``) follows it one sample late;
    the estimates are the nominal model of eq. 2.2.2 (``DEPTH_IDENTIFIED``,
    ``HEADING_NOMINAL``); the thrust is the one that model needs to fly the
    desired trajectory. Heading angles are wrapped to (-180, 180] deg.
    """

    def __init__(self, *, steps: int, step_size: float = STEP_SIZE):
        self.step_size = step_size
        self._channels = {channel: self._trajectory(channel, steps + 2)
                          for channel in COMMANDS}

    def _trajectory(self, channel: str, count: int) -> dict:
        model = DEPTH_IDENTIFIED if channel == "depth" else HEADING_NOMINAL
        before, after = COMMANDS[channel]

        def command(n):
            return after if n * self.step_size >= COMMAND_STEP_TIME - 1e-9 else before

        reference = ReferenceModel(sample_time=self.step_size,
                                   wrap_period=360.0 if channel == "heading" else 0.0)
        reference.reset(before, command(0))
        desired, rate = [], []
        for n in range(count + 1):
            desired.append(reference.position)
            rate.append(reference.rate)
            reference.advance(command(n + 1))
        # the thrust that makes eq. 2.2.2's rate follow the desired rate
        thrust = [(rate[n + 1] - model.a1 * rate[n] - model.a2 * rate[n] * abs(rate[n]))
                  / model.b2 - model.c for n in range(count)]
        return {"model": model, "command": command, "desired": desired, "rate": rate,
                "thrust": thrust}

    def values(self, n: int, *, role: str, channel: str) -> dict:
        """``{contract input name: value}`` at sample ``n`` for ``role`` on ``channel``."""
        own = self._channels[channel]
        wrap = wrap_deg if channel == "heading" else float
        model, desired, rate = own["model"], own["desired"], own["rate"]
        late = max(n - 1, 0)
        position = wrap(desired[late])
        previous = wrap(desired[max(n - 2, 0)])
        held = own["thrust"][n - 1] if n > 0 else -model.c
        if role == "plant":
            turn = self._channels["heading"]["thrust"][n]
            return {"thrust_vertical": self._channels["depth"]["thrust"][n],
                    "thrust_port": SPEED_OFFSET + turn / 2.0,
                    "thrust_starboard": SPEED_OFFSET - turn / 2.0}
        if role == "estimator":
            return {"measurement": position, "control": held, "command": own["command"](n),
                    "pitch": 0.0, "rate_measurement": rate[late], "speed_command": SPEED_OFFSET,
                    "acceleration": (rate[late] - rate[max(n - 2, 0)]) / self.step_size}
        if role != "controller":
            return {}
        values = {"state_estimate": position, "rate_estimate": rate[late],
                  "reference": own["command"](n), "desired": wrap(desired[n]),
                  "desired_rate": rate[n], "desired_next": wrap(desired[n + 1]),
                  "desired_rate_next": rate[n + 1], "measurement": position,
                  "measurement_rate": wrap(position - previous) / self.step_size,
                  "safety_net_active": False, "forward_setpoint_error": 0.0,
                  "reverse_setpoint_error": 0.0, "speed": SPEED_OFFSET,
                  "thrust_time_constant": 0.0, "thrust_lagged": 0.0}
        values.update(zip(("b1", "a1", "a2", "b2", "c"), model.as_tuple()))
        return values


@dataclass
class LiveResult:
    """What the live test found: ``problems`` (each a line), ``log`` (the FMU's messages)."""

    steps_done: int = 0
    problems: list = field(default_factory=list)
    log: list = field(default_factory=list)  # (status name, message)
    outputs: list = field(default_factory=list)  # {Real output: value} after each doStep

    @property
    def ok(self) -> bool:
        return not self.problems


def command_response(outputs: list, *, channel: str, step_size: float = STEP_SIZE):
    """(thrust before, largest thrust change after) of a controller at the live command step.

    The thrust is ``control`` on depth (T_v), ``thrust_port - thrust_starboard``
    on heading (or ``control`` when the FMU lacks the pair); None when it has
    neither or the test stopped before the step was answered. The command
    steps deeper (clockwise), so a law with the contract's signs answers with a
    positive change: depth and T_v are positive down, and a positive T_p - T_s
    turns clockwise.
    """
    def thrust(row):
        if channel == "heading" and {"thrust_port", "thrust_starboard"} <= row.keys():
            return row["thrust_port"] - row["thrust_starboard"]
        return row.get("control")

    step = int(round(COMMAND_STEP_TIME / step_size))  # the doStep that first sees the command
    if len(outputs) <= step + 1 or thrust(outputs[step - 1]) is None:
        return None
    before = thrust(outputs[step - 1])
    changes = [thrust(row) - before for row in outputs[step:step + int(round(1.0 / step_size))]]
    return before, max(changes, key=abs)


def live_test(path, *, role: str, channel: str, timeout: float, steps: int = STEPS,
              step_size: float = STEP_SIZE) -> LiveResult:
    """Run the FMU at ``path`` in a child process for ``steps`` doSteps, ``timeout`` s at most."""
    with tempfile.TemporaryDirectory(prefix="seasquirt-check-") as scratch:
        events = Path(scratch) / "events.jsonl"
        spec = json.dumps({"path": str(Path(path).resolve()), "role": role, "channel": channel,
                           "steps": steps, "step_size": step_size, "scratch": scratch})
        command = [sys.executable, "-m", "seasquirt.check_live", spec, str(events)]
        timed_out, returncode = False, 0
        try:
            done = subprocess.run(command, capture_output=True, timeout=timeout)
            returncode = done.returncode
        except subprocess.TimeoutExpired:
            timed_out = True
        return _read_events(events, timed_out=timed_out, returncode=returncode, timeout=timeout)


def _read_events(events: Path, *, timed_out: bool, returncode: int, timeout: float):
    result = LiveResult()
    last_call, finished = None, False
    lines = events.read_text().splitlines() if events.exists() else []
    for line in lines:
        event = json.loads(line)
        if "call" in event:
            last_call = event
        elif "log" in event:
            result.log.append(tuple(event["log"]))
        elif "problem" in event:
            result.problems.append(event["problem"])
        elif "stepped" in event:
            result.steps_done = event["stepped"]
            result.outputs.append(event["outputs"])
        elif "finished" in event:
            finished = True
    where = "before its first FMI call"
    if last_call is not None:
        at = f" at t = {last_call['time']:g} s" if last_call.get("time") is not None else ""
        where = f"{last_call['call']}{at}"
    if timed_out:
        result.problems.append(f"{where} did not return within {timeout:g} s "
                               "(the live test was ended)")
    elif not finished and not result.problems:
        how = f"signal {-returncode}" if returncode < 0 else f"exit status {returncode}"
        result.problems.append(f"the FMU ended the test process ({how}) in {where}")
    return result


# --- the child ---------------------------------------------------------------------------------

def _child(spec: dict, events_path: str) -> None:
    """Run the live test, writing its events to ``events_path``; never raises."""
    with open(events_path, "a", buffering=1) as stream:
        def emit(**event):
            stream.write(json.dumps(event) + "\n")
            stream.flush()

        try:
            _run(spec, emit)
        except _Stop:
            pass
        except Exception as error:  # the FMU is foreign: any failure is a finding, not a crash
            emit(problem=f"{type(error).__name__}: {error}")
        emit(finished=True)


def _run(spec: dict, emit) -> None:
    from ctypes import byref

    from fmpy import extract, platform, read_model_description, sharedLibraryExtension
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    from .fmu_log import message_text
    from .start_values import declarations, start_value

    messages = []

    def logger(environment, instance, status, category, message):
        text = message_text(message)
        messages.append((int(status), text))
        emit(log=[STATUS_NAMES[status] if 0 <= status < 6 else str(status), text])

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    addLoggerProxy(byref(callbacks))  # formats a logger call's variadic arguments
    description = read_model_description(spec["path"], validate=False)
    variables = {v.name: v for v in description.modelVariables}
    unzipped = extract(spec["path"], unzipdir=os.path.join(spec["scratch"], "fmu"))
    role, channel, step = spec["role"], spec["channel"], spec["step_size"]
    inputs = {v.name: v for v in description.modelVariables if v.causality == "input"}
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    typical = TypicalInputs(steps=spec["steps"], step_size=step)
    time = None

    def call(name, function, *args):
        emit(call=name, time=time)
        try:
            return function(*args)
        except FMICallException as error:
            reasons = "; ".join(text for level, text in messages if level >= 2)
            at = f" at t = {time:g} s" if time is not None else ""
            emit(problem=f"{name}{at} returned {_status_of(error)}"
                 + (f": {reasons}" if reasons else " (the FMU logged no reason)"))
            raise _Stop() from None

    def set_inputs(n):
        values = typical.values(n, role=role, channel=channel)
        for name, value in values.items():
            variable = inputs.get(name)
            if variable is None:
                continue
            setter = {"Real": fmu.setReal, "Boolean": fmu.setBoolean,
                      "Integer": fmu.setInteger}.get(variable.type)
            if setter is not None:
                cast = {"Real": float, "Boolean": bool, "Integer": int}[variable.type]
                call(f"fmi2Set{variable.type}({name})", setter, [variable.valueReference],
                     [cast(value)])

    identifier = description.coSimulation.modelIdentifier
    library = f"binaries/{platform}/{identifier}{sharedLibraryExtension}"
    if not os.path.isfile(os.path.join(unzipped, library)):
        emit(problem=f"the FMU has no {library}: it carries no binary for this platform "
                     "(compile the model for it and zip the library under that name)")
        return
    emit(call=f"loading {library}", time=None)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                    modelIdentifier=description.coSimulation.modelIdentifier,
                    instanceName="check")
    call("fmi2Instantiate", fmu.instantiate, False, callbacks, True)
    if "channel" in variables and variables["channel"].causality == "parameter":
        # a choice (Enumeration) by its item's value, a String channel by its name
        kind, value = start_value(variables["channel"], channel, where="--channel",
                                  declared=declarations(description.modelName))
        setter = {"Integer": fmu.setInteger, "String": fmu.setString}.get(kind)
        if setter is None:
            emit(problem=f"parameter channel is a {variables['channel'].type}: the live test "
                         "sets it to the channel's name (a String) or item (an Enumeration)")
            return
        call(f"fmi2Set{kind}(channel)", setter, [variables["channel"].valueReference], [value])
    call("fmi2SetupExperiment", fmu.setupExperiment, None, 0.0)
    call("fmi2EnterInitializationMode", fmu.enterInitializationMode)
    set_inputs(0)
    call("fmi2ExitInitializationMode", fmu.exitInitializationMode)
    for n in range(spec["steps"]):
        time = n * step
        set_inputs(n)
        call("fmi2DoStep", fmu.doStep, time, step)
        emit(stepped=n + 1, outputs=_read_outputs(fmu, outputs, time, call, emit))
    time = spec["steps"] * step
    call("fmi2Terminate", fmu.terminate)
    call("fmi2FreeInstance", fmu.freeInstance)


class _Stop(Exception):
    """A problem was reported; the live test ends here."""


def _status_of(error) -> str:
    text = str(error)  # "fmi2DoStep failed with status 3 (error)."
    return text.split("with status", 1)[-1].strip(" .") if "with status" in text else text


def _read_outputs(fmu, outputs, time, call, emit) -> dict:
    """``{name: value}`` of the Real outputs; a non-finite one is a problem that ends the test."""
    reals = [v for v in outputs if v.type == "Real"]
    if not reals:
        return {}
    values = call("fmi2GetReal(outputs)", fmu.getReal, [v.valueReference for v in reals])
    for variable, value in zip(reals, values):
        if not math.isfinite(value):
            emit(problem=f"output {variable.name} = {value} after the doStep at t = {time:g} s")
            raise _Stop()
    return {variable.name: value for variable, value in zip(reals, values)}


if __name__ == "__main__":
    _child(json.loads(sys.argv[1]), sys.argv[2])
    sys.stdout.flush()
    # pythonfmu's binary can corrupt the heap at interpreter exit (tests/conftest.py);
    # everything is written, so leave without finalizing.
    os._exit(0)
