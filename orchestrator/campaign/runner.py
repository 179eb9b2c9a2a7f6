"""Running a campaign: its runs as dask tasks, the table they fill, and resuming it.

Results: ``DIR/runs.csv`` holds one row per finished run (header first,
appended and fsync'd as each run finishes, so an interrupted campaign keeps its
rows); ``--resume`` runs only the runs not in it. ``DIR/campaign.json`` records
the spec and its fingerprint (a resumed campaign must have the same plan);
``DIR/summary.png`` plots the metric distributions. Each row records, besides
the run's values and metrics, the SHA-256 of every component's FMU file
(``fmu_sha256.<component>``), so a table says which builds flew it. Each dask
worker loads the FMUs itself (nothing from fmpy crosses a process boundary),
by default in a child process that ends a run past its wall-clock limit
(:mod:`.isolation`). Before the first run, every worker starts that child and
loads the campaign's FMUs in it, all workers at once (:func:`warm_workers`), so
the report tells the start-up (``start_up_s``) from the runs (``runs_wall_s``).
The local cluster listens on 127.0.0.1 only, one single-threaded process per
worker, its housekeeping slowed to what second-long tasks need
(:data:`LOCAL_CLUSTER_CONFIG`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time as wallclock
from pathlib import Path

from ..metrics import segment_columns
from .isolation import DEFAULT_RUN_TIMEOUT
from .plan import plan_runs, recorded_values
from .report import METRIC_COLUMNS, plot_summary
from .spec import CampaignError, CampaignSpec, base_scenario
# The task a worker runs lives in .task; its names stay importable from here.
from .task import component_hashes, hash_columns, run_task, segment_count, warm_task

__all__ = ["run_campaign", "run_task", "start_client", "warm_workers", "worker_payload",
           "read_rows", "segment_count", "ProgressBar", "Table", "ROWS_FILE", "SPEC_FILE",
           "PLOT_FILE", "same_plan", "LOCAL_CLUSTER_CONFIG"]

ROWS_FILE = "runs.csv"
SPEC_FILE = "campaign.json"
PLOT_FILE = "summary.png"

# dask's housekeeping on a local cluster, slowed to what a campaign of second-long
# tasks needs. With dask's defaults an idle cluster of 2 workers burns about 6 % of
# a 2-core machine, CPU its runs then lack (most of it the workers' statistical
# profiler sampling every 10 ms and the 20 ms event-loop health ticks); with these,
# about 1 % (benchmarks/system_campaign.py measures it).
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,  # feeds only the dashboard's profile page
    "distributed.admin.tick.interval": "1s",  # event-loop health check; it warns after 3 s
    "distributed.admin.system-monitor.interval": "5s",  # the dashboard's CPU and memory plots
    "distributed.worker.memory.monitor-interval": "1s",  # spill, pause and terminate checks
}


def _columns(runs: list, spec: CampaignSpec) -> list:
    value_columns = list(runs[0]["values"]) if runs else []
    value_columns += [key for key in spec.fixed if key not in value_columns]
    fit_columns = []
    if spec.ceiling:
        from ..studies.ceiling import FIT_COLUMNS
        fit_columns = list(FIT_COLUMNS)
    return (["run", "seed"] + value_columns + fit_columns + list(METRIC_COLUMNS)
            + list(segment_columns(segment_count(spec))) + hash_columns(base_scenario(spec))
            + ["error"])


def _cell(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def read_rows(path: Path) -> list:
    """Rows of a campaign table as dicts of strings (complete lines only)."""
    path = Path(path)
    if not path.exists():
        return []
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]  # a run cut off mid-line is not done
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        return []
    return [dict(zip(header, row)) for row in reader if len(row) == len(header)]


class Table:
    """Append-only CSV: header once, one fsync'd line per finished run."""

    def __init__(self, path: Path, columns: list):
        self.path = Path(path)
        self.columns = columns
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):  # drop a half-written last line
                with open(self.path, "r+b") as stream:
                    stream.truncate(data.rfind(b"\n") + 1)
            first = data.split(b"\n", 1)[0].decode() if data else ""
            if first and next(csv.reader([first])) != columns:
                raise CampaignError(_columns_differ(self.path, next(csv.reader([first])),
                                                   columns))
        self.stream = open(self.path, "a", newline="")
        if self.stream.tell() == 0:
            self._write(columns)

    def _write(self, cells):
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(cells)
        self.stream.write(buffer.getvalue())
        self.stream.flush()
        os.fsync(self.stream.fileno())

    def append(self, row: dict):
        self._write([_cell(row.get(c, "")) for c in self.columns])

    def close(self):
        self.stream.close()


def _columns_differ(path: Path, found: list, expected: list) -> str:
    """What is wrong with a table of other columns, and what to do about it."""
    missing = [c for c in expected if c not in found]
    extra = [c for c in found if c not in expected]
    names = "; ".join(part for part in (
        f"it lacks {_few(missing)}" if missing else "", f"it has {_few(extra)} besides" if extra
        else "", "" if missing or extra else "its columns are in another order") if part)
    return (f"{path}: its columns differ from this campaign's ({names}): it was written by "
            "another version of seasquirt or another spec, and rows of two layouts cannot "
            f"share a table. Move {path.parent} aside (its finished runs are kept there) and "
            "run again to fly the campaign afresh, or write this one to another output "
            "directory")


