"""Where turns move the depth: the nominal vehicle at one speed throughout, with stronger
couplings, and its steady flight open loop (the turn-induced depth transients' first half)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from seasquirt_fmus.mission.schedule import format_schedule, parse_schedule
from seasquirt_fmus.plant.sixdof import CALIBRATED

from ...metrics import command_steps
from ...scenario import load_scenario
from .claims import format_number
from .flights import compliance, fly, mean, turn_excursions
from .settings import CALIBRATED_MOMENTS, CRUISE_DRAG, NOMINAL_SEEDS, TRIM_SETTLE, TRIM_STEP

__all__ = ["at_speed", "turn_condition_summary", "conditions_table", "conditions_note",
           "trim_at_speed", "trim_table"]


def at_speed(speed: float, moments=None) -> tuple:
    """Overrides flying `autonomous` at ``speed`` [ft/s] throughout, with ``moments``.

    Every row of the mission schedule gets the forward thrust offset
    CRUISE_DRAG u^2 per thruster, the depth estimator's pitch term u, and the
    plant the calibrated moments updated by ``moments``.
    """
    schedule = load_scenario("autonomous").components["mission"].parameters["schedule"]
    thrust = CRUISE_DRAG * speed * speed  # [lbf]
    flown = format_schedule((row.time, row.depth, row.heading, thrust)
                            for row in parse_schedule(schedule))
    coefficients = dict(CALIBRATED_MOMENTS, **(moments or {}))
    return (f"mission.schedule={flown}", f"estimator_depth.pitch_speed={speed:g}",
            "plant.coefficient_overrides=" + "; ".join(f"{k}={v:g}"
                                                       for k, v in coefficients.items()))


def turn_condition_summary(label: str, speed: float, moments, seeds=NOMINAL_SEEDS,
                           stop_time: float | None = None, fmu_dir: Path | None = None) -> dict:
    """The late turns inside depth holds of the nominal vehicle in one condition.

    Returns the label, the turns' excursions and baselines (:func:`turn_excursions`),
    the late depth steps (counted, in spec) over the seeds, and the same for the
    steps whose hold has no heading step (``calm_steps``, ``calm_in_spec``).
    """
    excursions, steps, in_spec, calm, calm_in_spec = [], 0, 0, 0, 0
    for seed in seeds:
        result = fly("autonomous", at_speed(speed, moments), seed, stop_time, fmu_dir)
        excursions += turn_excursions(result)
        depth = compliance(result, "depth")
        steps, in_spec = steps + depth.steps, in_spec + depth.steps_met
        turns = [result.time[i] for i, _, _ in command_steps(
            result.time, result["mission.heading_command"], angle=True)]
        ends = depth.starts[1:] + [math.inf]
        for start, end, met in zip(depth.starts, ends, depth.met):
            if not any(start < turn < end for turn in turns):  # a hold without a turn
                calm, calm_in_spec = calm + 1, calm_in_spec + int(met)
    return dict(label=label, excursions=excursions, steps=steps, in_spec=in_spec,
                calm_steps=calm, calm_in_spec=calm_in_spec)


def conditions_table(conditions: list) -> str:
    """One row per condition: its late turns and late depth steps."""
    lines = ["| condition | turns | turn excursion mean / max [ft] | before the turn, mean [ft] "
             "| turns beyond 0.05 / 0.1 ft | late depth steps in spec |",
             "|---|---|---|---|---|---|"]
    for c in conditions:
        turns = [excursion for excursion, _ in c["excursions"]]
        before = [baseline for _, baseline in c["excursions"]]
        beyond = [sum(e > limit for e in turns) for limit in (0.05, 0.1)]
        lines.append(f"| {c['label']} | {len(turns)} | {format_number(mean(turns))} / "
                     f"{format_number(max(turns) if turns else math.nan)} | "
                     f"{format_number(mean(before))} | "
                     f"{beyond[0]} / {beyond[1]} | {c['in_spec']}/{c['steps']} |")
    return "\n".join(lines)


def conditions_note(conditions: list) -> str:
    """Where the turn adds most to the hold's own wander, from the measured conditions."""
    added = [(mean([e for e, _ in c["excursions"]]) - mean([b for _, b in c["excursions"]]),
              c) for c in conditions if c["excursions"]]
    if not added:
        return "No late turn was measured."
    worst_added, worst = max(added, key=lambda pair: pair[0])
    others = [value for value, c in added if c is not worst]
    turns = [e for e, _ in worst["excursions"]]
    spread = (f"{format_number(min(others))} to {format_number(max(others))}"
              if others else "-")
    return (f"A turn adds most to the hold's own wander at {worst['label']}: "
            f"{format_number(worst_added)} ft on average (the others: {spread} ft), "
            f"{sum(e > 0.1 for e in turns)} of its {len(turns)} turns leave a 2 ft step's band, "
            f"and {worst['in_spec']} of its {worst['steps']} late depth steps meet the spec "
            f"({worst['calm_in_spec']} of the {worst['calm_steps']} whose hold has no turn). "
            "That is where the heading loop's coupling to the depth has its case; "
            "elsewhere a turn moves the depth about as much as the hold does without one."
            + (" Taking the turn out alone would not restore the spec there: the steps "
               "without a turn miss it too, so the depth loop itself flies that condition "
               "worse (below: both, and what removes them)."
               if worst["calm_in_spec"] < worst["calm_steps"] else ""))


