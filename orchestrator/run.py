"""Run a scenario end to end: load, step, record, write results, never lose finished rows."""

from __future__ import annotations

import platform
import signal
import sys
import threading
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .master import Master, SimulationError, chain_hooks, progress_hook
from .metrics import summarize
from .results import Recorder, Result, file_sha256, write_summary, atomic_write_text
from .scenario import Scenario

__all__ = ["RunOutput", "run_scenario", "write_outputs", "format_summary", "progress_printer",
           "non_finite_warnings"]


@dataclass
class RunOutput:
    result: Result
    summary: dict
    error: str | None
    log: list
    files: dict  # kind -> Path of what was written
    failure: SimulationError | None = None  # what stopped the run, if an FMU did


def run_scenario(scenario: Scenario, out_dir: Path | None = None, fmu_dir: Path | None = None,
                 progress=None, echo_log: bool = False, plot: bool = True,
                 checkpoint_every: int | None = None, checkpoint_path: Path | None = None,
                 resume_from: Path | None = None, *, strict: bool = False) -> RunOutput:
    """Run ``scenario``; write CSV, JSON summary, log and plot into ``out_dir`` if given.

    An FMU error stops the run; the rows finished before it are still returned
    and written, and the summary's ``error`` says what failed. The summary's
    ``warnings`` list what the master found but flew: the inputs a connection
    would feed and the FMU lacks (``strict`` makes them a ScenarioError before
    the first step, :class:`seasquirt.master.Master`),
    and non-finite values among the recorded outputs of a completed run. Its
    ``metrics.non_finite_values`` also counts the non-finite outputs of a
    failing step, which never reach a recorded row.

    ``checkpoint_every`` N writes the full state to ``checkpoint_path``
    (default ``out_dir/<name>.checkpoint``) after every N steps, atomically;
    ``resume_from`` continues from such a file (see :mod:`seasquirt.checkpoint`),
    producing the same rows, bit for bit, as the uninterrupted run.

    Examples
    --------
    The first 20 s of the built-in depth-step scenario (the FMUs built by ``make fmus``),
    in memory only: 100 rows at T = 0.2 s, the depth on its way from 5 to the 6 ft
    commanded at 10 s.

    >>> from seasquirt.run import run_scenario
    >>> from seasquirt.scenario import load_scenario
    >>> scenario = load_scenario("depth-step").with_experiment(stop_time=20.0)
    >>> output = run_scenario(scenario, plot=False)
    >>> output.error is None, len(output.result.time), round(float(output.result.time[-1]), 6)
    (True, 100, 19.8)
    >>> float(output.result["mission.depth_command"][-1])
    6.0
    >>> 5.5 < float(output.result["plant.depth"][-1]) < 6.0
    True
    """
    from .checkpoint import load_checkpoint

    checkpoint_path = _checkpoint_path(scenario, out_dir, checkpoint_every, checkpoint_path)
    checkpoint = load_checkpoint(resume_from) if resume_from is not None else None
    master = Master(scenario, fmu_dir=fmu_dir, echo_log=echo_log, strict=strict)
    started = wallclock.perf_counter()
    # An FMU error or a Ctrl-C ends the loop with its rows kept (_run_with_hooks
    # catches both), so the rows finished are always summarized and written below;
    # anything else (a checkpoint that does not fit, a bug) propagates once the
    # FMUs are freed.
    try:
        recorder = Recorder(master, scenario.record)
        fmus = {name: {"fmu": str(i.path), "sha256": file_sha256(i.path)}
                for name, i in master.instances.items()}
        stop = _run_with_hooks(master, recorder, scenario.experiment.steps, progress,
                               checkpoint, checkpoint_every, checkpoint_path)
    finally:
        master.close()
    elapsed = wallclock.perf_counter() - started
    result = recorder.result()
    summary = _summary(scenario, master, result, fmus, elapsed, stop)
    files = write_outputs(out_dir, scenario.name, result, summary, master.log, plot) \
        if out_dir is not None else {}
    return RunOutput(result, summary, stop.error, master.log, files, stop.failure)


