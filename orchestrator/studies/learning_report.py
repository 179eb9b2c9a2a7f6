"""The learning study's report: each row's summary of its campaign, the table, figure and text.

:func:`row_summary` aggregates one row's campaign table (the per-run columns
of :data:`seasquirt.metrics.LEARNING_COLUMNS`); :func:`write_report` writes
``learning.md`` and its figure from those summaries against the study's
:data:`TARGETS`. :mod:`seasquirt.studies.learning` runs the campaigns and calls both.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..campaign.report import float_column
from ..metrics import LATE_START

__all__ = ["TARGETS", "BINS", "REPORT_FILE", "FIGURE_FILE", "row_summary", "segment_summary",
           "plot_learned_by", "write_report", "results_table", "step_size_table",
           "targets_paragraph"]

# The study's targets for the 1000 Monte Carlo vehicles (stated for pole placement).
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
REPORT_FILE = "learning.md"
FIGURE_FILE = "learning-learned-by.png"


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
        ``non_finite_runs``; ``thrust_held_std_median``,
        ``thrust_actual_std_median`` and ``thrust_holds_std_median`` (the
        delivered thrust's in the holds, NaN for a table without that column)
        [lbf]. A campaign with ``segment_length``
        adds ``segments``: per segment, per channel, ``steps``, ``steps_in_spec``,
        ``step_share`` and ``vehicle_share`` (:func:`segment_summary`).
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
    unit_steps = float_column(rows, "depth.late_unit_steps")
    unit_met = float_column(rows, "depth.late_unit_steps_in_spec")
    depth = summary["depth"]
    depth["unit_steps"] = int(np.nansum(unit_steps)) if runs else 0
    depth["unit_step_share"] = _share(np.nansum(unit_met), np.nansum(unit_steps))
    depth["larger_step_share"] = _share(depth["steps_in_spec"] - np.nansum(unit_met),
                                        depth["steps"] - np.nansum(unit_steps))
    non_finite = float_column(rows, "non_finite_values")
    summary["non_finite"] = int(np.nansum(non_finite)) if runs else 0
    summary["non_finite_runs"] = int(np.count_nonzero(non_finite > 0))
    summary["thrust_held_std_median"] = _median(float_column(rows, "depth.thrust_held_std_late"))
    summary["thrust_actual_std_median"] = _median(float_column(rows, "depth.thrust_actual_std_late"))
    summary["thrust_holds_std_median"] = (
        _median(float_column(rows, "depth.thrust_actual_std_holds"))
        if rows and "depth.thrust_actual_std_holds" in rows[0] else math.nan)
    if rows and "identification.depth.late_steps" in rows[0]:  # a ceiling row
        steps = float_column(rows, "identification.depth.late_steps")
        met = float_column(rows, "identification.depth.late_steps_in_spec")
        summary["identification"] = {
            "step_share": _share(np.nansum(met), np.nansum(steps)),
            "vehicle_share": _share(np.count_nonzero(
                float_column(rows, "identification.depth.late_all_in_spec") == 1.0), len(rows))}
    if rows and "segment1.depth.late_steps" in rows[0]:
        summary["segments"] = segment_summary(rows)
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


def segment_summary(rows: list) -> list:
    """Per segment of a segmented campaign's table (columns ``segment<k>.<channel>.*``,
    :func:`seasquirt.metrics.segment_metrics`), per channel: ``steps``,
    ``steps_in_spec``, ``step_share`` and ``vehicle_share`` (runs meeting the
    spec on every late step of the segment, over all runs: a failed run, or
    one without a late step there, does not).
    """
    segments = []
    k = 1
    while rows and f"segment{k}.depth.late_steps" in rows[0]:
        segment = {}
        for channel in ("depth", "heading"):
            steps = float_column(rows, f"segment{k}.{channel}.late_steps")
            met = float_column(rows, f"segment{k}.{channel}.late_steps_in_spec")
            every = np.count_nonzero((steps > 0) & (met == steps))
            segment[channel] = {"steps": int(np.nansum(steps)),
                                "steps_in_spec": int(np.nansum(met)),
                                "step_share": _share(np.nansum(met), np.nansum(steps)),
                                "vehicle_share": _share(every, len(rows))}
        segments.append(segment)
        k += 1
    return segments


# -- report ------------------------------------------------------------------------
def _percent(value) -> str:
    return "-" if not math.isfinite(value) else f"{100.0 * value:.1f} %"


def _number(value, digits=3) -> str:
    return "-" if not math.isfinite(value) else f"{value:.{digits}g}"


format_percent, format_number = _percent, _number  # the public names other reports use


def plot_learned_by(summaries: list, path: Path) -> Path:
    """ECDF of the learned-by time per row (depth and heading), the share learned by t."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plot import save_png

    figure, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    styles = ("-", "--", "-.", ":", (0, (5, 1)))
    widths = (2.4, 1.5, 0.9)  # a tier per round of styles: 15 rows stay apart (13 today)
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
                    linewidth=widths[k // len(styles) % len(widths)],
                    label=f"{summary['label']} ({_percent(share)})")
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


