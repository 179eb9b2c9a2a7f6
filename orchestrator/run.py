"""Run a scenario end to end: load, step, record, write results, never lose finished rows."""

from __future__ import annotations

import platform
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

from . import __version__
from .master import Master, SimulationError
from .metrics import summarize
from .results import Recorder, Result, file_sha256, write_summary, atomic_write_text
from .scenario import Scenario

__all__ = ["RunOutput", "run_scenario", "write_outputs"]


@dataclass
class RunOutput:
    result: Result
    summary: dict
    error: str | None
    log: list
    files: dict  # kind -> Path of what was written


def run_scenario(scenario: Scenario, out_dir: Path | None = None, fmu_dir: Path | None = None,
                 progress=None, echo_log: bool = False, plot: bool = True) -> RunOutput:
    """Run ``scenario``; write CSV, JSON summary, log and plot into ``out_dir`` if given.

    An FMU error stops the run; the rows finished before it are still returned
    and written, and the summary's ``error`` says what failed.
    """
    master = Master(scenario, fmu_dir=fmu_dir, echo_log=echo_log)
    error = None
    started = wallclock.perf_counter()
    try:
        recorder = Recorder(master, scenario.record)
        fmus = {name: {"fmu": str(i.path), "sha256": file_sha256(i.path)}
                for name, i in master.instances.items()}
        try:
            master.initialize()
            master.run(recorder, progress)
        except SimulationError as failure:
            error = str(failure)
        except KeyboardInterrupt:
            error = "interrupted"
    finally:
        master.close()
    elapsed = wallclock.perf_counter() - started
    result = recorder.result()
    simulated = float(result.time[-1] - result.time[0] + scenario.experiment.communication_step) \
        if len(result.time) else 0.0
    summary = {
        "scenario": scenario.name,
        "scenario_source": scenario.source,
        "description": scenario.description,
        "seed": scenario.experiment.seed,
        "mode": scenario.experiment.mode,
        "step_size": scenario.experiment.step_size,
        "communication_step": scenario.experiment.communication_step,
        "stop_time": scenario.experiment.stop_time,
        "steps_completed": len(result.time),
        "steps_planned": scenario.experiment.steps,
        "package_version": __version__,
        "python": platform.python_version(),
        "fmus": fmus,
        "parameters": {n: dict(c.parameters) for n, c in scenario.components.items()},
        "wall_time_s": elapsed,
        "real_time_factor": simulated / elapsed if elapsed > 0 else None,
        "error": error,
        "log_counts": _log_counts(master.log),
        "metrics": summarize(result) if len(result.time) > 1 else {},
    }
    files = write_outputs(out_dir, scenario.name, result, summary, master.log, plot) \
        if out_dir is not None else {}
    return RunOutput(result, summary, error, master.log, files)


def _log_counts(log):
    counts = {}
    for record in log:
        key = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")[record.status]
        counts[key] = counts.get(key, 0) + 1
    return counts


def write_outputs(out_dir: Path, name: str, result: Result, summary: dict, log, plot=True):
    out_dir = Path(out_dir)
    files = {"csv": out_dir / f"{name}.csv", "json": out_dir / f"{name}.json",
             "log": out_dir / f"{name}.log"}
    result.write_csv(files["csv"])
    write_summary(files["json"], summary)
    atomic_write_text(files["log"], "".join(f"{r}\n" for r in log))
    if plot and len(result.time) > 1:
        from .plot import plot_result
        files["png"] = out_dir / f"{name}.png"
        plot_result(result, files["png"], title=f"{name} (seed {summary['seed']})")
    return files
