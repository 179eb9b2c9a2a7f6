"""The learning study (issue 13): its campaigns (one per row of ROWS) on the same vehicles and their report.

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
this module only aggregates them (:func:`row_summary`) and writes the report
(:func:`write_report`).
"""

from __future__ import annotations

import math
import os
import sys
import time as wallclock
from pathlib import Path

import numpy as np

from .metrics import LATE_START
from .campaign.report import float_column
from .campaign.runner import ROWS_FILE, read_rows, run_campaign, start_client
from .campaign.plan import plan_runs
from .campaign.spec import campaign_from_data, load_campaign

__all__ = ["ROWS", "TARGETS", "learning_spec", "run_learning", "row_summary", "write_report",
           "plot_learned_by", "register"]

# Report row label -> campaign spec, in the report's order.
ROWS = (("PP", "learning-pp"), ("LQG", "learning-lqg"), ("SM", "learning-sm"),
        ("baseline", "learning-baseline"), ("ceiling", "learning-ceiling"),
        ("ideal sensor", "learning-ideal-sensor"))
# Issue 13's targets for the 1000 Monte Carlo vehicles (stated for pole placement).
TARGETS = {"depth_step_share": 0.90, "heading_step_share": 0.95, "depth_vehicle_share": 0.70,
           "moonshot_vehicle_share": 0.95, "envelope_limit": 0.5}
# What limits the share of vehicles meeting every depth step: that share by the
# drawn vehicle property. The six-dof vehicle at 2 ft/s holds with about
# net_buoyancy - 0.07 lbf, so net buoyancy -0.03 to 0.17 lbf is a hold within
# 0.1 lbf of zero thrust, at the dead band's edge.
BINS = {"plant.net_buoyancy": ((-math.inf, -0.03, "< -0.03 lbf (reverse hold)"),
                               (-0.03, 0.17, "-0.03 to 0.17 lbf (hold at the edge)"),
                               (0.17, math.inf, ">= 0.17 lbf (forward hold)")),
        "plant.vertical_forward_setpoint_error": ((-math.inf, 0.9, "< 0.9 lbf"),
                                                  (0.9, 1.8, "0.9 to 1.8 lbf"),
                                                  (1.8, math.inf, ">= 1.8 lbf")),
        # The 1 ft steps' 0.05 ft band against the depth gauge's noise (the A/D
        # step is 0.0587 ft): the ideal-sensor row shows what the noise costs.
        "plant.depth_noise_std": ((-math.inf, 0.02, "< 0.02 ft"),
                                  (0.02, 0.035, "0.02 to 0.035 ft"),
                                  (0.035, math.inf, ">= 0.035 ft"))}