def targets_paragraph(summaries: list) -> str:
    """One bullet per row: its shares against :data:`TARGETS`."""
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


def step_size_table(summaries: list) -> str:
    """The late depth steps in spec by the step's size (1 ft, larger), one line per row."""
    lines = ["| row | late depth steps of 1 ft (band 0.05 ft) in spec | larger steps in spec "
             "(the mission's are 2 ft: band 0.1 ft) |", "|---|---|---|"]
    for s in summaries:
        depth = s["depth"]
        lines.append(f"| {s['label']} | {_percent(depth['unit_step_share'])} of "
                     f"{depth['unit_steps']} | {_percent(depth['larger_step_share'])} of "
                     f"{depth['steps'] - depth['unit_steps']} |")
    return "\n".join(lines)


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
    """Write ``docs/learning.md`` and its figure from :func:`row_summary` results.

    Parameters
    ----------
    summaries : list of dict
        One :func:`row_summary` per row, in the report's order.
    docs : Path
        Where ``learning.md`` and ``figures/`` go.
    stop_time : float, optional
        [s] The smoke test's stop time, named in the report's first line.

    Returns
    -------
    Path
        The written ``learning.md``.
    """
    docs = Path(docs)
    figure = plot_learned_by(summaries, docs / "figures" / FIGURE_FILE)
    counts = sorted({s["runs"] for s in summaries})
    smoke = (f" with the stop time cut to {stop_time:g} s (a smoke test: the steps after "
             "200 s are few or none)" if stop_time is not None else "")
    small = counts and max(counts) < 1000
    text = _REPORT.format(
        count_text=" / ".join(str(c) for c in counts) or "0", smoke=smoke,
        small_note=_SMALL_RUN_NOTE if small else "", table=results_table(summaries),
        figure=os.path.relpath(figure, docs), identification=_identification_note(summaries),
        bins=_bins_table(summaries), step_sizes=step_size_table(summaries),
        targets=targets_paragraph(summaries))
    path = docs / REPORT_FILE
    from ..results import atomic_write_text
    atomic_write_text(path, text)
    return path


def results_table(summaries: list) -> str:
    """The report's table: one line per row of every step, vehicle, envelope and thrust figure."""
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
    return "\n".join(table)


_SMALL_RUN_NOTE = (" This is a small run: the study is 1000 vehicles per row (`seasquirt learning "
                   "--workers 2`); the shares below carry the sampling error of so few vehicles.")
