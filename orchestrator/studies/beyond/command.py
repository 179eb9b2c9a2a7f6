"""`seasquirt beyond`: fly every section's nominal cases and Monte Carlo rows, store the
results, write the report."""

from __future__ import annotations

import sys
import time as wallclock
from pathlib import Path

from ...campaign.isolation import DEFAULT_RUN_TIMEOUT
from ..learning import DEFAULT_DOCS, DEFAULT_OUT, add_study_arguments, run_rows, run_with_client
from .fast import fast_case_summary, fast_cases
from .gyro import gyro_summary
from .lag import lag_cases, lag_summary
from .pitch import nominal_summary
from .pool import run_jobs
from .report import REPORT_FILE, SECTIONS, results_path, save_results, write_report
from .settings import (DEFAULT_RUNS, FAST_ROWS, GYRO_MISSIONS, GYRO_ROWS, LAG_ROWS,
                       NOMINAL_SEEDS, SPEED_IMPROVED, SPEED_MODES, SPEED_ROWS, TRIM_SPEEDS,
                       TURN_CONDITIONS, loop_rows, loops)
from .speeds import speed_summary
from .turns import trim_at_speed, turn_condition_summary

__all__ = ["nominal_jobs", "monte_carlo_rows", "run_beyond", "register"]


def nominal_jobs() -> dict:
    """Section -> [(function, arguments)] of its nominal flights, the longest section
    (the speed missions) first, so the worker processes finish together."""
    return {
        "speeds": [(speed_summary, (mode,)) for mode in SPEED_MODES + (SPEED_IMPROVED,)],
        "nominal": [(nominal_summary, (loop,)) for loop in loops()],
        "gyro": [(gyro_summary, (scenario, window, aided))
                 for scenario, window in GYRO_MISSIONS for aided in (False, True)],
        "conditions": [(turn_condition_summary, case) for case in TURN_CONDITIONS],
        "lags": [(lag_summary, case) for case in lag_cases()],
        "fast": [(fast_case_summary, case) for case in fast_cases()]}


def monte_carlo_rows() -> dict:
    """Section key of the results -> (label, campaign) rows, in the order they run."""
    return {"campaigns": loop_rows(), "gyro_campaigns": GYRO_ROWS, "lag_campaigns": LAG_ROWS,
            "fast_campaigns": FAST_ROWS, "speed_campaigns": SPEED_ROWS}


def run_beyond(runs: int = DEFAULT_RUNS, out: Path = DEFAULT_OUT, docs: Path = DEFAULT_DOCS,
               workers: int = 2, client=None, fmu_dir: Path | None = None,
               stop_time: float | None = None, progress: bool = True, stream=None,
               seeds=NOMINAL_SEEDS, run_timeout: float = DEFAULT_RUN_TIMEOUT) -> Path:
    """Fly every section on the nominal vehicle and the Monte Carlo vehicles; write the report.

    The arguments are :func:`seasquirt.studies.learning.run_learning`'s (``runs``: the
    Monte Carlo vehicles per row), and ``seeds``, the nominal missions' seeds.
    The nominal flights run in ``workers`` processes (:func:`run_jobs`). The
    results are stored in ``out`` (:func:`results_path`) before the report is
    written from them.
    """
    stream = stream or sys.stderr
    started = wallclock.perf_counter()
    flown = dict(seeds=tuple(seeds), stop_time=stop_time, fmu_dir=fmu_dir)
    sections = nominal_jobs()
    jobs = [(function, arguments, flown) for calls in sections.values()
            for function, arguments in calls]
    summaries = iter(run_jobs(jobs, workers))
    results = {name: [next(summaries) for _ in calls] for name, calls in sections.items()}
    results["trims"] = [trim_at_speed(speed) for speed in TRIM_SPEEDS]
    print(f"beyond: nominal vehicle flown ({wallclock.perf_counter() - started:.0f} s)",
          file=stream, flush=True)
    groups = monte_carlo_rows()
    rows = run_rows([row for group in groups.values() for row in group], runs=runs, out=out,
                    workers=workers, client=client, fmu_dir=fmu_dir, stop_time=stop_time,
                    progress=progress, stream=stream, run_timeout=run_timeout)
    for name, group in groups.items():
        results[name], rows = rows[:len(group)], rows[len(group):]
    results.update({key: [] for key in SECTIONS if key not in results},
                   runs=runs, stop_time=stop_time, seeds=list(seeds))
    save_results(results, results_path(out))
    path = write_report(results, docs)
    print(f"wrote {path} ({wallclock.perf_counter() - started:.0f} s)", file=stream)
    return path


def _cmd_beyond(args) -> int:
    if args.seeds < 1:
        print(f"seasquirt: error: --seeds {args.seeds} must be >= 1", file=sys.stderr)
        return 2
    return run_with_client(args, run_beyond, seeds=range(1, args.seeds + 1))


def register(subparsers) -> None:
    """Add ``seasquirt beyond`` to the CLI."""
    parser = subparsers.add_parser(
        "beyond", help="Chapter 7.2's improvements against the thesis's loop: docs/beyond.md")
    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS,
                        help=f"Monte Carlo vehicles per loop (default {DEFAULT_RUNS}); the "
                             "campaigns are the learning study's, shared")
    parser.add_argument("--seeds", type=int, default=len(NOMINAL_SEEDS),
                        help=f"nominal missions, seeds 1..N (default {len(NOMINAL_SEEDS)})")
    add_study_arguments(parser, REPORT_FILE)
    parser.set_defaults(func=_cmd_beyond)