@dataclass
class _Stop:
    """How the step loop ended: what :func:`run_scenario` reports besides the rows."""

    error: str | None = None  # the summary's "error": an FMU's message or "interrupted"
    failure: SimulationError | None = None  # the FMU error itself, if one stopped the run
    resumed_at: int | None = None  # the step a checkpoint resumed from


def _checkpoint_path(scenario: Scenario, out_dir: Path | None, checkpoint_every: int | None,
                     checkpoint_path: Path | None) -> Path | None:
    """Check ``checkpoint_every`` and resolve where checkpoints go.

    Parameters
    ----------
    scenario : Scenario
        Names the default file, ``<name>.checkpoint``.
    out_dir : Path or None
        The folder of the default file.
    checkpoint_every : int or None
        Steps between checkpoints; None or 0 for none.
    checkpoint_path : Path or None
        An explicit file, returned as it is.

    Returns
    -------
    Path or None
        ``checkpoint_path``, else ``out_dir/<name>.checkpoint`` when checkpoints
        are asked for, else None.

    Raises
    ------
    ValueError
        ``checkpoint_every`` below 1, or checkpoints asked for with nowhere to write them.
    """
    # Checked before any FMU is loaded, so a bad call costs nothing.
    if checkpoint_every is not None and checkpoint_every < 1:
        raise ValueError(f"checkpoint_every = {checkpoint_every!r} must be >= 1")
    if checkpoint_every and checkpoint_path is None:
        if out_dir is None:
            raise ValueError("checkpoint_every needs a checkpoint_path or an out_dir")
        checkpoint_path = Path(out_dir) / f"{scenario.name}.checkpoint"
    return checkpoint_path


def _run_with_hooks(master: Master, recorder: Recorder, steps: int, progress, checkpoint,
                    checkpoint_every: int | None, checkpoint_path: Path | None) -> _Stop:
    """Initialize, restore a checkpoint if given, and step to the end or the first error.

    Parameters
    ----------
    master : Master
        The loaded FMUs, not yet initialized.
    recorder : Recorder
        Receives every finished row; they stay in it whatever stops the loop.
    steps : int
        The steps planned, for the progress hook.
    progress : callable or None
        ``progress(done, total)``, see :func:`progress_printer`.
    checkpoint : dict or None
        A loaded checkpoint to resume from.
    checkpoint_every : int or None
        Steps between checkpoints; None or 0 for none.
    checkpoint_path : Path or None
        Where checkpoints go, also the one written at a Ctrl-C between steps.

    Returns
    -------
    _Stop
        The error (None when the run completed), the FMU's SimulationError if
        one stopped it, and the step resumed from.
    """
    from .checkpoint import checkpoint_hook, restore, save_checkpoint

    stop = _Stop()
    interrupt = _StepBoundaryInterrupt()
    try:
        with interrupt:
            master.initialize()
            first = 0
            if checkpoint is not None:
                first = stop.resumed_at = restore(master, recorder, checkpoint)
            # In this order after each step: the checkpoint, the progress line,
            # then a pending Ctrl-C stops the loop.
            saving = (checkpoint_hook(master, recorder, checkpoint_every, checkpoint_path)
                      if checkpoint_every else None)
            hooks = chain_hooks(saving, progress_hook(progress, steps), interrupt.on_step)
            master.run(recorder, first=first, on_step=hooks)
    except SimulationError as failure:
        stop.error = str(failure)
        stop.failure = failure
    except KeyboardInterrupt:  # a second Ctrl-C, which does not wait for the step's end
        stop.error = "interrupted"
    if interrupt.at_boundary:
        stop.error = "interrupted"
        if checkpoint_path is not None:
            # Stopped between two steps: every FMU is intact, so the state
            # here is a valid checkpoint and --resume continues from this row.
            save_checkpoint(checkpoint_path, master, recorder, recorder.rows_done)
    return stop


