"""safety-net-limits (Section 6.2.2, Fig. 6.13, Table 6.1): heading safety-net limits.

Heading pole placement from reset estimates, one run per Table 6.1 segment with that
segment's heading safety-net limit (and one with the normal 18 deg), plus the robust law
alone for its steady-state error under the thruster miscalibration.
"""

from __future__ import annotations

import numpy as np

from .common import ClaimSpec, StudyReport, plt, run, schedule_text, segment, variant, \
    write_columns
from .in_water import autonomous_scenario

__all__ = ["TABLE_6_1", "CLAIMS", "safety_net_segment_metrics", "simulate", "measure", "draw",
           "safety_net_limits"]

# Table 6.1: (start [s], end [s], heading safety-net limit [deg])
TABLE_6_1 = ((0.0, 60.0, 0.05), (60.0, 120.0, 0.2), (120.0, 180.0, 3.0),
             (180.0, 240.0, 6.0), (240.0, 340.0, 10.0))
NORMAL = (340.0, 440.0, 18.0)  # "The normal value used for the safety net limits"
STEADY = (25.0, 35.0)  # [s] the robust law's steady state after the 10 s heading step
TITLE = "Safety-net limits (Fig. 6.13, Table 6.1)"
SUMMARY = ("Heading PP from reset estimates with each heading safety-net limit of Table 6.1 "
           "(and the normal 18 deg), one run per segment, 2 ft/s, 0.5 lbf starboard "
           "miscalibration; plus the robust law alone.")
TABLE_COLUMNS = ("start [s]", "end [s]", "limit [deg]", "robust_share", "mean_abs_error [deg]")


def _heading_segment_scenario(limit, duration, name, robust_only=False):
    # heading steps inside each segment; depth held by the fixed-gain robust law so the
    # heading channel is studied alone
    rows = [(0, 5, 0, 1.68), (10, 5, 30, 1.68), (35, 5, -30, 1.68)]
    if duration > 60:
        rows += [(60, 5, 30, 1.68), (85, 5, 0, 1.68)]
    fmus = {"controller_depth": "RobustController"}
    if robust_only:
        fmus["controller_heading"] = "RobustController"
    return variant(autonomous_scenario(), name, stop_time=duration,
                   parameters={"mission": {"schedule": schedule_text(rows)},
                               "plant": {"initial_speed": 2.0},
                               "estimator_heading": {"safety_net_limit": float(limit)}},
                   fmus=fmus)


def safety_net_segment_metrics(result):
    """Share of samples on the robust law and mean |heading error| of one segment."""
    robust = result["controller_heading.robust_active"] > 0.5
    error = np.mod(result["plant.heading"] - result["mission.heading_command"] + 180, 360) - 180
    return dict(robust_share=float(np.mean(robust)),
                mean_abs_error=float(np.mean(np.abs(error))))


def simulate(context):
    """({limit: (start, Result)} of the segments, the robust-only Result); short: 20 s each."""
    segments = {}
    for start, end, limit in TABLE_6_1 + (NORMAL,):
        key = f"limit-{limit:g}"
        duration = context.sized(end - start, 20.0)
        segments[limit] = (start, run(_heading_segment_scenario(limit, duration, key), context,
                                      key))
    robust = run(_heading_segment_scenario(18.0, context.sized(60.0, 40.0), "robust-only",
                                           robust_only=True), context, "robust-only")
    return segments, robust


def measure(segments, robust):
    """(the Table 6.1 rows {column: list}, the claims' values)."""
    ends = {limit: end for _, end, limit in TABLE_6_1 + (NORMAL,)}
    rows = {column: [] for column in TABLE_COLUMNS}
    for limit, (start, result) in segments.items():
        m = safety_net_segment_metrics(result)
        for column, value in zip(TABLE_COLUMNS, (start, ends[limit], limit, m["robust_share"],
                                                 m["mean_abs_error"])):
            rows[column].append(value)
    steady = segment(robust.time, *STEADY)
    values = {f"share_{str(k).replace('.', '_')}": v
              for k, v in zip(rows["limit [deg]"], rows["robust_share"])}
    values.update({f"error_{str(k).replace('.', '_')}": v
                   for k, v in zip(rows["limit [deg]"], rows["mean_abs_error [deg]"])})
    values["robust_error"] = float(np.mean(robust["plant.heading"][steady]
                                           - robust["mission.heading_command"][steady]))
    values["small_min"] = min(values[k] for k in ("share_0_05", "share_0_2", "share_3_0"))
    return rows, values