def _few(columns: list, shown: int = 3) -> str:
    text = ", ".join(columns[:shown])
    return text + (f" and {len(columns) - shown} more" if len(columns) > shown else "")


class ProgressBar:
    """``[#####-----] 12/20 runs, 1 failed, 0:42 elapsed, ETA 0:30`` on one line.

    Written here rather than taken from a package, on purpose.
    ``dask.distributed.progress`` does not fit the loop below: it blocks until
    every future is done, while the loop appends and fsyncs each row as its run
    finishes; it stops at the first task that raised, while a campaign records
    the failure and goes on; it writes to stdout, which carries the command's
    report; and it shows the share done and the time elapsed, not the runs,
    the failures or the time left. tqdm could show all of it, but would be a
    new dependency to replace these thirty lines.
    """

    def __init__(self, total: int, stream=sys.stderr, width: int = 30):
        self.total, self.stream, self.width = total, stream, width
        self.done = self.failed = 0
        self.started = wallclock.perf_counter()

    @staticmethod
    def _clock(seconds: float) -> str:
        seconds = int(round(seconds))
        return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"

    def update(self, failed: bool = False):
        self.done += 1
        self.failed += bool(failed)
        self.show()

    def show(self):
        fraction = self.done / self.total if self.total else 1.0
        filled = int(round(fraction * self.width))
        elapsed = wallclock.perf_counter() - self.started
        eta = elapsed / self.done * (self.total - self.done) if self.done else math.nan
        text = (f"\r[{'#' * filled}{'-' * (self.width - filled)}] {self.done}/{self.total} runs"
                + (f", {self.failed} failed" if self.failed else "")
                + f", {self._clock(elapsed)} elapsed"
                + (f", ETA {self._clock(eta)}" if self.done and self.done < self.total else ""))
        print(text, end="\n" if self.done >= self.total else "", file=self.stream, flush=True)


def start_client(scheduler: str | None = None, workers: int = 2):
    """A dask Client: of ``scheduler``, or of a new loopback LocalCluster.

    Every socket of the local cluster (scheduler, its always-on HTTP server on a
    free port, nannies, workers) listens on 127.0.0.1 only. The cluster runs
    with :data:`LOCAL_CLUSTER_CONFIG` (the nannies hand it to the worker
    processes); an existing scheduler keeps its own configuration.
    """
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0",
                               worker_dashboard_address=None, silence_logs=40)
    return Client(cluster), cluster


def warm_workers(client, spec_payload: dict, fmu_dir=None,
                 run_timeout: float = DEFAULT_RUN_TIMEOUT) -> dict:
    """Start every worker's run child and load the campaign's FMUs in it, all at once.

    What each worker's first run would otherwise do on its own time (start an
    interpreter, import seasquirt, numpy and scipy, read and extract the FMUs,
    load their libraries): done here on every worker in parallel, so the runs
    that follow are runs. A warm-up that fails is reported, never raised: the
    runs then record their own error.

    Parameters
    ----------
    client : dask.distributed.Client
        Its workers are warmed, one task pinned to each.
    spec_payload : dict
        The payload the runs get (:func:`~seasquirt.campaign.task.run_task`).
    fmu_dir : path, optional
        Where model names are looked up.
    run_timeout : float
        [s] The runs' limit, also the warm-up's; 0 warms the worker process itself.

    Returns
    -------
    dict
        ``{worker address: seconds the warm-up took there, or the error text}``.
    """
    workers = sorted(client.scheduler_info()["workers"])
    futures = {address: client.submit(warm_task, spec_payload,
                                      str(fmu_dir) if fmu_dir else None, float(run_timeout),
                                      workers=[address], allow_other_workers=False, pure=False)
               for address in workers}
    outcome = {}
    for address, future in futures.items():
        try:
            outcome[address] = future.result()
        except Exception as error:  # noqa: BLE001 - the worker is unwell: its runs will say
            outcome[address] = f"{type(error).__name__}: {error}"
    return outcome


