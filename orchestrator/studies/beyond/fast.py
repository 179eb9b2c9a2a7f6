"""What removes the turn-induced depth transients at 3 ft/s (`autonomous-fast`): speed
priority in the mixing and the pitch rate fed back, against the state oracle, and the
pitch rate at the slower speeds, where it is not wanted."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...metrics import LATE_START
from .claims import (format_number, format_percent, share_error, share_verdict, steps_cell,
                     table_lines, verdict)
from .flights import compliance, fly, mean, turn_excursions
from .settings import (FAST_ROWS, FAST_SPEED, NOMINAL_SEEDS, SLOW_PITCH_RATE_SPEEDS, pitch_rate,
                       speed_priority)
from .turns import at_speed

__all__ = ["fast_cases", "fast_case_summary", "find_fast", "fast_table", "fast_claims"]

_THESIS_MIXING = "heading (the thesis's)"


def fast_cases() -> tuple:
    """(speed [ft/s], mixing priority, rate the depth laws feed back, scenario, overrides)
    at 3 ft/s, then the pitch rate fed back at the slower speeds."""
    oracle = at_speed(FAST_SPEED)
    schedule = oracle[0]  # the mission at 3 ft/s, nothing else: the thesis's loop as it is
    priority, rate = speed_priority(), pitch_rate()
    cases = [(FAST_SPEED, _THESIS_MIXING, "w, the thesis's loop (`autonomous-baseline`)",
              "autonomous-baseline", (schedule,)),
             (FAST_SPEED, _THESIS_MIXING, "w (`autonomous-fast`)", "autonomous-fast", ()),
             (FAST_SPEED, _THESIS_MIXING, "w + pitch rate", "autonomous-fast", rate),
             (FAST_SPEED, _THESIS_MIXING, "true rate and depth (state oracle)",
              "autonomous-state-oracle", oracle),
             (FAST_SPEED, "speed", "w", "autonomous-fast", priority),
             (FAST_SPEED, "speed", "w + pitch rate", "autonomous-fast", priority + rate),
             (FAST_SPEED, "speed", "true rate and depth (state oracle)",
              "autonomous-state-oracle", oracle + priority)]
    for speed in SLOW_PITCH_RATE_SPEEDS:
        cases += [(speed, _THESIS_MIXING, name, "autonomous", at_speed(speed) + extra)
                  for name, extra in (("w", ()), ("w + pitch rate", rate))]
    return tuple(cases)


def fast_case_summary(speed: float, mixing: str, rate: str, scenario: str, overrides,
                      seeds=NOMINAL_SEEDS, stop_time: float | None = None,
                      fmu_dir: Path | None = None) -> dict:
    """The nominal vehicle on ``scenario`` with ``overrides``: totals over the seeds of the
    late depth and heading steps in spec, the late turns' excursions (:func:`turn_excursions`)
    and the lowest surge speed after 200 s [ft/s]."""
    depth = heading = depth_steps = heading_steps = 0
    excursions, slowest = [], math.inf
    for seed in seeds:
        result = fly(scenario, overrides, seed, stop_time, fmu_dir)
        d, h = compliance(result, "depth"), compliance(result, "heading")
        depth, depth_steps = depth + d.steps_met, depth_steps + d.steps
        heading, heading_steps = heading + h.steps_met, heading_steps + h.steps
        excursions += [excursion for excursion, _ in turn_excursions(result)]
        late = result.time >= LATE_START
        if late.any():
            slowest = min(slowest, float(np.min(result["plant.surge_speed"][late])))
    return dict(speed=speed, mixing=mixing, rate=rate, depth_met=depth, depth_steps=depth_steps,
                heading_met=heading, heading_steps=heading_steps, excursions=excursions,
                slowest=slowest)


def fast_table(fast: list, fast_campaigns: list) -> str:
    """The 3 ft/s rows (and the pitch rate at the slower speeds), then the Monte Carlo."""
    if not fast:
        return "Not measured."
    lines = ["| speed [ft/s] | mixing priority | rate the depth laws feed back | late depth steps "
             "in spec | late heading steps in spec | turn excursion mean / max [ft] | lowest "
             "surge speed after 200 s [ft/s] |", "|---|---|---|---|---|---|---|"]
    for case in fast:
        turns = case["excursions"]
        lines.append(f"| {case['speed']:g} | {case['mixing']} | {case['rate']} | "
                     f"{case['depth_met']}/{case['depth_steps']} | "
                     f"{case['heading_met']}/{case['heading_steps']} | "
                     f"{format_number(mean(turns))} / "
                     f"{format_number(max(turns) if turns else math.nan)} | "
                     f"{format_number(case['slowest'])} |")
    if fast_campaigns:
        lines += ["", *table_lines(
            [f"Monte Carlo at 3 ft/s, {fast_campaigns[0]['runs']} vehicles",
             "late depth steps in spec", "vehicles: every depth step",
             "late heading steps in spec", "vehicles: every heading step", "failed runs"],
            [[row["label"], steps_cell(row["depth"]),
              format_percent(row["depth"]["vehicle_share"]), steps_cell(row["heading"]),
              format_percent(row["heading"]["vehicle_share"]), row["failed"]]
             for row in fast_campaigns])]
    return "\n".join(lines)


def find_fast(fast: list, speed: float, mixing: str, rate: str):
    """The case of :func:`fast_cases` at ``speed`` whose mixing starts so, with that rate."""
    return next((c for c in fast if c["speed"] == speed and c["mixing"].startswith(mixing)
                 and c["rate"] == rate), None)


def _nominal_claims(thesis: dict, speed_w: dict, both: dict) -> list:
    turn = [mean(c["excursions"]) for c in (thesis, speed_w)]
    return [("At 3 ft/s, speed priority in the mixing takes the turn out of the depth "
             "(mean turn excursion, nominal)",
             f"{format_number(turn[0])} -> {format_number(turn[1])} ft; lowest surge speed "
             f"{format_number(thesis['slowest'])} -> {format_number(speed_w['slowest'])} ft/s",
             verdict(turn[1] < 0.5 * turn[0], turn[1] > turn[0])),
            ("Speed priority keeps the heading steps in spec (slower turns, 3 ft/s)",
             f"{thesis['heading_met']}/{thesis['heading_steps']} -> "
             f"{speed_w['heading_met']}/{speed_w['heading_steps']}",
             verdict(speed_w["heading_met"] >= thesis["heading_met"],
                     speed_w["heading_met"] < thesis["heading_met"])),
            ("At 3 ft/s the loop meets the depth spec after learning: speed priority, "
             "then the pitch rate fed back (nominal)",
             f"{thesis['depth_met']}/{thesis['depth_steps']} -> "
             f"{speed_w['depth_met']}/{speed_w['depth_steps']} -> "
             f"{both['depth_met']}/{both['depth_steps']}",
             verdict(both["depth_met"] > speed_w["depth_met"] > thesis["depth_met"],
                     both["depth_met"] < thesis["depth_met"]))]


def fast_claims(fast: list, fast_campaigns: list) -> list:
    """(claim, measured, verdict) rows of speed priority and the pitch rate fed back."""
    claims = []
    thesis, speed_w, both = (find_fast(fast, FAST_SPEED, mixing, rate) for mixing, rate in
                             (("heading", "w (`autonomous-fast`)"), ("speed", "w"),
                              ("speed", "w + pitch rate")))
    if thesis and speed_w and both:
        claims += _nominal_claims(thesis, speed_w, both)
    by_name = {row["spec"]: row for row in fast_campaigns}
    names = [name for _, name in FAST_ROWS]
    if all(name in by_name for name in names):
        shares = [by_name[name]["depth"]["step_share"] for name in names]
        claims.append(("The same on the Monte Carlo vehicles at 3 ft/s (late depth steps in "
                       "spec)", " -> ".join(format_percent(share) for share in shares)
                       + share_error(shares[-1], by_name[names[-1]]["depth"]["steps"]),
                       share_verdict(shares[0], shares[-1])))
    for speed in SLOW_PITCH_RATE_SPEEDS:
        without, fed = (find_fast(fast, speed, "heading", rate) for rate in
                        ("w", "w + pitch rate"))
        if without and fed:
            claims.append((f"The pitch rate fed back helps at {speed:g} ft/s too (nominal)",
                           f"{without['depth_met']}/{without['depth_steps']} -> "
                           f"{fed['depth_met']}/{fed['depth_steps']}",
                           verdict(fed["depth_met"] > without["depth_met"],
                                   fed["depth_met"] < without["depth_met"])))
    return claims