def _summary(scenario: Scenario, master: Master, result: Result, fmus: dict, elapsed: float,
             stop: _Stop) -> dict:
    """The run's JSON summary: the scenario, the FMUs, timing, how it ended, the metrics.

    Parameters
    ----------
    scenario : Scenario
        What was run.
    master : Master
        The (closed) master, for its log counts.
    result : Result
        The rows recorded, possibly fewer than planned.
    fmus : dict
        Per component its FMU path and SHA-256.
    elapsed : float
        [s] wall time of loading, running and closing.
    stop : _Stop
        How the run ended.

    Returns
    -------
    dict
        ``RunOutput.summary``, in the key order the JSON file keeps.
    """
    experiment = scenario.experiment
    metrics = summarize(result) if len(result.time) > 1 else {}
    unrecorded = stop.failure.unrecorded_non_finite if stop.failure is not None else 0
    if unrecorded:
        metrics["non_finite_values"] = metrics.get("non_finite_values", 0) + unrecorded
    warnings = list(master.warnings)
    if stop.error is None:
        warnings += non_finite_warnings(result)
    # One step's length added: the rows are the starts of the steps done.
    simulated = float(result.time[-1] - result.time[0] + experiment.communication_step) \
        if len(result.time) else 0.0
    return {
        "scenario": scenario.name,
        "scenario_source": scenario.source,
        "description": scenario.description,
        "seed": experiment.seed,
        "mode": experiment.mode,
        "step_size": experiment.step_size,
        "communication_step": experiment.communication_step,
        "stop_time": experiment.stop_time,
        "steps_completed": len(result.time),
        "steps_planned": experiment.steps,
        "package_version": __version__,
        "python": platform.python_version(),
        "fmus": fmus,
        "parameters": {n: dict(c.parameters) for n, c in scenario.components.items()},
        "wall_time_s": elapsed,
        "real_time_factor": simulated / elapsed if elapsed > 0 else None,
        "error": stop.error,
        "resumed_at_step": stop.resumed_at,
        "log_counts": dict(master.log_counts),
        "warnings": warnings,
        "metrics": metrics,
    }


def non_finite_warnings(result: Result) -> list:
    """One warning per recorded output holding non-finite values: how many, the first time.

    Examples
    --------
    >>> import numpy as np
    >>> from seasquirt.results import Result
    >>> result = Result(np.array([0.0, 0.2, 0.4]), ["c.u", "c.y"], ["", ""],
    ...                 np.array([[1.0, 2.0], [np.nan, 2.0], [np.inf, 2.0]]))
    >>> non_finite_warnings(result)
    ['c.u: 2 non-finite recorded value(s), the first (nan) at t = 0.2 s']
    """
    bad = ~np.isfinite(result.data)
    warnings = []
    for column in np.flatnonzero(bad.any(axis=0)):
        first = int(np.flatnonzero(bad[:, column])[0])
        warnings.append(f"{result.names[column]}: {int(bad[:, column].sum())} non-finite "
                        f"recorded value(s), the first ({float(result.data[first, column])}) "
                        f"at t = {float(result.time[first]):g} s")
    return warnings


class _StepBoundaryInterrupt:
    """SIGINT (Ctrl-C) stops the run between two steps, not inside an FMU call.

    A KeyboardInterrupt raised while a pythonfmu FMU runs its Python code
    becomes that FMU's fmi2Fatal (its instance is then unusable), so the
    handler only sets a flag; the ``on_step`` hook, called by the master after
    each complete step, then stops the loop there and sets ``at_boundary``. A
    second SIGINT interrupts at once. Installed only in the main thread and
    only over Python's default handler.
    """

    def __init__(self):
        self.requested = False
        self.at_boundary = False
        self._previous = None

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def on_step(self, done, time):
        if self.requested:
            self.at_boundary = True
            return False
        return None

    def __enter__(self):
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None
        return False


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


