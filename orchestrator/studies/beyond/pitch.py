"""Pitch in the depth model: the thesis's loop, the FMUs' defaults (no pitch term) and
the pitch term, on the nominal vehicle and the learning study's Monte Carlo vehicles."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...metrics import LATE_START
from .claims import (format_number, format_percent, share_error, share_verdict, steps_cell,
                     verdict)
from .flights import (compliance, fly, late_std, late_step_metrics, mean, mean_excursion,
                      turn_excursions)
from .settings import NOMINAL_SEEDS, Loop

__all__ = ["nominal_summary", "late_trace", "pitch_table", "pitch_claims", "turn_note"]


def late_trace(result) -> dict:
    """Time [s], true depth - command [ft] and pitch [deg] from LATE_START on, as lists."""
    late = result.time >= LATE_START
    error = result["plant.depth"] - result["mission.depth_command"]
    return dict(time=result.time[late].tolist(), depth_error=error[late].tolist(),
                pitch=result["plant.pitch"][late].tolist())


def nominal_summary(loop: Loop, seeds=NOMINAL_SEEDS, stop_time: float | None = None,
                    fmu_dir: Path | None = None) -> dict:
    """The nominal vehicle flown by ``loop``: late depth steps, turn excursions, thrust std.

    ``trace`` is the first seed's :func:`late_trace`, for the figure.
    """
    steps = in_spec = 0
    excursions, held, delivered, iae, tracking, settling = [], [], [], [], [], []
    trace = None
    for seed in seeds:
        result = fly(loop.scenario, loop.overrides, seed, stop_time, fmu_dir)
        depth = compliance(result, "depth")
        steps, in_spec = steps + depth.steps, in_spec + depth.steps_met
        for step_iae, step_tracking, step_settling in late_step_metrics(result, depth):
            iae.append(step_iae)
            tracking.append(step_tracking)
            settling.append(step_settling)
        excursions += turn_excursions(result)
        held.append(late_std(result, "plant.thrust_vertical_held"))
        delivered.append(late_std(result, "plant.thrust_vertical_actual"))
        trace = late_trace(result) if trace is None else trace
    return dict(label=loop.label, steps=steps, in_spec=in_spec, excursions=excursions,
                iae=mean(iae), tracking=mean(tracking), settling=mean(settling),
                held=float(np.median(held)) if held else math.nan,
                delivered=float(np.median(delivered)) if delivered else math.nan,
                trace=trace)


def pitch_claims(nominal: list, campaigns: list) -> list:
    """(claim, measured, verdict) rows comparing the pitch term with the loop without it."""
    thesis, before, after = nominal
    mc_before, mc_after = campaigns[1]["depth"], campaigns[2]["depth"]
    mean_before, mean_after = mean_excursion(before), mean_excursion(after)
    thrust_before = campaigns[1]["thrust_actual_std_median"]
    thrust_after = campaigns[2]["thrust_actual_std_median"]
    return [("Turns move the depth less (Chapter 7.2: 'the depth transients caused by heading "
             "changes could also be reduced' by the pitch measurement), nominal vehicle",
             f"mean turn excursion {format_number(mean_before)} -> "
             f"{format_number(mean_after)} ft "
             f"(thesis's loop {format_number(mean_excursion(thesis))})",
             verdict(mean_after < 0.8 * mean_before, mean_after > 1.2 * mean_before)),
            ("The nominal late depth steps are no slower (IAE of the true depth against the "
             "command, per ft of step)",
             f"{format_number(before['iae'])} -> {format_number(after['iae'])} ft s (tracking "
             f"the reference model {format_number(before['tracking'])} -> "
             f"{format_number(after['tracking'])}; settling {format_number(before['settling'])}"
             f" -> {format_number(after['settling'])} s)",
             verdict(after["iae"] < 0.95 * before["iae"], after["iae"] > 1.05 * before["iae"])),
            ("More late depth steps meet 5 s / 5 % (Monte Carlo)",
             f"{format_percent(mc_before['step_share'])} -> "
             f"{format_percent(mc_after['step_share'])}"
             f"{share_error(mc_after['step_share'], mc_after['steps'])}",
             share_verdict(mc_before["step_share"], mc_after["step_share"])),
            ("More vehicles meet it on every depth step (Monte Carlo)",
             f"{format_percent(mc_before['vehicle_share'])} -> "
             f"{format_percent(mc_after['vehicle_share'])}"
             f"{share_error(mc_after['vehicle_share'], campaigns[2]['runs'])}",
             share_verdict(mc_before["vehicle_share"], mc_after["vehicle_share"])),
            ("The vertical thrust is no busier (delivered std after 200 s, Monte Carlo median)",
             f"{format_number(thrust_before)} -> {format_number(thrust_after)} lbf",
             verdict(thrust_after <= thrust_before, thrust_after > 1.1 * thrust_before))]


def turn_note(nominal: list) -> str:
    """What the turns add to the hold's own wander, per loop, in a sentence."""
    added = [mean_excursion(s) - mean_excursion(s, part=1) for s in nominal]
    if not all(math.isfinite(a) for a in added):
        return ""
    parts = ", ".join(f"{s['label']} {format_number(a)} ft" for s, a in zip(nominal, added))
    text = ("What a turn adds to the hold's own wander on the nominal vehicle (the mean turn "
            f"excursion less the mean before the turn): {parts}. ")
    if added[2] < 0.8 * added[1]:
        text += "The pitch term reduces it. "
    else:
        text += ("The pitch term does not reduce it: its gain is in the depth steps themselves, "
                 "whose thrust pitches the vehicle by 0.6-0.9 deg per lbf, which the term now "
                 "measures. ")
    text += ("What the turns leave is for the turn-induced depth transients below (a "
             "feedforward from the heading loop).")
    if nominal[2]["iae"] > 1.05 * nominal[1]["iae"]:
        text += ("\n\nThe nominal steps are slower with the term (IAE and settling above). Told "
                 "the pitch, the filter identifies the heave alone, whose b2 (depth rate per lbf) "
                 "is larger (seed 1: 0.062 against 0.029-0.05), so pole placement designs "
                 "smaller gains, while the nose-up pitch a downward thrust causes still works "
                 "against the heave: the laws do not yet include the pitch path, the second "
                 "half of this improvement.")
    return text


