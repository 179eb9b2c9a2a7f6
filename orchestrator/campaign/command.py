"""``seasquirt campaign``: load a spec, run it (resuming on request), say what was written."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .isolation import DEFAULT_RUN_TIMEOUT
from .runner import run_campaign, start_client
from .spec import builtin_campaigns, load_campaign

__all__ = ["cmd_campaign", "register", "add_run_timeout_argument", "RUN_TIMEOUT_HELP"]

RUN_TIMEOUT_HELP = (f"end a run that outlives S seconds of wall-clock time (a hung FMU) and "
                    f"record it as failed (default {DEFAULT_RUN_TIMEOUT:g}: some 90 times the "
                    "longest built-in run; 0 = no limit, each run in its worker process)")


def add_run_timeout_argument(parser) -> None:
    """``--run-timeout S``, shared by the commands that fly campaigns."""
    parser.add_argument("--run-timeout", type=_seconds, default=DEFAULT_RUN_TIMEOUT,
                        metavar="S", help=RUN_TIMEOUT_HELP)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a number of seconds >= 0")
    return value


def cmd_campaign(args) -> int:
    spec = load_campaign(args.spec)
    out_dir = Path(args.out) if args.out else Path("results") / "campaigns" / spec.name
    client, cluster = (start_client(args.scheduler, args.workers) if args.scheduler
                       else (None, None))
    print(f"campaign {spec.name} ({spec.source}): {spec.method}, scenario {spec.scenario}"
          + (f", scheduler {args.scheduler}" if args.scheduler else
             f", local cluster of {args.workers} worker(s) on 127.0.0.1"), file=sys.stderr)
    try:
        report = run_campaign(spec, out_dir, client=client, workers=args.workers,
                              resume=args.resume, limit=args.limit, fmu_dir=args.fmu_dir,
                              progress=not args.quiet, plot=not args.no_plot,
                              run_timeout=args.run_timeout)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    print(f"{report['finished']} run(s) finished ({report['failed']} failed), "
          f"{report['already_done']} already done, {report['planned']} planned; "
          f"{report['wall_time_s']:.1f} s wall")
    print(f"wrote csv: {report['rows']}")
    if "plot" in report:
        print(f"wrote png: {report['plot']}")
    return 1 if report["failed"] or report.get("interrupted") else 0


def register(subparsers) -> None:
    """Add ``seasquirt campaign`` to the CLI."""
    parser = subparsers.add_parser(
        "campaign", help="Monte Carlo or grid campaign of a scenario on dask.distributed")
    parser.add_argument("spec", help="campaign TOML file or built-in campaign name "
                        f"({', '.join(builtin_campaigns()) or 'none'})")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of an existing dask scheduler (default: a LocalCluster "
                             "on 127.0.0.1)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the local cluster (default 2)")
    parser.add_argument("--resume", action="store_true",
                        help="continue a campaign in --out: run only the runs not in its table")
    parser.add_argument("--out", help="output directory (default: results/campaigns/<name>)")
    parser.add_argument("--limit", type=int, default=None,
                        help="start at most this many of the remaining runs")
    add_run_timeout_argument(parser)
    parser.add_argument("--no-plot", action="store_true", help="skip the summary PNG")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=cmd_campaign)