def progress_printer(stream=None):
    """A ``progress(done, total)`` for :func:`run_scenario` that prints the run's progress.

    Per tenth of the run: one line rewritten on a terminal, else a line each
    (a log file gets no carriage returns).

    Parameters
    ----------
    stream : file, optional
        Where the lines go (default: ``sys.stderr``, so stdout keeps the report).
    """
    stream = stream or sys.stderr
    terminal = stream.isatty()
    last = [-1]

    def progress(done, total):
        percent = done * 100 // total
        if percent != last[0] and (percent % 10 == 0 or done == total):
            last[0] = percent
            text = f"  {percent:3d}% ({done}/{total} steps)"
            if terminal:
                print(f"\r{text}", end="" if done < total else "\n", file=stream, flush=True)
            else:
                print(text, file=stream, flush=True)
    return progress


def format_summary(summary: dict) -> str:
    """The run summary of :func:`run_scenario` as the terminal's table.

    Parameters
    ----------
    summary : dict
        ``RunOutput.summary``, or a run's JSON summary read back.

    Returns
    -------
    str
        The scenario line, per channel a row per command step (settling time,
        overshoot, steady-state error, IAE, tracking of the reference model,
        variances), the supervisors' shares and final estimates, the depth
        excursion during turns, the FMU log counts and the error, if any.
    """
    lines = [f"scenario {summary['scenario']}: {summary['steps_completed']} of "
             f"{summary['steps_planned']} steps, seed {summary['seed']}, {summary['mode']}, "
             f"{summary['wall_time_s']:.2f} s wall"
             + (f" ({summary['real_time_factor']:.0f}x real time)"
                if summary.get("real_time_factor") else "")]
    channels = summary.get("metrics", {}).get("channels", {})
    for channel, steps in channels.items():
        if not steps:
            continue
        lines.append(f"\n{channel}: {len(steps)} command step(s)")
        lines.append(f"  {'t [s]':>7} {'from':>8} {'to':>8} {'settle [s]':>10} {'over [%]':>9} "
                     f"{'ss err':>8} {'IAE':>8} {'track/step':>10} {'out var':>9} "
                     f"{'thr var':>9} {'thr mean':>9}")
        for s in steps:
            settle = "never" if s["settling_time"] is None else f"{s['settling_time']:.1f}"
            tracking = ("-" if s.get("tracking_iae") is None
                        else f"{s['tracking_iae'] / abs(s['size']):.3f}")
            lines.append(f"  {s['start']:7.1f} {s['initial']:8.2f} {s['target']:8.2f} "
                         f"{settle:>10} {s['overshoot_percent']:9.1f} "
                         f"{s['steady_state_error']:8.3f} {s['iae']:8.2f} {tracking:>10} "
                         f"{s['output_variance']:9.4f} {s['control_variance']:9.4f} "
                         f"{s['control_mean']:9.3f}")
        if len(steps) > 1 and steps[0].get("tracking_iae") is not None:
            first, last = (steps[k]["tracking_iae"] / abs(steps[k]["size"]) for k in (0, -1))
            lines.append(f"  tracking of the reference model, IAE per unit step: first "
                         f"{first:.3f}, last {last:.3f} ({(1 - last / first) * 100:.0f}% better)")
    for estimator, entry in summary.get("metrics", {}).get("supervisors", {}).items():
        shares = ", ".join(f"{k.replace('_share', '')} {v * 100:.0f}%"
                           for k, v in entry.items() if k.endswith("_share"))
        parameters = ", ".join(f"{k} = {v:.4g}" for k, v in entry["final_parameters"].items())
        lines.append(f"\n{estimator}: FBI events {entry['buoyancy_identifications']}; {shares}")
        lines.append(f"  final estimates: {parameters}")
    coupling = summary.get("metrics", {}).get("turn_coupling", [])
    if coupling:
        lines.append("\ndepth excursion during turns (Fig. 6.8; + = deeper), 15 s after each "
                     "heading step, against the 10 s before:")
        for turn in coupling:
            lines.append(f"  t {turn['time']:6.1f} s, turn {turn['heading_step']:+6.1f} deg: "
                         f"{turn['depth_excursion']:+.3f} ft (before: {turn['baseline']:.3f} ft)")
    counts = summary.get("log_counts", {})
    if any(k != "OK" for k in counts):
        lines.append(f"\nFMU log: {counts}")
    if summary.get("error"):
        lines.append(f"\nERROR: {summary['error']}")
    return "\n".join(lines)