def draw(context, segments) -> None:
    """Fig. 6.13: the Table 6.1 segments placed at their times."""
    figure, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for limit, (start, result) in segments.items():
        if limit == NORMAL[2]:
            continue
        t = result.time + start
        axes[0].step(t, result["mission.heading_command"], "k", where="post", linewidth=0.7)
        axes[0].plot(t, result["plant.heading"], "C0", linewidth=0.9)
        axes[1].plot(t, result["controller_heading.robust_active"], "C3", linewidth=0.8)
        for axis in axes:
            axis.axvline(start, color="0.5", linestyle="--", linewidth=0.7)
        axes[0].annotate(f"{limit:g} deg", (start + 2, 40), fontsize=7)
    axes[0].set_ylabel("heading [deg]")
    axes[1].set_ylabel("robust active")
    axes[1].set_xlabel("time [s] (segments run separately, placed at Table 6.1's times)")
    axes[0].set_title("Fig. 6.13: heading control with the safety-net limits of Table 6.1",
                      fontsize=9)
    context.save_figure(figure, "fig6-13")


# -- the claims: wording, verdict and explanation from the measured values -----------------
def _robust_error_as_thesis(v):
    return 4.0 <= abs(v["robust_error"]) <= 11.0


CLAIMS = (
    ClaimSpec(
        "Since the safety net limits were set to values less than or equal to 3 degrees for "
        "the first 180 seconds of the run ... the response for this time period is almost "
        "completely determined by the robust controller", "Section 6.2.2, Fig. 6.13, Table 6.1",
        "share of samples on the robust law: 0.05 deg {share_0_05:.2f}, 0.2 deg "
        "{share_0_2:.2f}, 3 deg {share_3_0:.2f}, 6 deg {share_6_0:.2f}, 10 deg "
        "{share_10_0:.2f}, 18 deg {share_18_0:.2f}",
        lambda v: "yes" if v["small_min"] >= 0.8 else ("partly" if v["small_min"] >= 0.5
                                                       else "no"),
        "Each Table 6.1 segment is run separately from reset heading estimates (0, .5, 0, 0, "
        "0) at 2 ft/s, which is what the thesis's resets every 60 s amount to; the depth "
        "channel is held by the fixed-gain law."),
    ClaimSpec.test(
        "The miscalibration of the thrusters caused the robust controller to have a "
        "steady-state error of about 5 to 10 degrees", "Section 6.2.2",
        "robust law alone, 0.5 lbf starboard set-point error: steady-state heading error "
        "{robust_error:.2f} deg",
        _robust_error_as_thesis, "no",
        "The robust law has no bias term, so its steady error is the thrust mismatch / kp = "
        "0.5 lbf / 0.0305 lbf/deg = 16.4 deg, as measured. The thesis's 5 to 10 deg implies a "
        "stiffer robust heading law (kp ~ .05 to .1 lbf/deg) than the one designed here at "
        "poles .85, .9 on HEADING_NOMINAL, or a smaller effective mismatch; its gains are not "
        "published."),
    ClaimSpec(
        "the heading response greatly improves for the last two step command changes when the "
        "parameter estimates had converged sufficiently to allow adaptive control",
        "Section 6.2.2, Fig. 6.13",
        "mean |heading error|: 0.05 deg {error_0_05:.1f}, 3 deg {error_3_0:.1f}, 10 deg "
        "{error_10_0:.1f}, 18 deg {error_18_0:.1f} deg",
        lambda v: "yes" if v["error_10_0"] < v["error_0_05"] else "no"),
    ClaimSpec(
        "the limit should be chosen larger than 10 degrees. The normal value used for the "
        "safety net limits ... was 18 degrees", "Section 6.2.2",
        "robust share at 18 deg {share_18_0:.2f}, mean |error| {error_18_0:.1f} deg",
        lambda v: "yes" if v["share_18_0"] < 0.3 else "partly"),
)


def safety_net_limits(context) -> StudyReport:
    segments, robust = simulate(context)
    rows, values = measure(segments, robust)
    write_columns(context.csv_path("table-6-1"), rows)
    draw(context, segments)
    return StudyReport("safety-net-limits", TITLE, SUMMARY,
                       [claim.evaluate(values) for claim in CLAIMS], context.figures,
                       context.data)
