"""Checkpoints: save a run mid-way and continue it, bit-identically, in another process.

A checkpoint holds everything the rest of a run depends on:

- the serialized ``fmi2FMUstate`` of every instance (:meth:`Master.get_state`;
  for the seasquirt slaves a pickle of the slave's whole ``__dict__``, filter
  covariances, RNG states and integrator states included, inputs and outputs too),
- the recorder rows finished so far and the step counter ``n`` of the next step,
- a hash of the scenario *and* of the FMU files, so a checkpoint is never
  resumed into a different system, experiment or build.

Resuming loads the same scenario, instantiates and initializes fresh FMUs,
restores their states (which also refreshes the master's output arrays, read
back from the restored instances), puts the rows back into the recorder and
steps on from ``n`` with the same communication points ``t_n = t0 + n h`` as
the uninterrupted run: so the resumed CSV is byte-identical to it.

:func:`run_steps` is the master's step loop (:meth:`Master.run`) with a first
step: ``Master.run`` always starts at step 0. It reproduces ``Master.run``
operation for operation, and the resume tests compare the two bit for bit.

The file is a pickle (protocol 5) of a plain dict, written atomically
(temporary file, fsync, rename). The FMU states inside are pickles too, so a
checkpoint is exactly as trustworthy as its source: load only your own.
"""

from __future__ import annotations

import hashlib
import json
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .master import Master, _TYPES
from .results import atomic_write_bytes, file_sha256
from .scenario import Scenario

__all__ = ["Checkpoint", "CheckpointError", "scenario_hash", "save_checkpoint",
           "load_checkpoint", "restore", "run_steps", "FORMAT", "VERSION"]

