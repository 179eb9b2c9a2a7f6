"""Thruster dynamics in the model: a lag the plant has and the loop ignores, is told or
fits on line, on the nominal vehicle (a sweep of lags) and the Monte Carlo vehicles."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .claims import (format_number, format_percent, share_error, share_verdict, steps_cell,
                     table_lines, verdict)
from .flights import compliance, fly, late_std, late_step_metrics, mean
from .settings import (LAG_MODES, LAG_ROWS, LAG_SCENARIOS, LAG_TIME_CONSTANTS, NOMINAL_SEEDS,
                       lag_campaign_time_constant, lag_guess)

__all__ = ["lag_overrides", "lag_summary", "lag_cases", "lag_tables", "find_lag", "lag_claims",
           "lag_note"]

_CHANNELS = ("depth", "heading")


def lag_overrides(time_constant: float, mode: str) -> tuple:
    """Overrides giving every thruster the lag ``time_constant`` [s], which the loop
    ``mode``: "ignored" (the thesis's model), "known" (told tau) or "identified"
    (fits it on line from :func:`lag_guess`)."""
    if mode not in LAG_MODES:
        raise ValueError(f"lag mode {mode!r} is not one of {LAG_MODES}")
    overrides = (f"plant.thrust_time_constant={time_constant:g}",)
    if mode == "ignored":
        return overrides
    start = time_constant if mode == "known" else lag_guess()
    overrides += tuple(f"estimator_{channel}.thrust_time_constant_initial={start:g}"
                       for channel in _CHANNELS)
    if mode == "identified":
        overrides += tuple(f"estimator_{channel}.identify_thrust_lag=true"
                           for channel in _CHANNELS)
    return overrides


def lag_summary(loop: str, scenario: str, time_constant: float, mode: str,
                seeds=NOMINAL_SEEDS, stop_time: float | None = None,
                fmu_dir: Path | None = None) -> dict:
    """The nominal vehicle with a thruster lag (:func:`lag_overrides`), over the seeds.

    Totals of the late depth and heading steps in spec; mean IAE per ft and
    settling of the late depth steps; medians of the delivered vertical
    thrust's std after 200 s and of the lag each estimator holds at the end [s].
    """
    steps = {"depth": [0, 0], "heading": [0, 0]}
    iae, settling, delivered, fitted = [], [], [], {"depth": [], "heading": []}
    for seed in seeds:
        result = fly(scenario, lag_overrides(time_constant, mode), seed, stop_time, fmu_dir)
        for channel in _CHANNELS:
            in_spec = compliance(result, channel)
            steps[channel][0] += in_spec.steps_met
            steps[channel][1] += in_spec.steps
            if channel == "depth":
                for step_iae, _, step_settling in late_step_metrics(result, in_spec):
                    iae.append(step_iae)
                    settling.append(step_settling)
            name = f"estimator_{channel}.thrust_time_constant"
            fitted[channel].append(float(result[name][-1]) if name in result else math.nan)
        delivered.append(late_std(result, "plant.thrust_vertical_actual"))
    return dict(loop=loop, time_constant=time_constant, mode=mode,
                depth_met=steps["depth"][0], depth_steps=steps["depth"][1],
                heading_met=steps["heading"][0], heading_steps=steps["heading"][1],
                iae=mean(iae), settling=mean(settling),
                delivered=float(np.median(delivered)) if delivered else math.nan,
                fitted_depth=float(np.median(fitted["depth"])),
                fitted_heading=float(np.median(fitted["heading"])))


def lag_cases() -> tuple:
    """(loop label, scenario, plant lag [s], mode) of the nominal rows."""
    thesis, improved = LAG_SCENARIOS
    campaign_lag = lag_campaign_time_constant()
    cases = [(*thesis, 0.0, "ignored")]
    cases += [(*thesis, campaign_lag, mode) for mode in ("ignored", "known")]
    cases += [(*improved, 0.0, "ignored")]
    cases += [(*improved, tau, mode) for tau in LAG_TIME_CONSTANTS for mode in LAG_MODES]
    cases += [(*improved, 0.0, "identified")]
    return tuple(cases)


def _lag_cell(summary: dict) -> str:
    if summary["mode"] == "ignored":
        return "ignored" if summary["time_constant"] > 0.0 else "-"
    if summary["mode"] == "known":
        return f"known ({summary['time_constant']:g} s)"
    return f"identified from {lag_guess():g} s"


def lag_tables(lags: list, lag_campaigns: list) -> str:
    """The nominal rows' table, then the Monte Carlo rows'."""
    def cells(summary):
        fitted = (f"{format_number(summary['fitted_depth'])} / "
                  f"{format_number(summary['fitted_heading'])}"
                  if summary["mode"] == "identified" else "-")
        return [summary["loop"], f"{summary['time_constant']:g}", _lag_cell(summary),
                f"{summary['depth_met']}/{summary['depth_steps']}",
                f"{summary['heading_met']}/{summary['heading_steps']}",
                f"{format_number(summary['iae'])}, {format_number(summary['settling'])}",
                fitted, format_number(summary["delivered"])]
    lines = table_lines(["loop", "plant's lag [s]", "the loop's lag", "late depth steps in spec",
                         "late heading steps in spec", "IAE per ft, mean settling [s]",
                         "lag held at the end, depth / heading [s]",
                         "delivered thrust std [lbf]"], [cells(summary) for summary in lags])
    lines += ["", *table_lines(
        ["Monte Carlo", "late depth steps in spec", "vehicles: every depth step",
         "late heading steps in spec", "vehicles: every heading step",
         "thrust std held / delivered [lbf]"],
        [[row["label"], steps_cell(row["depth"]),
          f"{format_percent(row['depth']['vehicle_share'])} of {row['runs']}",
          steps_cell(row["heading"]), format_percent(row["heading"]["vehicle_share"]),
          f"{format_number(row['thrust_held_std_median'])} / "
          f"{format_number(row['thrust_actual_std_median'])}"] for row in lag_campaigns])]
    return "\n".join(lines)


def find_lag(lags: list, loop: str, time_constant: float, mode: str):
    """The summary of ``loop`` with the plant's lag ``time_constant`` flown so, or None."""
    return next((s for s in lags if (s["loop"], s["time_constant"], s["mode"])
                 == (loop, time_constant, mode)), None)


def _steps(summary: dict) -> str:
    return f"{summary['depth_met']}/{summary['depth_steps']}"


def _nominal_claims(free, ignored, known, fitted, tau: float) -> list:
    close = all(abs(fitted[f"fitted_{c}"] - tau) <= 0.2 * tau for c in _CHANNELS)
    return [(f"A {tau:g} s lag the loop ignores costs late depth steps (nominal)",
             f"{_steps(free)} without a lag -> {_steps(ignored)}",
             verdict(ignored["depth_met"] < free["depth_met"],
                     ignored["depth_met"] > free["depth_met"])),
            ("Told the lag (a bench test's tau), the loop gains it back (nominal)",
             f"{_steps(ignored)} -> {_steps(known)}",
             verdict(known["depth_met"] > ignored["depth_met"],
                     known["depth_met"] < ignored["depth_met"])),
            ("Fitted on line from a one-sample guess, the loop gains with less a "
             "priori knowledge (Section 7.2), nominal",
             f"{_steps(ignored)} -> {_steps(fitted)}",
             verdict(fitted["depth_met"] > ignored["depth_met"],
                     fitted["depth_met"] < ignored["depth_met"])),
            ("The fit finds the plant's lag (nominal, median of the seeds)",
             f"depth {format_number(fitted['fitted_depth'])} s, heading "
             f"{format_number(fitted['fitted_heading'])} s; truth {tau:g} s",
             "yes" if close else "no")]


def _monte_carlo_claims(lag_campaigns: list) -> list:
    shares = [row["depth"]["step_share"] for row in lag_campaigns]
    vehicles = [row["depth"]["vehicle_share"] for row in lag_campaigns]
    runs = lag_campaigns[2]["runs"]
    return [("Told the lag, more late depth steps meet 5 s / 5 % (Monte Carlo)",
             f"{format_percent(shares[1])} -> {format_percent(shares[2])}"
             f"{share_error(shares[2], 4 * runs)} (no lag {format_percent(shares[0])})",
             share_verdict(shares[1], shares[2])),
            ("Told the lag, more vehicles meet it on every depth step (Monte Carlo)",
             f"{format_percent(vehicles[1])} -> {format_percent(vehicles[2])}"
             f"{share_error(vehicles[2], runs)} (no lag {format_percent(vehicles[0])})",
             share_verdict(vehicles[1], vehicles[2])),
            ("Fitted on line, more late depth steps meet 5 s / 5 % (Monte Carlo)",
             f"{format_percent(shares[1])} -> {format_percent(shares[3])}"
             f"{share_error(shares[3], 4 * runs)}",
             share_verdict(shares[1], shares[3]))]


def lag_claims(lags: list, lag_campaigns: list) -> list:
    """(claim, measured, verdict) rows at the Monte Carlo rows' lag."""
    improved = LAG_SCENARIOS[1][0]
    tau = lag_campaign_time_constant()
    cases = [find_lag(lags, improved, t, m) for t, m in
             ((0.0, "ignored"), (tau, "ignored"), (tau, "known"), (tau, "identified"))]
    claims = _nominal_claims(*cases, tau) if None not in cases else []
    if len(lag_campaigns) == len(LAG_ROWS):
        claims += _monte_carlo_claims(lag_campaigns)
    return claims


def lag_note(lags: list) -> str:
    """Fitted against ignored at each lag, and what the fit holds without one, from the rows."""
    improved = LAG_SCENARIOS[1][0]
    pairs = [(tau, find_lag(lags, improved, tau, "ignored"),
              find_lag(lags, improved, tau, "identified")) for tau in LAG_TIME_CONSTANTS]
    compared = ", ".join(f"{tau:g} s: {ignored['depth_met']} -> {fitted['depth_met']}"
                         for tau, ignored, fitted in pairs if ignored and fitted)
    free = find_lag(lags, improved, 0.0, "identified")
    text = (f"Late depth steps in spec (of 20), the lag ignored -> fitted: {compared}."
            if compared else "")
    if free is not None:
        text += (f" On the nominal vehicle with no lag at all the fit holds "
                 f"{format_number(free['fitted_depth'])} s (depth) and "
                 f"{format_number(free['fitted_heading'])} s (heading), and the loop meets "
                 f"{free['depth_met']} of its {free['depth_steps']} late depth steps.")
    return text.strip()
