"""The learning study: its campaigns (one per row of ROWS) on the same vehicles and their report.

    seasquirt learning [--runs N] [--workers 2] [--out results/learning] [--docs DIR]
                       [--scheduler ADDRESS] [--stop-time S]

Runs the campaigns of :data:`ROWS` (``orchestrator/campaigns/learning-*.toml``:
1000 Monte Carlo vehicles each, the same draws in every spec) into
``OUT/<spec>/`` and writes ``DOCS/learning.md`` with
``DOCS/figures/learning-learned-by.png``. Every campaign is resumed: a run
already in ``OUT/<spec>/runs.csv`` is never run again, so an interrupted
regeneration continues where it stopped, and ``--runs 100`` after ``--runs 1000``
only rewrites the report from the first 100 vehicles. ``--runs N`` uses the
first N vehicles of the 1000-run plan (the plan, and so the output directory,
does not change with N); ``--stop-time`` changes the plan (a smoke test; use
another ``--out``).

The per-run columns are the campaign's (:data:`seasquirt.metrics.LEARNING_COLUMNS`);
this module runs the campaigns, and :mod:`seasquirt.studies.learning_report` aggregates
them (:func:`row_summary`) and writes the report (:func:`write_report`).
"""

from __future__ import annotations

import sys
import time as wallclock
from pathlib import Path

from ..campaign.command import add_run_timeout_argument
from ..campaign.isolation import DEFAULT_RUN_TIMEOUT
from ..campaign.runner import ROWS_FILE, read_rows, run_campaign, start_client
from ..campaign.plan import plan_runs
from ..campaign.spec import campaign_from_data, load_campaign
# The report's names stay importable from here, where the study's command lives.
from .learning_report import TARGETS, plot_learned_by, row_summary, write_report

__all__ = ["ROWS", "TARGETS", "learning_spec", "run_learning", "run_rows", "row_summary",
           "write_report", "plot_learned_by", "register"]

# Report row label -> campaign spec, in the report's order.
ROWS = (("PP", "learning-pp"), ("LQG", "learning-lqg"), ("SM", "learning-sm"),
        ("fixed PD (depth)", "learning-fixed-pd"),
        ("PP without the hold trim", "learning-no-trim"),
        ("PP without pitch", "learning-no-pitch"),
        ("PP, R fixed", "learning-fixed-r"),
        ("PP + accelerometer", "learning-accelerometer"),
        ("LQG + accelerometer", "learning-lqg-accelerometer"),
        ("SM + accelerometer", "learning-sm-accelerometer"), ("baseline", "learning-baseline"),
        ("ceiling", "learning-ceiling"), ("ideal sensor", "learning-ideal-sensor"),
        ("state oracle", "learning-state-oracle"))
SOURCE_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_DOCS = SOURCE_ROOT / "docs"
DEFAULT_OUT = Path("results") / "learning"


def learning_spec(name: str, stop_time: float | None = None):
    """The campaign spec ``name``, with its stop time replaced if ``stop_time`` is given."""
    spec = load_campaign(name)
    if stop_time is None:
        return spec
    return campaign_from_data(dict(spec.raw, stop_time=float(stop_time)), spec.source,
                              Path(spec.source).resolve().parent)


def _selected_rows(path: Path, runs: int) -> list:
    """Rows of the first ``runs`` planned runs in a campaign table, in run order."""
    rows = [r for r in read_rows(path) if r.get("run", "").isdigit() and int(r["run"]) < runs]
    return sorted(rows, key=lambda r: int(r["run"]))


def run_learning(runs: int | None = None, out: Path = DEFAULT_OUT, docs: Path = DEFAULT_DOCS,
                 workers: int = 2, client=None, fmu_dir: Path | None = None,
                 stop_time: float | None = None, rows=ROWS, progress: bool = True,
                 stream=None, run_timeout: float = DEFAULT_RUN_TIMEOUT) -> Path:
    """Run (or resume) every campaign of ``rows`` on its first ``runs`` vehicles; write the report.

    Parameters
    ----------
    runs : int, optional
        Vehicles per row (default: the specs' 1000).
    out : Path
        Campaign directories, ``out/<spec>/``.
    docs : Path
        Where ``learning.md`` and ``figures/`` go.
    workers : int
        Worker processes of the local cluster (when ``client`` is None).
    client : dask.distributed.Client, optional
        An existing client; otherwise one LocalCluster serves all rows.
    fmu_dir : Path, optional
        Built FMUs (default: the source tree's build/fmus).
    stop_time : float, optional
        [s] Replace the specs' stop time (changes the plan: smoke tests only).
    rows : sequence of (label, spec name)
        The report's rows (default :data:`ROWS`).
    progress : bool
        Show each campaign's progress bar.
    stream : file, optional
        Where the per-row progress lines go (default: sys.stderr).
    run_timeout : float
        [s] Wall-clock limit of one run (0: none), :func:`run_campaign`'s.

    Returns
    -------
    Path
        The written ``learning.md``.
    """
    started = wallclock.perf_counter()
    summaries = run_rows(rows, runs=runs, out=out, workers=workers, client=client,
                         fmu_dir=fmu_dir, stop_time=stop_time, progress=progress, stream=stream,
                         run_timeout=run_timeout)
    path = write_report(summaries, docs, stop_time=stop_time)
    print(f"wrote {path} ({wallclock.perf_counter() - started:.0f} s)", file=stream or sys.stderr)
    return path