FORMAT = "seasquirt-checkpoint"
VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint file is unreadable or belongs to another scenario or build."""


@dataclass
class Checkpoint:
    scenario_name: str
    scenario_hash: str
    step: int  # index of the next step to run = number of rows finished
    steps: int  # steps planned
    states: dict  # instance name -> serialized fmi2FMUstate bytes
    names: list  # recorded columns
    rows: np.ndarray  # (step, len(names)) finished rows

    def to_bytes(self) -> bytes:
        payload = {"format": FORMAT, "version": VERSION, "scenario_name": self.scenario_name,
                   "scenario_hash": self.scenario_hash, "step": self.step, "steps": self.steps,
                   "states": dict(self.states), "names": list(self.names),
                   "rows": np.ascontiguousarray(self.rows, dtype=np.float64)}
        return pickle.dumps(payload, protocol=5)

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "checkpoint") -> "Checkpoint":
        try:
            payload = pickle.loads(data)
        except Exception as error:  # noqa: BLE001 - any unpickling failure is "corrupt"
            raise CheckpointError(f"{source}: not a readable checkpoint ({error!r})") from None
        if not isinstance(payload, dict) or payload.get("format") != FORMAT:
            raise CheckpointError(f"{source}: not a {FORMAT} file")
        if payload.get("version") != VERSION:
            raise CheckpointError(f"{source}: checkpoint version {payload.get('version')!r}, "
                                  f"this seasquirt reads version {VERSION}")
        return cls(payload["scenario_name"], payload["scenario_hash"], int(payload["step"]),
                   int(payload["steps"]), dict(payload["states"]), list(payload["names"]),
                   np.asarray(payload["rows"], dtype=np.float64))


def scenario_hash(scenario: Scenario, fmu_paths: dict) -> str:
    """SHA-256 of the scenario's system and experiment and of each FMU file.

    ``fmu_paths`` is {instance name: Path of its .fmu} (from a Master). The
    scenario's ``source`` path is left out: the same scenario loaded from a
    copied file resumes fine.
    """
    description = {
        "name": scenario.name,
        "experiment": scenario.experiment.__dict__,
        "components": {n: {"fmu": c.fmu, "parameters": c.parameters}
                       for n, c in scenario.components.items()},
        "connections": [[c.source, c.target] for c in scenario.connections],
        "order": list(scenario.order),
        "record": None if scenario.record is None else list(scenario.record),
        "fmu_sha256": {n: file_sha256(p) for n, p in sorted(fmu_paths.items())},
    }
    text = json.dumps(description, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def master_hash(master: Master) -> str:
    return scenario_hash(master.scenario, {n: i.path for n, i in master.instances.items()})


def save_checkpoint(path: Path, master: Master, recorder, step: int,
                    digest: str | None = None) -> Checkpoint:
    """Write the state after ``step`` finished steps to ``path`` atomically."""
    checkpoint = Checkpoint(master.scenario.name, digest or master_hash(master), step,
                            master.experiment.steps, master.get_state(),
                            list(recorder.names), recorder.data[:step].copy())
    atomic_write_bytes(Path(path), checkpoint.to_bytes())
    return checkpoint


def load_checkpoint(path: Path) -> Checkpoint:
    path = Path(path)
    return Checkpoint.from_bytes(path.read_bytes(), str(path))


def restore(master: Master, recorder, checkpoint: Checkpoint) -> int:
    """Put ``checkpoint`` into an initialized ``master`` and ``recorder``; return its step.

    Raises CheckpointError if it was taken from another scenario or build.
    """
    digest = master_hash(master)
    if checkpoint.scenario_hash != digest:
        raise CheckpointError(
            f"checkpoint of scenario {checkpoint.scenario_name!r} does not match "
            f"{master.scenario.name!r} as loaded now (scenario, experiment, parameters or "
            f"FMU files differ: hash {checkpoint.scenario_hash[:12]} != {digest[:12]})")
    if list(checkpoint.names) != list(recorder.names):
        raise CheckpointError("checkpoint recorded other columns than this run records")
    if set(checkpoint.states) != set(master.instances):
        raise CheckpointError(f"checkpoint has states of {sorted(checkpoint.states)}, the "
                              f"system has {sorted(master.instances)}")
    master.set_state(checkpoint.states)
    step = checkpoint.step
    recorder.data[:step] = checkpoint.rows
    recorder.rows_done = step
    return step


def run_steps(master: Master, recorder=None, first: int = 0, progress=None,
              checkpoint_every: int | None = None, checkpoint_path: Path | None = None) -> int:
    """:meth:`Master.run` from step ``first``; a checkpoint every ``checkpoint_every`` steps.

    The loop body is Master.run's, statement for statement (same communication
    points t0 + n h, same Gauss-Seidel / Jacobi data flow, same recording), so
    a run through here is bit-identical to one through Master.run. A checkpoint
    is written after steps k N (k >= 1) short of the last, from the state at the
    end of that step. Returns the number of the last step completed + 1.
    """
    experiment = master.experiment
    h = experiment.communication_step
    t0 = experiment.start_time
    jacobi = experiment.mode == "jacobi"
    digest = master_hash(master) if checkpoint_every else None
    plan = []
    for name in master.scenario.order:
        instance = master.instances[name]
        plan.append((instance, master._functions(instance), instance.fmu.component,
                     list(instance.inputs.items())))
    record_before = [p[0].name for p in plan if p[0].continuous]
    record_after = [p[0].name for p in plan if not p[0].continuous]
    for n in range(first, experiment.steps):
        t = t0 + n * h
        if jacobi:
            for type_ in _TYPES:
                np.copyto(master._snapshot[type_], master.values[type_])
        sources = master._snapshot if jacobi else master.values
        if recorder is not None:
            recorder.record_components(n, record_before, master.values)
        for instance, functions, component, inputs in plan:
            for type_, (vrs, buffer, pointer, indices) in inputs:
                np.take(sources[type_], indices, out=buffer)
                status = functions[type_][0](component, vrs, len(vrs), pointer)
                if status > 1:
                    master._check(instance, f"fmi2Set{type_}", status, t)
            status = functions["doStep"](component, t, h, 1)
            if status > 1:
                master._check(instance, "fmi2DoStep", status, t)
            if not jacobi:
                master._read_outputs(instance, functions, t)
        if jacobi:
            for instance, functions, _, _ in plan:
                master._read_outputs(instance, functions, t)
        if recorder is not None:
            recorder.record_components(n, record_after, master.values)
            recorder.rows_done = n + 1
        if checkpoint_every and (n + 1) % checkpoint_every == 0 and n + 1 < experiment.steps:
            save_checkpoint(checkpoint_path, master, recorder, n + 1, digest)
        if progress is not None:
            progress(n + 1, experiment.steps)
    return experiment.steps
