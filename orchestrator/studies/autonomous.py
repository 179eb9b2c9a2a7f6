"""autonomous (Section 6.2.2, Figs. 6.5-6.10): depth and heading control in the water.

One run of the autonomous scenario without the tethered tests' vertical set-point error;
:func:`measure` takes the per-step metrics and the numbers of the claims from it,
:func:`draw` makes Figs. 6.5-6.10 and :data:`CLAIMS` holds the claims as data.
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import step_metrics
from .common import ClaimSpec, StudyReport, plt, run, segment, write_columns
from .in_water import autonomous_scenario, channel_figure, estimates_figure

__all__ = ["CLAIMS", "simulate", "measure", "draw", "autonomous"]

TITLE = "Autonomous depth and heading control (Figs. 6.5-6.10)"
SUMMARY = ("The autonomous scenario (six-dof, 2 ft/s, poor initial estimates, PP on both "
           "channels, 0.5 lbf starboard miscalibration), without the tethered tests' vertical "
           "set-point error.")
TURN_WINDOW = 15.0  # [s] after a heading change, for the net depth excursion
TAIL = 20.0  # [s] "towards the end of the run"
STEP_COLUMNS = ("channel", "start", "size", "overshoot", "steady_state_error", "settle",
                "depth_rise_after_turn")


def simulate(context):
    """The run (short mode: its first 60 s, which hold one heading change)."""
    return run(autonomous_scenario(context.sized(None, 60.0)), context, "run")


def _step_row(channel, step, rise):
    settle = step.settling_time if step.settling_time is not None else math.nan
    return (channel, step.start, step.size, step.overshoot_percent, step.steady_state_error,
            settle, rise)


def measure(result):
    """(heading steps, table of every command step, the claims' values)."""
    heading_steps = step_metrics(result.time, result["plant.heading"],
                                 result["mission.heading_command"],
                                 result["plant.thrust_differential_held"], angle=True)
    depth_steps = step_metrics(result.time, result["plant.depth"],
                               result["mission.depth_command"],
                               result["plant.thrust_vertical_held"])
    rises = []
    for s in heading_steps:
        depth = result["plant.depth"][segment(result.time, s.start, s.start + TURN_WINDOW)]
        rise = float(np.max(depth) - depth[0])
        fall = float(depth[0] - np.min(depth))
        rises.append(rise - fall)
    table = [_step_row("heading", s, rise) for s, rise in zip(heading_steps, rises)]
    table += [_step_row("depth", s, math.nan) for s in depth_steps]
    end = float(result.time[-1]) + 0.2
    tail = segment(result.time, end - TAIL, end)
    values = dict(
        first_overshoot=heading_steps[0].overshoot_percent,
        last_overshoot=heading_steps[-1].overshoot_percent,
        first_sse=abs(heading_steps[0].steady_state_error),
        last_sse=abs(heading_steps[-1].steady_state_error),
        hc=float(result["estimator_heading.c"][-1]),
        port=float(np.mean(result["controller_heading.thrust_port"][tail])),
        starboard=float(np.mean(result["controller_heading.thrust_starboard"][tail])),
        deeper=float(sum(r > 0 for r in rises)), turns=float(len(rises)),
        net_share=float(np.mean(result["estimator_depth.safety_net_active"] > 0.5)),
        thrust_ptp=float(np.ptp(result["plant.thrust_vertical_held"][tail])),
        thrust_mean=float(np.mean(result["plant.thrust_vertical_held"][tail])),
        c=float(result["estimator_depth.c"][-1]),
        heading_net_share=float(np.mean(result["estimator_heading.safety_net_active"] > 0.5)))
    values["mismatch"] = values["starboard"] - values["port"]
    first_turn = heading_steps[0].start if heading_steps else 0.0
    before = result.time < first_turn
    index = max(int(np.searchsorted(result.time, first_turn)) - 1, 0)
    values.update(first_turn=first_turn,
                  pre_exciting=float(np.mean(result["estimator_heading.exciting"][before] > 0.5)),
                  pre_robust=float(np.mean(result["controller_heading.robust_active"][before]
                                           > 0.5)),
                  hb2_first=float(result["estimator_heading.b2"][index]),
                  hc_first=float(result["estimator_heading.c"][index]))
    return heading_steps, table, values


def draw(context, result, heading_steps) -> None:
    """Figs. 6.5-6.10; dashed lines mark the heading changes."""
    turns = [s.start for s in heading_steps]
    channel_figure(context, "fig6-5", result, "heading",
                   "Fig. 6.5: autonomous pole-placement heading control", invert=False)
    figure, axis = plt.subplots(figsize=(7, 3.0))
    axis.plot(result.time, result["controller_heading.thrust_port"], linewidth=0.8, label="port")
    axis.plot(result.time, result["controller_heading.thrust_starboard"], linewidth=0.8,
              label="starboard")
    axis.set_xlabel("time [s]")
    axis.set_ylabel("thrust [lbf]")
    axis.legend(fontsize=8)
    axis.set_title("Fig. 6.6: port and starboard thrust commands", fontsize=9)
    context.save_figure(figure, "fig6-6")
    estimates_figure(context, "fig6-7", result, "estimator_heading",
                     "Figs. 6.7a, 6.7b: heading parameter estimates")
    channel_figure(context, "fig6-8", result, "depth",
                   "Fig. 6.8: depth control corresponding to Fig. 6.5 (dashes: heading changes)",
                   marks=turns)
    figure, axis = plt.subplots(figsize=(7, 3.0))
    axis.plot(result.time, result["plant.thrust_vertical_held"], linewidth=0.8)
    for when in turns:
        axis.axvline(when, color="0.6", linestyle="--", linewidth=0.6)
    axis.set_xlabel("time [s]")
    axis.set_ylabel("vertical thrust [lbf]")
    axis.set_title("Fig. 6.9: vertical thrust corresponding to Fig. 6.8 (dashes: heading "
                   "changes)", fontsize=9)
    context.save_figure(figure, "fig6-9")
    estimates_figure(context, "fig6-10", result, "estimator_depth",
                     "Figs. 6.10a, 6.10b: depth parameter estimates")


# -- the claims: wording, verdict and explanation from the measured values -----------------
def _improved(v):
    return v["last_overshoot"] < 0.5 * v["first_overshoot"]


CLAIMS = (
    ClaimSpec(
        "the response to step changes in the heading setpoint improves significantly over time "
        "with the overshoots and oscillations being almost eliminated at the end of the run",
        "Section 6.2.2, Fig. 6.5",
        "heading overshoot: first step {first_overshoot:.1f} %, last step {last_overshoot:.1f} "
        "%; before the first turn at {first_turn:.0f} s: robust law {pre_robust:.2f} and "
        "excitation {pre_exciting:.2f} of the time, hb2 {hb2_first:.2f}, hc {hc_first:.2f} lbf",
        lambda v: "yes" if _improved(v) and v["last_overshoot"] < 5 else "partly",
        lambda v: "" if _improved(v) else
        "The end state holds (no overshoot at the end), but there is nothing left to improve: "
        "the 0.5 lbf miscalibration keeps the heading off the desired trajectory while the "
        "command is constant, Table 5.1 adds excitation, and the estimates converge before the "
        "first commanded turn, whereas the thesis's first turns came while its estimates were "
        "still poor."),
    ClaimSpec(
        "the steady-state error apparent in the first few step changes is eliminated ... the "
        "hc parameter was adjusted correctly by the extended Kalman Filter",
        "Section 6.2.2, Figs. 6.5, 6.7",
        "|steady-state heading error| first step {first_sse:.2f} deg, last {last_sse:.2f} deg; "
        "final hc {hc:.2f} lbf",
        lambda v: "yes" if v["last_sse"] < v["first_sse"] or v["last_sse"] < 0.5 else "partly",
        "The plant's starboard thruster has a 0.5 lbf forward set-point error; hc absorbs it "
        "(sign by the T_p - T_s convention)."),
    ClaimSpec(
        "the starboard thrust settles to about 1.75 pounds while the port thrust settles to "
        "about 1.25 pounds for constant heading commands", "Section 6.2.2, Fig. 6.6",
        "last 20 s: port {port:.2f} lbf, starboard {starboard:.2f} lbf (difference "
        "{mismatch:.2f} lbf)",
        lambda v: "yes" if abs(v["mismatch"] - 0.5) < 0.15 else "partly",
        "Port and starboard commanded thrusts; 1.68 lbf each is 2 ft/s. The difference "
        "compensates the 0.5 lbf miscalibration."),
    ClaimSpec(
        "The fact that the depth always increased during turns indicates that the vehicle "
        "pitched downward", "Section 6.2.2, Fig. 6.8",
        "depth went deeper after {deeper:.0f} of {turns:.0f} heading changes (net depth "
        "excursion in the 15 s after each turn)",
        lambda v: "yes" if v["deeper"] == v["turns"] else (
            "partly" if v["deeper"] > v["turns"] / 2 else "no"),
        lambda v: "" if v["deeper"] == v["turns"] else
        "fmus/plant/readme.md: in the six-dof model a turn pushes the depth down below about "
        "1.9 ft/s (speed loss, roll, outward slip), and above it the lost speed reduces the "
        "Munk dive so the depth goes up; at this run's 2 ft/s both occur. The thesis's "
        "'pitched downward' is not the model's mechanism."),
    ClaimSpec(
        "the safety net feature discussed in Chapter 5 is never used as the vehicle path shown "
        "in Figure 6.8 never leaves the desired trajectory envelope", "Section 6.2.2, Fig. 6.8",
        "depth safety net active {net_share:.3f} of the time (heading {heading_net_share:.3f})",
        lambda v: "yes" if v["net_share"] == 0 else "no"),
    ClaimSpec(
        "During constant depth control the thrust commands settle to within about .3 pounds "
        "towards the end of the run", "Section 6.2.2, Fig. 6.9",
        "vertical thrust over the last 20 s: peak-to-peak {thrust_ptp:.2f} lbf about a mean of "
        "{thrust_mean:.2f} lbf",
        lambda v: "yes" if v["thrust_ptp"] <= 0.6 else "partly",
        "Read as a band of +-0.3 lbf (peak-to-peak 0.6)."),
    ClaimSpec(
        "As expected the buoyancy term, c, settles to a value close to zero",
        "Section 6.2.2, Fig. 6.10", "final c {c:.2f} lbf",
        lambda v: "yes" if abs(v["c"]) < 0.5 else "no",
        "Net buoyancy 0.25 lbf and no vertical set-point error in this run; the dead zone of "
        "the thruster model (0.5 lbf) also enters c."),
)


def autonomous(context) -> StudyReport:
    result = simulate(context)
    heading_steps, table, values = measure(result)
    write_columns(context.csv_path("steps"),
                  {column: [row[i] for row in table] for i, column in enumerate(STEP_COLUMNS)})
    draw(context, result, heading_steps)
    return StudyReport("autonomous", TITLE, SUMMARY,
                       [claim.evaluate(values) for claim in CLAIMS], context.figures,
                       context.data)
