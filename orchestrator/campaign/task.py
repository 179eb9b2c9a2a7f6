"""One campaign run as a dask task: fly it (in a child process under a time limit) into its row.

:func:`run_task` is what a worker runs. With a run timeout it sends the run
to the worker's child process (:mod:`.isolation`) and records a run that
outlives the limit as failed (``run timed out after 600 s``); with none it
flies the run in the worker itself. Either way :func:`evaluate_run` makes the
row: the planned values, the metrics, every component's FMU hash and the
error, if any (a run that raises is a row with its error, never a lost run).
"""

from __future__ import annotations

import math
import os
import time as wallclock
from pathlib import Path

from ..metrics import segment_metrics
from ..results import file_sha256
from .isolation import RunnerDied, RunnerError, RunTimeout, call_isolated, timeout_message
from .plan import recorded_values, scenario_for
from .report import HASH_PREFIX, run_metrics, safety_net_limits
from .spec import CampaignSpec, base_scenario, campaign_from_data

__all__ = ["run_task", "evaluate_run", "warm_task", "warm_up", "segment_count", "hash_columns",
           "component_hashes", "failed_row", "HASH_PREFIX"]

_HASHES: dict = {}  # (path, size, mtime_ns) -> SHA-256, per process


def run_task(spec_payload: dict, run: dict, fmu_dir: str | None = None,
             run_timeout: float = 0.0) -> dict:
    """Fly one planned run (a dask task) and return its table row.

    Parameters
    ----------
    spec_payload : dict
        The spec's parsed TOML with its source and base directory (plain data,
        so a worker on another machine needs no copy of the spec file; a scenario
        given by path, and the FMU directory, must exist there).
    run : dict
        One entry of :func:`~seasquirt.campaign.plan.plan_runs`.
    fmu_dir : str, optional
        Where model names are looked up.
    run_timeout : float
        [s] Wall-clock limit of the run; 0 flies it in this process, unlimited.

    Returns
    -------
    dict
        The row: see :func:`evaluate_run`; a run past the limit, or whose process
        died, is a row with only the planned values, the FMU hashes and the error.
    """
    if not run_timeout:
        return evaluate_run(spec_payload, run, fmu_dir)
    try:
        return call_isolated("seasquirt.campaign.task:evaluate_run",
                             (spec_payload, run, fmu_dir), run_timeout)
    except RunTimeout:
        error = timeout_message(run_timeout)
    except (RunnerDied, RunnerError) as failure:
        error = str(failure)
    spec = _spec(spec_payload)
    return failed_row(spec, run, error, scenario_for(spec, run), fmu_dir)


def warm_task(spec_payload: dict, fmu_dir: str | None = None, run_timeout: float = 0.0):
    """Get a worker ready for the campaign's runs (a dask task, one per worker).

    With a run timeout, start this thread's run child and warm it
    (:func:`warm_up` there, under the same limit); with none, warm this process.

    Returns
    -------
    float or str
        The seconds it took, or what went wrong (a warm-up never raises: the
        runs record their own error).
    """
    started = wallclock.perf_counter()
    try:
        if run_timeout:
            call_isolated("seasquirt.campaign.task:warm_up", (spec_payload, fmu_dir),
                          run_timeout)
        else:
            warm_up(spec_payload, fmu_dir)
    except (RunTimeout, RunnerDied, RunnerError) as failure:
        return f"warm-up failed: {failure}"
    except Exception as error:  # noqa: BLE001 - the runs will report it in their rows
        return f"warm-up failed: {type(error).__name__}: {error}"
    return wallclock.perf_counter() - started


def warm_up(spec_payload: dict, fmu_dir: str | None = None) -> None:
    """Import what a run needs and load the base scenario's FMUs once in this process.

    The FMUs are read, extracted and instantiated by a :class:`~seasquirt.master.Master`
    that is closed again: their descriptions, extractions and libraries stay loaded
    for the runs (:mod:`seasquirt.fmu_lookup`).
    """
    from ..master import Master
    from ..run import run_scenario  # noqa: F401 - imported for the runs

    master = Master(base_scenario(_spec(spec_payload)), fmu_dir=Path(fmu_dir) if fmu_dir
                    else None)
    master.close()