def run_rows(rows, runs: int | None = None, out: Path = DEFAULT_OUT, workers: int = 2,
             client=None, fmu_dir: Path | None = None, stop_time: float | None = None,
             progress: bool = True, stream=None,
             run_timeout: float = DEFAULT_RUN_TIMEOUT) -> list:
    """Run (or resume) the campaigns of ``rows`` on their first ``runs`` vehicles.

    The arguments are :func:`run_learning`'s; returns one :func:`row_summary`
    per row, in order (the learning report and docs/beyond.md share the runs).
    """
    out = Path(out)
    stream = stream or sys.stderr
    specs = [(label, learning_spec(name, stop_time)) for label, name in rows]
    counts = {spec.name: min(runs or spec.runs, spec.runs) for _, spec in specs}
    own = None
    try:
        for label, spec in specs:
            count = counts[spec.name]
            directory = out / spec.name
            missing = count - len(_selected_rows(directory / ROWS_FILE, count))
            print(f"learning {label} ({spec.name}): {count - missing} of {count} run(s) done, "
                  f"{missing} to run", file=stream, flush=True)
            if missing <= 0:
                continue
            if client is None:
                client, own = start_client(None, workers)
            run_campaign(spec, directory, client=client, resume=True, limit=missing,
                         fmu_dir=fmu_dir, progress=progress, plot=False,
                         run_timeout=run_timeout)
    finally:
        if own is not None:
            client.close()
            own.close()
    return [row_summary(label, spec.name,
                        _selected_rows(out / spec.name / ROWS_FILE, counts[spec.name]),
                        draws={run["run"]: run["values"] for run in plan_runs(spec)})
            for label, spec in specs]


# -- command line ------------------------------------------------------------------
def run_with_client(args, run, **arguments) -> int:
    """Call ``run`` with the arguments of :func:`add_study_arguments` and its own.

    Refuses ``--runs`` below 1 (exit 2); connects to ``--scheduler`` if given
    (else ``run`` starts a LocalCluster of ``--workers``) and closes it after.
    """
    if args.runs is not None and args.runs < 1:
        print(f"seasquirt: error: --runs {args.runs} must be >= 1", file=sys.stderr)
        return 2
    client = None
    if args.scheduler:
        client, _ = start_client(args.scheduler)
    try:
        run(runs=args.runs, out=args.out, docs=args.docs, workers=args.workers, client=client,
            fmu_dir=args.fmu_dir, stop_time=args.stop_time, progress=not args.quiet,
            run_timeout=args.run_timeout, **arguments)
    finally:
        if client is not None:
            client.close()
    return 0


def add_study_arguments(parser, report: str) -> None:
    """The options a campaign study's command shares: workers, scheduler, out, docs, stop time."""
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the local cluster (default 2)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of an existing dask scheduler")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"campaign directories (default: {DEFAULT_OUT})")
    parser.add_argument("--docs", type=Path, default=DEFAULT_DOCS,
                        help=f"directory of {report} and figures/ (default: the source "
                             "tree's docs/)")
    parser.add_argument("--stop-time", type=float, default=None,
                        help="replace the specs' stop time [s] (smoke test: a new plan, use "
                             "another --out)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    add_run_timeout_argument(parser)


def _cmd_learning(args) -> int:
    return run_with_client(args, run_learning)


def register(subparsers) -> None:
    """Add ``seasquirt learning`` to the CLI."""
    parser = subparsers.add_parser(
        "learning", help="the learning study: the campaigns of its rows ("
                         + "; ".join(label for label, _ in ROWS) + ") and docs/learning.md")
    parser.add_argument("--runs", type=int, default=None,
                        help="vehicles per row: the first N of the plan (default: all 1000)")
    add_study_arguments(parser, "learning.md")
    parser.set_defaults(func=_cmd_learning)