# The report's text; write_report fills in the measured parts (str.format fields).
_REPORT = """# Learning study: the adaptive loop against Section 3.2's specification

<!-- generated by `seasquirt learning`; do not edit by hand -->

**{count_text} vehicle(s) per row**{smoke}.{small_note}

Every row flies the `autonomous` mission (Section 6.2.2, six-dof plant, 2 ft/s) on the same
Monte Carlo vehicles: every hydrodynamic coefficient within +-50 %, the vertical forward
set-point error U[0, 2.7] lbf, net buoyancy U[-0.2, 0.5] lbf (some vehicles hold at the dead
band's edge), the starboard set-point error U[0, 1] lbf, depth and heading noise (campaign specs
`orchestrator/campaigns/learning-*.toml`). The rows:

- **PP**: adaptive pole placement with the thrust map identified and inverted, reference-model
  feedforward, the depth EKF's smaller parameter Q, the robust fallback cancelling c, the depth
  model told the pitch sensor and integral action in the holds (`autonomous` as it is);
- **LQG**, **SM**: the same loop with adaptive LQG or sliding mode on both channels;
- **fixed PD (depth)**: the same estimator, a fixed PD on its depth state, rate and c through
  the thrust map's inverse (8 lbf/ft, 12 lbf s/ft; `RobustController` with `feedback =
  estimate`, scenario `autonomous-fixed-pd`): the reference every adaptive depth law must beat
  (the depth law's design, chosen on the first 200 vehicles and reported on the other 800:
  [law-design.md](law-design.md));
- **PP without the hold trim**: PP with `hold_integral_time` 0 on both controllers: the laws
  hold whatever offset the frozen parameters leave (controller readme);
- **PP without pitch**: PP with the depth model eq. 2.2.2 alone (`pitch_speed` 0), as
  before the pitch term (docs/beyond.md);
- **PP, R fixed**: PP with the depth EKF's R at its set 10 ft^2 whatever the gauge's noise
  (`r_noise_reference` 0), as before R followed the gauge's noise, estimated on line from the
  readings' second differences, in the holds (SeaSquirtEstimator readme);
- **PP + accelerometer**: PP with a vertical accelerometer, which Table 2.1 does not have
  (0.003 ft/s^2 of noise per 0.2 s mean, about 60 ug/sqrt(Hz), and a 0.03 ft/s^2 bias): the
  laws get the depth and rate of a filter that integrates it and corrects depth, rate and the
  accelerometer's bias with the gauge (`accelerometer_noise`, scenario
  `autonomous-accelerometer`; SeaSquirtEstimator readme). The estimator still learns from the
  gauge alone;
- **LQG + accelerometer**, **SM + accelerometer**: the LQG and SM rows on the accelerometer
  vehicle (scenarios `autonomous-lqg-accelerometer` and `autonomous-sm-accelerometer`, each
  only `extends = ["autonomous-lqg", "autonomous-accelerometer"]` or its SM twin);
- **baseline**: the thesis's loop (profile `thesis`): Section 4.1's Q, no thrust-map
  identification, eq. 3.2.5 without feedforward, the robust law without a bias term, FBI
  accepting every window;
- **ceiling**: the vertical thruster calibrated and the depth estimator fixed at the reduced
  model fitted to an identification run of the same vehicle (c from its quiet holds). It is the
  study's definition of the ceiling, but not an upper bound here: a fixed reduced model flies
  the six-dof vehicle's transients worse than the adaptive loop, which re-adapts in each step's
  window. The identification runs themselves (thruster calibrated, the adaptive loop with the
  map known to be the identity) are the oracle-actuator reference: see below the table;
- **ideal sensor**: PP as it is, on the same vehicles, with the depth gauge ideal (no noise, no
  A/D quantization): the sensor ceiling. The gap between PP and this row is what the loop loses
  to the sensor (noise up to 0.05 ft and the 0.0587 ft A/D step against a 0.05 ft band);
- **state oracle**: PP as it is, on the same vehicles and the same noisy gauge, with the depth
  controller fed the true depth and depth rate instead of the estimator's state estimate and
  rate (scenario `autonomous-state-oracle`); the estimator still learns the parameters, c and
  the thrust map from the noisy gauge and runs the reference model, gating and safety net. The
  gap from PP to this row is what the state estimate costs; what is left to the spec is the
  learning's and the laws'.

A step counts if it starts after 200 s (the sample before it at >= 200 s) and meets the spec if,
on the true output, it stays within 5 % of the step size of the command after at most 5 s per ft
(depth) or per 18 deg (heading), never less than 5 s, with overshoot <= 5 %. The learned-by time
is the start of the first step after which every later step meets it. The envelope exceedance is
how far the true output left the safety net's envelope around the reference model (1 ft, 18 deg).
Thrust std: the depth thrust after 200 s, commanded (held) and delivered.

{table}

![learned-by time per row]({figure})

{identification}What limits it: the share of vehicles meeting the spec on every depth step, by the vehicle's
drawn net buoyancy, vertical forward set-point error and depth noise (vehicles in the bin in
brackets; every row bins the same vehicles by their draws).

{bins}

And by the step's size: the band is 5 % of the step, so a 1 ft step must hold within 0.05 ft
(less than one A/D count, 0.0587 ft) and a 2 ft step within 0.1 ft.

{step_sizes}

## Against the study's targets

The targets (stated for pole placement on 1000 vehicles): >= 90 % of the depth steps and >= 95 %
of the heading steps after 200 s meet the spec, >= 70 % of the vehicles meet it on every depth
step (moonshot: 95 %), zero non-finite values, the depth envelope never exceeded by more than
0.5 ft.

{targets}

Regenerate: `seasquirt learning --runs N --workers 2` (resumes the campaigns in
`results/learning/`; the per-run tables are `results/learning/<spec>/runs.csv`).
"""
