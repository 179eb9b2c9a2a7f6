"""Speed as a scheduled variable: `autonomous-speeds` (2, 1, 3, 2 ft/s) with the estimators
told the speed or not, on the nominal vehicle and the Monte Carlo vehicles."""

from __future__ import annotations

import math
from pathlib import Path

from seasquirt_fmus.mission.schedule import parse_schedule

from ...metrics import segment_compliance
from ...scenario import load_scenario
from .claims import format_percent, share_error, share_verdict, steps_cell, verdict
from .flights import fly
from .settings import (CRUISE_DRAG, NOMINAL_SEEDS, SPEED_IMPROVED, SPEED_MODES, SPEED_ROWS,
                       SPEED_SCENARIO, SPEED_SEGMENT, speed_improved_overrides)

__all__ = ["segment_speeds", "speed_summary", "speed_table", "speed_campaign_table",
           "speed_campaign_claims", "speed_claims", "speed_note"]

_CHANNELS = ("depth", "heading")


def segment_speeds() -> list:
    """The cruise speed [ft/s] of each :data:`SPEED_SEGMENT` of `autonomous-speeds`, in order:
    its first row's forward thrust offset per thruster, eq. 6.2.3 inverted."""
    schedule = parse_schedule(load_scenario(SPEED_SCENARIO).components["mission"]
                              .parameters["schedule"])
    segments = sorted({int(row.time // SPEED_SEGMENT) for row in schedule})
    return [math.sqrt(next(r.speed for r in schedule if r.time >= k * SPEED_SEGMENT)
                      / CRUISE_DRAG) for k in segments]


def speed_summary(mode: str, seeds=NOMINAL_SEEDS, stop_time: float | None = None,
                  fmu_dir: Path | None = None) -> dict:
    """`autonomous-speeds` with ``speed_schedule`` = ``mode`` on both estimators
    (:data:`SPEED_IMPROVED`: `recall` with :func:`speed_improved_overrides`).

    Per segment, totals over the seeds of the depth and heading steps starting
    200 s or more into it (:func:`seasquirt.metrics.segment_compliance`, the
    Monte Carlo rows' rule) and meeting the spec; the segment's speed [ft/s]
    (:func:`segment_speeds`).
    """
    schedule = "recall" if mode == SPEED_IMPROVED else mode
    overrides = tuple(f"estimator_{channel}.speed_schedule={schedule}" for channel in _CHANNELS)
    if mode == SPEED_IMPROVED:
        overrides += speed_improved_overrides()
    speeds = segment_speeds()
    totals = [[0, 0, 0, 0] for _ in speeds]
    for seed in seeds:
        result = fly(SPEED_SCENARIO, overrides, seed, stop_time, fmu_dir)
        for k, segment in enumerate(segment_compliance(result, SPEED_SEGMENT)[:len(speeds)]):
            for offset, channel in enumerate(_CHANNELS):
                totals[k][2 * offset] += segment[channel].steps_met
                totals[k][2 * offset + 1] += segment[channel].steps
    return dict(mode=mode, segments=[dict(speed=speed, depth_met=t[0], depth_steps=t[1],
                                          heading_met=t[2], heading_steps=t[3])
                                     for speed, t in zip(speeds, totals)])


def speed_table(speeds: list) -> str:
    """One row per mode: the late depth steps in spec per segment, the heading's in all."""
    if not speeds:
        return "Not measured."
    segments = speeds[0]["segments"]
    lines = ["| `speed_schedule` | " + " | ".join(
                 f"segment {k + 1}: {segment['speed']:.3g} ft/s, depth" for k, segment in
                 enumerate(segments)) + " | heading, all segments |",
             "|---|" + "---|" * (len(segments) + 1)]
    for summary in speeds:
        cells = [f"{s['depth_met']}/{s['depth_steps']}" for s in summary["segments"]]
        heading = (sum(s["heading_met"] for s in summary["segments"]),
                   sum(s["heading_steps"] for s in summary["segments"]))
        lines.append(f"| `{summary['mode']}` | " + " | ".join(cells)
                     + f" | {heading[0]}/{heading[1]} |")
    return "\n".join(lines)


def speed_campaign_table(speed_campaigns: list) -> str:
    """The Monte Carlo rows: per segment, late depth steps in spec and the vehicles
    meeting every one of them."""
    rows = [row for row in speed_campaigns if row.get("segments")]
    if not rows:
        return "Not measured."
    speeds = segment_speeds()
    lines = [f"| Monte Carlo, {rows[0]['runs']} vehicles | " + " | ".join(
                 f"segment {k + 1}: {speed:.3g} ft/s, depth steps / vehicles"
                 for k, speed in enumerate(speeds)) + " | heading steps, all segments "
             "| failed runs |", "|---|" + "---|" * (len(speeds) + 2)]
    for row in rows:
        cells = [f"{steps_cell(segment['depth'])} / "
                 f"{format_percent(segment['depth']['vehicle_share'])}"
                 for segment in row["segments"]]
        met = sum(segment["heading"]["steps_in_spec"] for segment in row["segments"])
        steps = sum(segment["heading"]["steps"] for segment in row["segments"])
        lines.append(f"| {row['label']} | " + " | ".join(cells)
                     + f" | {met}/{steps} | {row['failed']} |")
    return "\n".join(lines)


def speed_campaign_claims(speed_campaigns: list) -> list:
    """(claim, measured, verdict) rows on the Monte Carlo vehicles, per segment after the
    first: `recall` against `off`, step shares moving by more than SHARE_MARGIN."""
    by_name = {row["spec"]: row for row in speed_campaigns if row.get("segments")}
    (_, off_name), (_, recall_name) = SPEED_ROWS
    if off_name not in by_name or recall_name not in by_name:
        return []
    off, recall = by_name[off_name]["segments"], by_name[recall_name]["segments"]
    claims = []
    for k, speed in enumerate(segment_speeds()[1:len(off)], start=1):
        before, after = off[k]["depth"], recall[k]["depth"]
        claims.append((f"Told the speed (`recall`), the Monte Carlo vehicles meet more late "
                       f"depth steps in segment {k + 1} ({speed:.3g} ft/s)",
                       f"{format_percent(before['step_share'])} -> "
                       f"{format_percent(after['step_share'])}"
                       f"{share_error(after['step_share'], after['steps'])}; vehicles meeting "
                       f"every one {format_percent(before['vehicle_share'])} -> "
                       f"{format_percent(after['vehicle_share'])}",
                       share_verdict(before["step_share"], after["step_share"])))
    return claims


def speed_claims(speeds: list) -> list:
    """(claim, measured, verdict) rows of the nominal vehicle, segment by segment."""
    by_mode = {summary["mode"]: summary["segments"] for summary in speeds}
    if not set(SPEED_MODES) <= set(by_mode):
        return []

    def met(mode, k):
        return by_mode[mode][k]["depth_met"]

    def cell(mode, k):
        segment = by_mode[mode][k]
        return f"{segment['depth_met']}/{segment['depth_steps']}"

    claims = []
    speeds_of = [segment["speed"] for segment in by_mode["off"]]
    for k, speed in enumerate(speeds_of[1:], start=1):
        claims.append((f"Told the speed (`recall`), the loop meets more late depth steps in "
                       f"segment {k + 1} ({speed:.3g} ft/s)",
                       f"{cell('off', k)} -> {cell('recall', k)} (pitch term told only: "
                       f"{cell('pitch', k)}, `relearn`: {cell('relearn', k)})",
                       verdict(met("recall", k) > met("off", k),
                               met("recall", k) < met("off", k))))
    total = {mode: sum(s["depth_met"] for s in by_mode[mode]) for mode in SPEED_MODES}
    claims.append(("Re-learning adds to the pitch term told the speed (all segments)",
                   f"{total['pitch']} -> {total['relearn']} (`recall` {total['recall']})",
                   verdict(total["relearn"] > total["pitch"],
                           total["relearn"] < total["pitch"])))
    if SPEED_IMPROVED in by_mode:
        for k, speed in enumerate(speeds_of[1:], start=1):
            claims.append((f"With speed priority and the pitch rate fed back "
                           f"(`{SPEED_IMPROVED}`), the loop meets more late depth steps in "
                           f"segment {k + 1} ({speed:.3g} ft/s)",
                           f"{cell('recall', k)} -> {cell(SPEED_IMPROVED, k)}",
                           verdict(met(SPEED_IMPROVED, k) > met("recall", k),
                                   met(SPEED_IMPROVED, k) < met("recall", k))))
    return claims


def speed_note(speeds: list, conditions: list) -> str:
    """The 1 ft/s segment against the mission flown at 1 ft/s throughout."""
    by_mode = {summary["mode"]: summary["segments"] for summary in speeds}
    constant = next((c for c in conditions if c["label"] == "1 ft/s"), None)
    if "off" not in by_mode or "pitch" not in by_mode or constant is None:
        return ""
    slow = next((k for k, segment in enumerate(by_mode["off"])
                 if abs(segment["speed"] - 1.0) < 1e-6), None)
    if slow is None:
        return ""
    off, pitch = by_mode["off"][slow], by_mode["pitch"][slow]
    return (f"Flown at 1 ft/s from the start the loop meets {constant['in_spec']} of "
            f"{constant['steps']} late depth steps (the turn-induced transients' table); "
            f"arriving there from 2 ft/s with the 2 ft/s model it meets {off['depth_met']} of "
            f"{off['depth_steps']}, and with only the pitch term told the speed "
            f"{pitch['depth_met']}: that term is -u sin theta, so a u left at 2 ft/s doubles it.")