def _spec(payload: dict) -> CampaignSpec:
    return campaign_from_data(payload["data"], payload["source"], Path(payload["base_dir"]))


def evaluate_run(spec_payload: dict, run: dict, fmu_dir: str | None = None) -> dict:
    """Fly one planned run in this process and return its row.

    The FMUs are loaded by this process's own Master: nothing from fmpy is
    pickled across processes. A run that raises (an FMU that cannot load, a
    ceiling fit that fails) is a row with its ``error``.
    """
    from ..run import run_scenario

    spec = _spec(spec_payload)
    scenario = scenario_for(spec, run)
    fmu_path = Path(fmu_dir) if fmu_dir else None
    try:
        if spec.ceiling:
            from ..studies.ceiling import run_ceiling
            output, fit_columns, error = run_ceiling(scenario, fmu_path)
            if error:
                return failed_row(spec, run, error, scenario, fmu_dir, output.summary,
                                  fit_columns)
        else:
            output, fit_columns = run_scenario(scenario, out_dir=None, fmu_dir=fmu_path,
                                               plot=False), {}
    except Exception as error:  # noqa: BLE001 - the run fails, the campaign goes on
        return failed_row(spec, run, f"{type(error).__name__}: {error}".replace("\n", " "),
                          scenario, fmu_dir)
    row = {"run": run["run"], "seed": run["seed"], **recorded_values(spec, run), **fit_columns}
    row.update(run_metrics(output.summary, output.result, safety_net_limits(scenario)))
    if spec.segment_length:
        row.update(segment_metrics(output.result, spec.segment_length,
                                   segment_count(spec, scenario)))
    row.update(component_hashes(scenario, fmu_dir, output.summary))
    row["error"] = output.error or ""
    return row


def failed_row(spec: CampaignSpec, run: dict, error: str, scenario=None, fmu_dir=None,
               summary: dict | None = None, extra: dict | None = None) -> dict:
    """The row of a run that produced no metrics: its planned values, FMU hashes and error."""
    row = {"run": run["run"], "seed": run["seed"], **recorded_values(spec, run), **(extra or {})}
    row.update(component_hashes(scenario or base_scenario(spec), fmu_dir, summary))
    row["error"] = error
    return row


def segment_count(spec: CampaignSpec, scenario=None) -> int:
    """Segments of ``spec.segment_length`` from t = 0 to its runs' stop time (0 without)."""
    if not spec.segment_length:
        return 0
    scenario = scenario or base_scenario(spec)
    return int(math.ceil(scenario.experiment.stop_time / spec.segment_length - 1e-9))


def hash_columns(scenario) -> list:
    """The table's FMU hash columns: ``fmu_sha256.<component>``, in the scenario's order."""
    return [f"{HASH_PREFIX}{name}" for name in scenario.components]


def component_hashes(scenario, fmu_dir=None, summary: dict | None = None) -> dict:
    """{``fmu_sha256.<component>``: SHA-256 of its FMU file} of every component.

    Taken from a run summary's ``fmus`` where the run loaded the FMU, else from
    the file the component names (empty if it cannot be found: that run's
    error says why).
    """
    from ..fmu_lookup import resolve_fmu

    loaded = (summary or {}).get("fmus", {}) or {}
    hashes = {}
    for name, component in scenario.components.items():
        digest = (loaded.get(name) or {}).get("sha256", "")
        if not digest:
            try:
                digest = _file_hash(resolve_fmu(component.fmu, Path(fmu_dir) if fmu_dir
                                                else None))
            except (OSError, ValueError):  # ScenarioError is a ValueError
                digest = ""
        hashes[f"{HASH_PREFIX}{name}"] = digest
    return hashes


def _file_hash(path: Path) -> str:
    status = os.stat(path)
    key = (str(Path(path).resolve()), status.st_size, status.st_mtime_ns)
    if key not in _HASHES:
        _HASHES[key] = file_sha256(path)
    return _HASHES[key]