def run_campaign(spec: CampaignSpec, out_dir: Path, client=None, workers: int = 2,
                 resume: bool = False, limit: int | None = None, fmu_dir: Path | None = None,
                 progress: bool = True, plot: bool = True,
                 run_timeout: float = DEFAULT_RUN_TIMEOUT) -> dict:
    """Run the runs of ``spec`` not yet in ``out_dir/runs.csv``; return a short report.

    ``limit`` caps the runs started in this call (an interruption on purpose).
    ``run_timeout`` [s] ends a run that outlives it (recorded as failed, the
    campaign goes on; see :mod:`.isolation`); 0 flies every run in its worker
    process, without a limit. ``wall_time_s`` in the report is the whole call's;
    ``start_up_s`` the cluster's start and the workers' warm-up
    (:func:`warm_workers`), ``runs_wall_s`` the runs' from the first submission
    to the last row.
    """
    out_dir = Path(out_dir)
    runs = plan_runs(spec)
    rows_path = out_dir / ROWS_FILE
    done_rows = read_rows(rows_path)
    _claim_out_dir(spec, out_dir, runs, done_rows, resume)
    done = {int(r["run"]) for r in done_rows if r.get("run", "").isdigit()}
    todo = [r for r in runs if r["run"] not in done]
    if limit is not None:
        todo = todo[:limit]
    report = {"planned": len(runs), "already_done": len(done), "submitted": len(todo),
              "finished": 0, "failed": 0, "rows": str(rows_path)}
    table = Table(rows_path, _columns(runs, spec))
    own_client = client is None
    cluster = None
    started = wallclock.perf_counter()
    try:
        if todo:
            if own_client:
                client, cluster = start_client(None, workers)
            payload = worker_payload(spec)
            report["warm_up"] = warm_workers(client, payload, fmu_dir, run_timeout)
            report["start_up_s"] = wallclock.perf_counter() - started
            _run_on_client(client, payload, spec, todo, fmu_dir, table, report, progress,
                           run_timeout)
            report["runs_wall_s"] = wallclock.perf_counter() - started - report["start_up_s"]
    finally:
        table.close()
        if own_client and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    report["wall_time_s"] = wallclock.perf_counter() - started
    if plot:
        rows = read_rows(rows_path)
        if rows:
            report["plot"] = str(plot_summary(rows, out_dir / PLOT_FILE, spec))
    return report


# Keys of a spec that describe it and decide nothing of its runs.
DESCRIPTIVE_KEYS = ("description",)


def same_plan(stored: dict | None, raw: dict) -> bool:
    """Whether a stored spec and ``raw`` differ at most in their description.

    A reworded description changes the fingerprint, not one run: the folder a
    campaign wrote before still resumes.
    """
    if not isinstance(stored, dict):
        return False

    def plan(data):
        return json.dumps({k: v for k, v in data.items() if k not in DESCRIPTIVE_KEYS},
                          sort_keys=True, default=str)

    return plan(stored) == plan(raw)


def _claim_out_dir(spec: CampaignSpec, out_dir: Path, runs: list, done_rows: list,
                   resume: bool) -> None:
    """Make ``out_dir`` this campaign's: refuse another plan's, or a started one without resume.

    Then write ``spec.json`` (name, source, fingerprint, run count, the spec),
    by which a later resume recognises the plan.
    """
    spec_path = out_dir / SPEC_FILE
    fingerprint = spec.fingerprint()
    if done_rows or spec_path.exists():
        if not resume:
            raise CampaignError(f"{out_dir} already holds a campaign ({len(done_rows)} runs "
                                "done): pass --resume to continue it, or choose another --out")
        if spec_path.exists():
            stored = json.loads(spec_path.read_text())
            previous = stored.get("fingerprint")
            if previous != fingerprint and not same_plan(stored.get("spec"), spec.raw):
                raise CampaignError(f"{spec_path}: the campaign there has another plan "
                                    f"(fingerprint {previous}, this spec {fingerprint}); "
                                    "use another --out")
    out_dir.mkdir(parents=True, exist_ok=True)
    from ..results import atomic_write_text
    atomic_write_text(spec_path, json.dumps({"name": spec.name, "source": spec.source,
                                             "fingerprint": fingerprint, "runs": len(runs),
                                             "spec": spec.raw}, indent=2, sort_keys=True,
                                            default=str) + "\n")


def worker_payload(spec: CampaignSpec) -> dict:
    """The spec as plain data for the workers (:func:`~seasquirt.campaign.task.run_task`)."""
    return {"data": spec.raw, "source": spec.source,
            "base_dir": str(Path(spec.source).resolve().parent)}


def _run_on_client(client, payload: dict, spec: CampaignSpec, todo: list, fmu_dir, table,
                   report: dict, progress: bool, run_timeout: float) -> None:
    """Submit ``todo`` as dask tasks and append each row to ``table`` as it finishes.

    A run that raises becomes a row with its ``error``; Ctrl-C cancels what is
    left and marks ``report["interrupted"]``. ``report`` counts what finished.
    """
    from dask.distributed import as_completed
    fingerprint = spec.fingerprint()
    futures = [client.submit(run_task, payload, run, str(fmu_dir) if fmu_dir else None,
                             float(run_timeout),
                             key=f"seasquirt-{fingerprint}-run-{run['run']}", pure=False)
               for run in todo]
    bar = ProgressBar(len(todo)) if progress else None
    try:
        for future in as_completed(futures):
            try:
                row = future.result()
            except Exception as error:  # noqa: BLE001 - the worker failed: record, go on
                run = todo[futures.index(future)]
                row = {"run": run["run"], "seed": run["seed"],
                       **recorded_values(spec, run), **component_hashes(base_scenario(spec),
                                                                        fmu_dir),
                       "error": f"{type(error).__name__}: {error}".replace("\n", " ")}
            table.append(row)
            failed = bool(row.get("error"))
            report["finished"] += 1
            report["failed"] += failed
            if bar is not None:
                bar.update(failed)
    except KeyboardInterrupt:
        for future in futures:
            future.cancel()
        report["interrupted"] = True