def trim_at_speed(speed: float) -> dict:
    """The nominal vehicle's steady flight at ``speed`` [ft/s], and 1 lbf more vertical thrust.

    Open loop, in process (:class:`seasquirt_fmus.plant.sixdof.SixDofVehicle`):
    the calibrated coefficients with `autonomous`'s net buoyancy, thrusters
    calibrated, each horizontal thruster at CRUISE_DRAG u^2. The hold thrust
    is found by bisection (depth unchanged over TRIM_SETTLE); then TRIM_STEP more
    for TRIM_SETTLE.

    Returns
    -------
    dict
        ``speed``, ``hold`` [lbf], ``pitch`` [deg] at the hold, and per lbf of the
        step, once steady: ``rate`` [ft/s] and ``pitch_change`` [deg].
    """
    from seasquirt_fmus.plant.sixdof import SixDofVehicle
    buoyancy = float(load_scenario("autonomous").components["plant"].parameters["net_buoyancy"])
    coefficients = replace(CALIBRATED, net_buoyancy=buoyancy)
    forward = CRUISE_DRAG * speed * speed  # [lbf] per horizontal thruster
    sample = 0.2  # [s]

    def flight(hold, step=0.0):
        vehicle = SixDofVehicle(coefficients, initial_speed=speed, initial_depth=100.0)
        for n in range(int(round(TRIM_SETTLE / sample))):
            vehicle.advance(n * sample, sample, hold, forward, forward)
        before = (vehicle.depth, vehicle.pitch_deg)
        if step:
            for n in range(int(round(TRIM_SETTLE / sample))):
                vehicle.advance(TRIM_SETTLE + n * sample, sample, hold + step, forward, forward)
        return before, (vehicle.depth_rate, vehicle.pitch_deg)

    low, high = -5.0, 5.0  # [lbf]
    for _ in range(30):
        hold = 0.5 * (low + high)
        (depth, _), _ = flight(hold)
        low, high = (low, hold) if depth > 100.0 else (hold, high)  # sank: less thrust
    (_, pitch), (rate, stepped_pitch) = flight(hold, TRIM_STEP)
    return dict(speed=speed, hold=hold, pitch=pitch, rate=rate / TRIM_STEP,
                pitch_change=(stepped_pitch - pitch) / TRIM_STEP)


def trim_table(trims: list) -> str:
    """The open-loop flight of :func:`trim_at_speed` at each speed."""
    if not trims:
        return "Not measured."
    lines = ["| speed [ft/s] | hold thrust [lbf] | trim pitch [deg] | steady depth rate per lbf "
             "[ft/s] | pitch per lbf [deg] | its -u sin theta per lbf [ft/s] |",
             "|---|---|---|---|---|---|"]
    for trim in trims:
        pitch_rate = trim["speed"] * math.sin(math.radians(trim["pitch_change"]))
        lines.append(f"| {trim['speed']:g} | {trim['hold']:.2f} | {trim['pitch']:.1f} | "
                     f"{trim['rate']:.3f} | {trim['pitch_change']:.2f} | {pitch_rate:.3f} |")
    return "\n".join(lines)