def pitch_table(nominal: list, campaigns: list) -> str:
    """One row per loop: the nominal vehicle's measures, then its Monte Carlo row's."""
    lines = ["| loop | nominal late depth steps in spec | IAE / tracking IAE per ft, mean "
             "settling [s] | turn excursion mean / max [ft] "
             "(turns) | before the turn, mean [ft] | thrust std held / delivered [lbf] | "
             "Monte Carlo depth steps in spec | vehicles: every depth step | Monte Carlo "
             "thrust std held / delivered [lbf] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for summary, row in zip(nominal, campaigns):
        excursions = [turn[0] for turn in summary["excursions"]]
        excursion = (f"{format_number(mean_excursion(summary))} / "
                     f"{format_number(max(excursions))} ({len(excursions)}) | "
                     f"{format_number(mean_excursion(summary, part=1))}"
                     if excursions else "- (0) | -")
        depth = row["depth"]
        lines.append(f"| {summary['label']} | {summary['in_spec']}/{summary['steps']} | "
                     f"{format_number(summary['iae'])} / {format_number(summary['tracking'])}, "
                     f"{format_number(summary['settling'])} | "
                     f"{excursion} | {format_number(summary['held'])} / "
                     f"{format_number(summary['delivered'])} | {steps_cell(depth)} | "
                     f"{format_percent(depth['vehicle_share'])} of {row['runs']} | "
                     f"{format_number(row['thrust_held_std_median'])} / "
                     f"{format_number(row['thrust_actual_std_median'])} |")
    return "\n".join(lines)
