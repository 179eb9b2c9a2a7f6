"""The yaw-rate gyro in the heading estimator: three nominal missions with a drifting gyro,
the heading from the thesis's EKF or gyro-aided, and the Monte Carlo rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...metrics import wrap_deg_array
from .claims import (format_number, format_percent, share_error, share_verdict, steps_cell,
                     table_lines, verdict)
from .flights import compliance, fly
from .settings import GYRO_OFF, NOMINAL_SEEDS, gyro_on, gyro_plant

__all__ = ["gyro_summary", "gyro_tables", "gyro_claims"]

_MEDIANS = ("rms", "max", "rate_rms", "window_max", "window_tracking")
_TOTALS = ("heading_steps", "heading_met", "depth_steps", "depth_met")


def _seed_row(result, window) -> dict:
    t, heading = result.time, result["plant.heading"]
    error = np.abs(wrap_deg_array(result["estimator_heading.state_estimate"] - heading))
    rate_error = result["estimator_heading.rate_estimate"] - result["plant.yaw_rate"]
    settled = t > 5.0
    row = dict(rms=float(np.sqrt(np.mean(error[settled] ** 2))),
               max=float(error[settled].max()),
               rate_rms=float(np.sqrt(np.mean(rate_error[settled] ** 2))),
               window_max=math.nan, window_tracking=math.nan)
    if window is not None:
        inside = (t >= window[0]) & (t < window[1])
        if inside.any():
            row["window_max"] = float(error[inside].max())
            row["window_tracking"] = float(np.abs(wrap_deg_array(
                heading - result["mission.heading_command"]))[inside].max())
    heading_spec, depth_spec = compliance(result, "heading"), compliance(result, "depth")
    row.update(heading_steps=heading_spec.steps, heading_met=heading_spec.steps_met,
               depth_steps=depth_spec.steps, depth_met=depth_spec.steps_met)
    return row


def gyro_summary(scenario: str, window, aided: bool, seeds=NOMINAL_SEEDS,
                 stop_time: float | None = None, fmu_dir: Path | None = None) -> dict:
    """One mission of :data:`GYRO_MISSIONS` with a drifting gyro, the heading aided or not.

    Medians over the seeds: the heading estimate's error against the true
    heading (rms and max after 5 s) [deg], the yaw-rate estimate's rms error
    [deg/s], and in the fault ``window`` the largest estimate error and
    |true heading - command| [deg]; totals of the late heading and depth steps
    meeting the spec.
    """
    overrides = gyro_plant() + (gyro_on() if aided else GYRO_OFF)
    rows = [_seed_row(fly(scenario, overrides, seed, stop_time, fmu_dir), window)
            for seed in seeds]
    summary = {key: float(np.median([r[key] for r in rows])) for key in _MEDIANS}
    summary.update({key: int(sum(r[key] for r in rows)) for key in _TOTALS})
    summary.update(scenario=scenario, aided=aided)
    return summary


def gyro_tables(gyro: list, gyro_campaigns: list) -> str:
    """The nominal missions' table, then the Monte Carlo rows'."""
    def cells(summary):
        window = (f"{format_number(summary['window_max'])} / "
                  f"{format_number(summary['window_tracking'])}"
                  if math.isfinite(summary["window_max"]) else "-")
        return [f"`{summary['scenario']}`", "gyro-aided" if summary["aided"] else "EKF (compass)",
                f"{format_number(summary['rms'])} / {format_number(summary['max'])}",
                format_number(summary["rate_rms"]), window,
                f"{summary['heading_met']}/{summary['heading_steps']}",
                f"{summary['depth_met']}/{summary['depth_steps']}"]
    lines = table_lines(["mission", "heading from", "estimate error rms / max [deg]",
                         "yaw-rate error rms [deg/s]", "fault window: estimate error max / "
                         "\\|heading - command\\| max [deg]", "late heading steps in spec",
                         "late depth steps in spec"], [cells(summary) for summary in gyro])
    lines += ["", *table_lines(
        ["Monte Carlo, drifting gyro", "late heading steps in spec",
         "vehicles: every heading step", "heading envelope exceeded by > 0.5 deg",
         "late depth steps in spec", "vehicles: every depth step"],
        [[row["label"], steps_cell(row["heading"]),
          f"{format_percent(row['heading']['vehicle_share'])} of {row['runs']}",
          format_percent(row["heading"]["envelope_over_share"]), steps_cell(row["depth"]),
          format_percent(row["depth"]["vehicle_share"])] for row in gyro_campaigns])]
    return "\n".join(lines)


def _monte_carlo_claims(gyro_campaigns: list) -> list:
    before, after = gyro_campaigns[0]["heading"], gyro_campaigns[1]["heading"]
    over_before, over_after = before["envelope_over_share"], after["envelope_over_share"]
    depth_before, depth_after = gyro_campaigns[0]["depth"], gyro_campaigns[1]["depth"]
    return [("No fewer late heading steps meet the spec (Monte Carlo, drifting gyro)",
             f"{format_percent(before['step_share'])} -> {format_percent(after['step_share'])}"
             f"{share_error(after['step_share'], after['steps'])}",
             share_verdict(before["step_share"], after["step_share"])),
            ("No more vehicles leave the heading envelope (safety-net limit + 0.5 deg, "
             "any time in the mission, Monte Carlo)",
             f"{format_percent(over_before)} -> {format_percent(over_after)}"
             f"{share_error(over_after, gyro_campaigns[1]['runs'])}",
             share_verdict(over_before, over_after, lower_is_better=True)),
            ("The depth loop is unaffected (late depth steps in spec, Monte Carlo)",
             f"{format_percent(depth_before['step_share'])} -> "
             f"{format_percent(depth_after['step_share'])}"
             f"{share_error(depth_after['step_share'], depth_after['steps'])}",
             share_verdict(depth_before["step_share"], depth_after["step_share"]))]


def gyro_claims(gyro: list, gyro_campaigns: list) -> list:
    """(claim, measured, verdict) rows: aided against the EKF, mission by mission."""
    by = {(s["scenario"], s["aided"]): s for s in gyro}
    rows = []
    calm_off, calm_on = by.get(("autonomous", False)), by.get(("autonomous", True))
    if calm_off and calm_on:
        rows.append(("The heading estimate is closer to the true heading (autonomous, drifting "
                     "gyro)", f"rms {format_number(calm_off['rms'])} -> "
                     f"{format_number(calm_on['rms'])} deg; yaw rate "
                     f"{format_number(calm_off['rate_rms'])} -> "
                     f"{format_number(calm_on['rate_rms'])} deg/s",
                     verdict(calm_on["rms"] < 0.8 * calm_off["rms"],
                             calm_on["rms"] > 1.2 * calm_off["rms"])))
    for scenario, what in (("fault-compass-noise", "a 5 deg compass noise burst"),
                           ("fault-compass-dropout", "a compass held through a 90 deg turn")):
        off, on = by.get((scenario, False)), by.get((scenario, True))
        if off and on and math.isfinite(off["window_max"]):
            rows.append((f"Under {what} the estimate and the vehicle stay on course",
                         f"estimate error max {format_number(off['window_max'])} -> "
                         f"{format_number(on['window_max'])} deg; \\|heading - command\\| max "
                         f"{format_number(off['window_tracking'])} -> "
                         f"{format_number(on['window_tracking'])} deg",
                         verdict(on["window_max"] < 0.5 * off["window_max"],
                                 on["window_max"] > 1.5 * off["window_max"])))
    if len(gyro_campaigns) == 2:
        rows += _monte_carlo_claims(gyro_campaigns)
    return rows