SOURCE_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DOCS = SOURCE_ROOT / "docs"
DEFAULT_OUT = Path("results") / "learning"
REPORT_FILE = "learning.md"
FIGURE_FILE = "learning-learned-by.png"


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
                 stream=None) -> Path:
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

    Returns
    -------
    Path
        The written ``learning.md``.
    """
    out, docs = Path(out), Path(docs)
    stream = stream or sys.stderr
    specs = [(label, learning_spec(name, stop_time)) for label, name in rows]
    counts = {spec.name: min(runs or spec.runs, spec.runs) for _, spec in specs}
    own = None
    started = wallclock.perf_counter()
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
                         fmu_dir=fmu_dir, progress=progress, plot=False)
    finally:
        if own is not None:
            client.close()
            own.close()
    summaries = [row_summary(label, spec.name,
                             _selected_rows(out / spec.name / ROWS_FILE, counts[spec.name]),
                             draws={run["run"]: run["values"] for run in plan_runs(spec)})
                 for label, spec in specs]
    path = write_report(summaries, docs, stop_time=stop_time)
    print(f"wrote {path} ({wallclock.perf_counter() - started:.0f} s)", file=stream)
    return path


# -- aggregation -------------------------------------------------------------------
def _share(numerator, denominator) -> float:
    return float(numerator) / denominator if denominator else math.nan


def _median(values) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else math.nan


def row_summary(label: str, spec: str, rows: list, draws: dict | None = None) -> dict:
    """Aggregate one row's campaign table (dicts of strings, see :func:`read_rows`).

    ``draws`` (run number -> the plan's drawn values) bins the vehicles by what
    was drawn for them rather than by the table's columns, which record a
    ``[fixed]`` value where one replaced the draw (the ideal-sensor row's noise).

    Returns
    -------
    dict
        ``runs``, ``failed``; per channel (``depth``, ``heading``): ``steps``,
        ``steps_in_spec``, ``step_share``, ``vehicle_share`` (vehicles meeting
        the spec on every late step, over all runs: a failed run or one without
        a late step does not), ``learned_by`` (one value per run, NaN = never),
        ``envelope_max`` and ``envelope_over_share`` (vehicles exceeding the
        envelope by more than 0.5 ft / deg); ``non_finite`` (total values) and
        ``non_finite_runs``; ``thrust_held_std_median`` and
        ``thrust_actual_std_median`` [lbf].
    """
    runs = len(rows)
    summary = {"label": label, "spec": spec, "runs": runs,
               "failed": sum(1 for r in rows if r.get("error"))}
    for channel in ("depth", "heading"):
        steps = float_column(rows, f"{channel}.late_steps")
        met = float_column(rows, f"{channel}.late_steps_in_spec")
        every = float_column(rows, f"{channel}.late_all_in_spec")
        envelope = float_column(rows, f"{channel}.envelope_exceedance")
        total = float(np.nansum(steps)) if runs else 0.0
        summary[channel] = {
            "steps": int(total), "steps_in_spec": int(np.nansum(met)) if runs else 0,
            "step_share": _share(np.nansum(met), total),
            "vehicle_share": (_share(np.count_nonzero(every == 1.0), runs) if total
                              else math.nan),
            "learned_by": float_column(rows, f"{channel}.learned_by"),
            "envelope_max": float(np.nanmax(envelope)) if np.isfinite(envelope).any() else math.nan,
            "envelope_over_share": _share(np.count_nonzero(envelope > TARGETS["envelope_limit"]),
                                          runs)}
    non_finite = float_column(rows, "non_finite_values")
    summary["non_finite"] = int(np.nansum(non_finite)) if runs else 0
    summary["non_finite_runs"] = int(np.count_nonzero(non_finite > 0))
    summary["thrust_held_std_median"] = _median(float_column(rows, "depth.thrust_held_std_late"))
    summary["thrust_actual_std_median"] = _median(float_column(rows, "depth.thrust_actual_std_late"))
    if rows and "identification.depth.late_steps" in rows[0]:  # a ceiling row
        steps = float_column(rows, "identification.depth.late_steps")
        met = float_column(rows, "identification.depth.late_steps_in_spec")
        summary["identification"] = {
            "step_share": _share(np.nansum(met), np.nansum(steps)),
            "vehicle_share": _share(np.count_nonzero(
                float_column(rows, "identification.depth.late_all_in_spec") == 1.0), len(rows))}
    every = float_column(rows, "depth.late_all_in_spec")
    summary["by_vehicle"] = {}
    for column, bins in BINS.items():
        if draws is None:
            values = float_column(rows, column)
        else:
            values = np.array([float(draws[int(r["run"])].get(column, math.nan)) for r in rows])
        shares = []
        for low, high, _ in bins:
            inside = (values >= low) & (values < high)
            shares.append((int(np.count_nonzero(inside)),
                           _share(np.count_nonzero(inside & (every == 1.0)),
                                  np.count_nonzero(inside))))
        summary["by_vehicle"][column] = shares
    return summary


# -- report ------------------------------------------------------------------------
def _percent(value) -> str:
    return "-" if not math.isfinite(value) else f"{100.0 * value:.1f} %"


def _number(value, digits=3) -> str:
    return "-" if not math.isfinite(value) else f"{value:.{digits}g}"


def plot_learned_by(summaries: list, path: Path) -> Path:
    """ECDF of the learned-by time per row (depth and heading), the share learned by t."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import save_png

    figure, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    styles = ("-", "--", "-.", ":", (0, (5, 1)))
    for ax, channel in zip(axes, ("depth", "heading")):
        everything = np.concatenate([s[channel]["learned_by"] for s in summaries] + [[]])
        finite = everything[np.isfinite(everything)]
        left = LATE_START
        right = (float(finite.max()) if finite.size else left) + 40.0
        for k, summary in enumerate(summaries):
            values = summary[channel]["learned_by"]
            runs = summary["runs"]
            learned = np.sort(values[np.isfinite(values)])
            share = learned.size / runs if runs else math.nan
            # Share of vehicles learned by t, from 200 s to the right edge: 0 until
            # the first learned-by time, then one step up per vehicle.
            x = np.concatenate([[left], learned, [right]])
            y = np.concatenate([[0.0], np.arange(1, learned.size + 1) / runs if runs else [],
                                [share if learned.size else 0.0]])
            ax.step(x, y, where="post", linestyle=styles[k % len(styles)],
                    linewidth=2.4 - 0.35 * k, label=f"{summary['label']} ({_percent(share)})")
        ax.set_xlim(left, right)
        ax.set_title(f"{channel}: every later step meets the spec", fontsize=10)
        ax.set_xlabel("learned-by time [s] (start of the first step of the good run)")
        ax.set_ylim(0.0, 1.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", title="row (share learned)", title_fontsize=8)
    axes[0].set_ylabel("share of vehicles")
    figure.suptitle(f"Learned-by time, {summaries[0]['runs'] if summaries else 0} vehicles per "
                    "row (a vehicle that never learns stays below its row's final share)",
                    fontsize=10)
    figure.tight_layout()
    return save_png(figure, path, dpi=90, metadata={"Software": None})


def _gap(value, target) -> str:
    if not math.isfinite(value):
        return "no data"
    if value >= target:
        return "met"
    return f"{100.0 * (target - value):.1f} points short"


def _targets_paragraph(summaries: list) -> str:
    lines = []
    for s in summaries:
        depth, heading = s["depth"], s["heading"]
        envelope = depth["envelope_max"]
        lines.append(
            f"- **{s['label']}**: depth steps {_percent(depth['step_share'])} "
            f"(>= 90 %: {_gap(depth['step_share'], TARGETS['depth_step_share'])}), heading steps "
            f"{_percent(heading['step_share'])} "
            f"(>= 95 %: {_gap(heading['step_share'], TARGETS['heading_step_share'])}), vehicles "
            f"on every depth step {_percent(depth['vehicle_share'])} "
            f"(>= 70 %: {_gap(depth['vehicle_share'], TARGETS['depth_vehicle_share'])}; moonshot "
            f"95 %: {_gap(depth['vehicle_share'], TARGETS['moonshot_vehicle_share'])}), "
            f"non-finite values {s['non_finite']} ({'met' if s['non_finite'] == 0 else 'not met'}), "
            f"depth envelope exceeded by at most {_number(envelope)} ft (<= 0.5 ft: "
            + ("no data" if not math.isfinite(envelope) else
               "met" if envelope <= TARGETS["envelope_limit"] else
               f"not met on {_percent(depth['envelope_over_share'])} of the vehicles") + ").")
    return "\n".join(lines)


def _identification_note(summaries: list) -> str:
    notes = []
    for s in summaries:
        if "identification" in s:
            notes.append(
                f"The {s['label']} row's identification runs (thruster calibrated, the adaptive "
                f"PP loop) met the spec on {_percent(s['identification']['step_share'])} of "
                f"their late depth steps, and {_percent(s['identification']['vehicle_share'])} "
                "of the vehicles on every one.\n\n")
    return "".join(notes)


def _bins_table(summaries: list) -> str:
    header = ["row"] + [f"`{column.split('.', 1)[1]}` {label}"
                        for column, bins in BINS.items() for _, _, label in bins]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] * len(header)) + "|"]
    for s in summaries:
        cells = [s["label"]] + [f"{_percent(share)} ({count})" for column in BINS
                                for count, share in s["by_vehicle"].get(column, [])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(summaries: list, docs: Path, stop_time: float | None = None) -> Path:
    """Write ``docs/learning.md`` and its figure from :func:`row_summary` results."""
    docs = Path(docs)
    figure = plot_learned_by(summaries, docs / "figures" / FIGURE_FILE)
    counts = sorted({s["runs"] for s in summaries})
    count_text = " / ".join(str(c) for c in counts) or "0"
    header = ("| row | spec | runs (failed) | depth steps in spec | heading steps in spec | "
              "vehicles: every depth step | vehicles: every heading step | depth learned-by "
              "median [s] | depth envelope > 0.5 ft | depth envelope max [ft] | heading "
              "envelope max [deg] | non-finite (runs) | thrust std held / delivered, median "
              "[lbf] |")
    table = [header, "|" + "|".join(["---"] * (header.count("|") - 1)) + "|"]
    for s in summaries:
        depth, heading = s["depth"], s["heading"]
        learned = depth["learned_by"]
        table.append(
            f"| {s['label']} | `{s['spec']}` | {s['runs']} ({s['failed']}) | "
            f"{_percent(depth['step_share'])} ({depth['steps_in_spec']}/{depth['steps']}) | "
            f"{_percent(heading['step_share'])} ({heading['steps_in_spec']}/{heading['steps']}) | "
            f"{_percent(depth['vehicle_share'])} | {_percent(heading['vehicle_share'])} | "
            f"{_number(_median(learned), 4)} ({_percent(_share(np.isfinite(learned).sum(), s['runs']))} learned) | "
            f"{_percent(depth['envelope_over_share'])} | {_number(depth['envelope_max'])} | "
            f"{_number(heading['envelope_max'])} | {s['non_finite']} ({s['non_finite_runs']}) | "
            f"{_number(s['thrust_held_std_median'])} / {_number(s['thrust_actual_std_median'])} |")
    smoke = (f" with the stop time cut to {stop_time:g} s (a smoke test: the steps after "
             "200 s are few or none)" if stop_time is not None else "")
    small = counts and max(counts) < 1000
    text = f"""# Learning study: the adaptive loop against Section 3.2's specification

<!-- generated by `seasquirt learning`; do not edit by hand -->

**{count_text} vehicle(s) per row**{smoke}.{" This is a small run: the study is 1000 vehicles per row (`seasquirt learning --workers 2`); the shares below carry the sampling error of so few vehicles." if small else ""}

Every row flies the `autonomous` mission (Section 6.2.2, six-dof plant, 2 ft/s) on the same
Monte Carlo vehicles: every hydrodynamic coefficient within +-50 %, the vertical forward
set-point error U[0, 2.7] lbf, net buoyancy U[-0.2, 0.5] lbf (some vehicles hold at the dead
band's edge), the starboard set-point error U[0, 1] lbf, depth and heading noise (campaign specs
`orchestrator/campaigns/learning-*.toml`). The rows:

- **PP**: adaptive pole placement with the thrust map identified and inverted, reference-model
  feedforward, the depth EKF's smaller parameter Q and the robust fallback cancelling c
  (`autonomous` as it is);
- **LQG**, **SM**: the same loop with adaptive LQG or sliding mode on both channels;
- **baseline**: the thesis's loop before issue 13: Section 4.1's Q, no thrust-map
  identification, eq. 3.2.5 without feedforward, the robust law without a bias term, FBI
  accepting every window;
- **ceiling**: the vertical thruster calibrated and the depth estimator fixed at the reduced
  model fitted to an identification run of the same vehicle (c from its quiet holds). It is the
  issue's definition of the ceiling, but not an upper bound here: a fixed reduced model flies
  the six-dof vehicle's transients worse than the adaptive loop, which re-adapts in each step's
  window. The identification runs themselves (thruster calibrated, the adaptive loop with the
  map known to be the identity) are the oracle-actuator reference: see below the table;
- **ideal sensor**: PP as it is, on the same vehicles, with the depth gauge ideal (no noise, no
  A/D quantization): the sensor ceiling. The gap between PP and this row is what the loop loses
  to the sensor (noise up to 0.05 ft and the 0.0587 ft A/D step against a 0.05 ft band).

A step counts if it starts after 200 s (the sample before it at >= 200 s) and meets the spec if,
on the true output, it stays within 5 % of the step size of the command after at most 5 s per ft
(depth) or per 18 deg (heading), never less than 5 s, with overshoot <= 5 %. The learned-by time
is the start of the first step after which every later step meets it. The envelope exceedance is
how far the true output left the safety net's envelope around the reference model (1 ft, 18 deg).
Thrust std: the depth thrust after 200 s, commanded (held) and delivered.

{chr(10).join(table)}

![learned-by time per row]({os.path.relpath(figure, docs)})

{_identification_note(summaries)}What limits it: the share of vehicles meeting the spec on every depth step, by the vehicle's
drawn net buoyancy, vertical forward set-point error and depth noise (vehicles in the bin in
brackets; every row bins the same vehicles by their draws).

{_bins_table(summaries)}

## Against issue 13's targets

The targets (stated for pole placement on 1000 vehicles): >= 90 % of the depth steps and >= 95 %
of the heading steps after 200 s meet the spec, >= 70 % of the vehicles meet it on every depth
step (moonshot: 95 %), zero non-finite values, the depth envelope never exceeded by more than
0.5 ft.

{_targets_paragraph(summaries)}

Regenerate: `seasquirt learning --runs N --workers 2` (resumes the campaigns in
`results/learning/`; the per-run tables are `results/learning/<spec>/runs.csv`).
"""
    path = docs / REPORT_FILE
    from .results import atomic_write_text
    atomic_write_text(path, text)
    return path


# -- command line ------------------------------------------------------------------
def _cmd_learning(args) -> int:
    if args.runs is not None and args.runs < 1:
        print(f"seasquirt: error: --runs {args.runs} must be >= 1", file=sys.stderr)
        return 2
    client = None
    if args.scheduler:
        client, _ = start_client(args.scheduler)
    try:
        run_learning(runs=args.runs, out=args.out, docs=args.docs, workers=args.workers,
                     client=client, fmu_dir=args.fmu_dir, stop_time=args.stop_time,
                     progress=not args.quiet)
    finally:
        if client is not None:
            client.close()
    return 0


def register(subparsers) -> None:
    """Add ``seasquirt learning`` to the CLI."""
    parser = subparsers.add_parser(
        "learning", help="the learning study: PP, LQG, SM, baseline, ceiling, ideal-sensor "
                         "campaigns and docs/learning.md")
    parser.add_argument("--runs", type=int, default=None,
                        help="vehicles per row: the first N of the plan (default: all 1000)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the local cluster (default 2)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of an existing dask scheduler")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"campaign directories (default: {DEFAULT_OUT})")
    parser.add_argument("--docs", type=Path, default=DEFAULT_DOCS,
                        help="directory of learning.md and figures/ (default: the source "
                             "tree's docs/)")
    parser.add_argument("--stop-time", type=float, default=None,
                        help="replace the specs' stop time [s] (smoke test: a new plan, use "
                             "another --out)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.set_defaults(func=_cmd_learning)
