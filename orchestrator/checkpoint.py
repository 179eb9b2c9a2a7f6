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

Checkpointing is an ``on_step`` hook of the master's one step loop
(:func:`checkpoint_hook` for :meth:`Master.run`), and resuming is that loop
started at ``first = n``: a checkpointed or resumed run executes the very
statements a plain run does, and the resume tests compare them bit for bit.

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

from .master import Master, chain_hooks, progress_hook
from .results import atomic_write_bytes, file_sha256
from .scenario import Scenario

__all__ = ["Checkpoint", "CheckpointError", "scenario_hash", "save_checkpoint",
           "load_checkpoint", "restore", "checkpoint_hook", "run_steps", "FORMAT", "VERSION"]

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


def checkpoint_hook(master: Master, recorder, every: int, path: Path):
    """An ``on_step`` hook for :meth:`Master.run` that writes a checkpoint every ``every`` steps.

    The checkpoint after steps k N (k >= 1) is taken from the state at the end
    of that step; none is written after the last step (the run is complete).

    Parameters
    ----------
    master : Master
        The initialized (or restored) master whose run is checkpointed.
    recorder : Recorder
        Its rows so far go into each checkpoint.
    every : int
        N >= 1, the steps between two checkpoints.
    path : Path
        The checkpoint file, replaced atomically each time.

    Returns
    -------
    callable
        ``on_step(done, time)``; it never asks to stop.
    """
    if every < 1:
        raise ValueError(f"checkpoint every {every!r} steps: must be >= 1")
    digest = master_hash(master)  # once: the FMU files are hashed, not re-read every time
    steps = master.experiment.steps

    def on_step(done, time):
        if done % every == 0 and done < steps:
            save_checkpoint(path, master, recorder, done, digest)
    return on_step


def run_steps(master: Master, recorder=None, first: int = 0, progress=None,
              checkpoint_every: int | None = None, checkpoint_path: Path | None = None) -> int:
    """:meth:`Master.run` from step ``first`` with a checkpoint every ``checkpoint_every`` steps.

    A convenience over the master's step loop for callers that count progress
    as ``progress(done, total)``; :func:`seasquirt.run.run_scenario` builds its
    hooks itself.

    Returns
    -------
    int
        The number of steps finished, counted from step 0.
    """
    saving = (checkpoint_hook(master, recorder, checkpoint_every, checkpoint_path)
              if checkpoint_every else None)
    counting = progress_hook(progress, master.experiment.steps)
    return master.run(recorder, first=first, on_step=chain_hooks(saving, counting))
