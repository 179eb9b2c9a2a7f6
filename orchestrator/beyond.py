"""Beyond the thesis (issue 16): Chapter 7.2's improvements measured against the thesis's loop.

    seasquirt beyond [--runs N] [--seeds N] [--workers 2] [--out results/learning]
                     [--docs DIR] [--scheduler ADDRESS] [--stop-time S]

Writes ``DOCS/beyond.md`` and ``DOCS/figures/beyond-turn.png``. Every improvement is
measured the same way, against the thesis's loop (``autonomous-baseline``) and the
loop issue 13 left (``autonomous`` without the improvement):

* on the nominal vehicle, ``autonomous`` seeds 1-5: the late depth steps meeting
  5 s / 5 %, the depth excursion the turns inside depth holds cause, the thrust std;
* on the learning study's Monte Carlo vehicles (the first ``--runs`` of
  ``orchestrator/campaigns/learning-*.toml``, default 200; the campaigns are the
  learning study's, resumed in the same directories, so a run is never made twice).

Built so far: item 1, the pitch term of the depth model (estimator readme, "Pitch
in the depth model"), and item 4, the gyro-aided heading (estimator readme,
"Gyro-aided heading"), measured on three nominal missions (:data:`GYRO_MISSIONS`)
with and without it and on the learning vehicles given a drifting gyro
(``learning-gyro-off`` / ``learning-gyro``). For item 2 the report measures where
turns move the depth (:data:`TURN_CONDITIONS`: the nominal vehicle at 1, 2 and
3 ft/s and with stronger couplings) before any feedforward is built. Item 3, the
thruster lag in the model (estimator readme, "Thruster lag"), is measured on the
nominal vehicle given lags of 0.2-1 s (:func:`lag_cases`) and on the learning
vehicles given 0.5 s (``learning-lag-*``), ignored, known and fitted on line. Item 5,
speed as a scheduled variable, is measured on the nominal vehicle flying
``autonomous-speeds`` (:func:`speed_summary`).
"""

from __future__ import annotations

import math
import os
import sys
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from seasquirt_fmus.mission.schedule import format_schedule, parse_schedule
from seasquirt_fmus.plant.sixdof import CALIBRATED

from .campaign.isolation import DEFAULT_RUN_TIMEOUT
from .learning import DEFAULT_DOCS, DEFAULT_OUT, add_study_arguments, run_rows, run_with_client
from .learning_report import _number, _percent
from .metrics import (CHANNELS, LATE_START, SPEC_UNITS, channel_metrics, command_steps,
                      segment_compliance, spec_compliance, turn_coupling, wrap_deg_array)
from .scenario import apply_overrides, load_scenario

__all__ = ["LOOPS", "ROWS", "GYRO_ROWS", "GYRO_MISSIONS", "GYRO_PLANT", "GYRO_ON",
           "TURN_CONDITIONS", "LAG_ROWS", "LAG_MODES", "at_speed", "turn_condition_summary",
           "turn_excursions", "nominal_summary", "gyro_summary", "lag_overrides", "lag_cases",
           "lag_summary", "SPEED_MODES", "speed_summary", "run_beyond", "register"]

REPORT_FILE = "beyond.md"
FIGURE_FILE = "beyond-turn.png"
NOMINAL_SEEDS = (1, 2, 3, 4, 5)
DEFAULT_RUNS = 200  # [vehicles] issue 16: at least 200
TURN_WINDOW = 15.0  # [s] after a heading command change, inside a depth hold
HOLD_MARGIN = 10.0  # [s] the depth command constant this long before the turn


@dataclass(frozen=True)
class Loop:
    """One compared loop: its label, scenario and overrides, and its learning campaign."""

    label: str
    scenario: str
    overrides: tuple
    campaign: str


LOOPS = (Loop("thesis's loop", "autonomous-baseline", (), "learning-baseline"),
         Loop("issue 13's loop", "autonomous", ("estimator_depth.pitch_speed=0",),
              "learning-no-pitch"),
         Loop("+ pitch term (item 1)", "autonomous", (), "learning-pp"))
ROWS = tuple((loop.label, loop.campaign) for loop in LOOPS)

# Item 4: a gyro with errors to estimate (the plant's default gyro is ideal), and
# the gyro-aided heading's weights for it; the same values as the
# learning-gyro(-off) campaigns' [fixed] tables (tests/unit/test_beyond.py).
GYRO_PLANT = ("plant.yaw_rate_noise_std=0.1",   # [deg/s]
              "plant.yaw_rate_bias=0.5",        # [deg/s]
              "plant.yaw_rate_drift=0.01")      # [deg/s/sqrt(s)]
GYRO_ON = ("estimator_heading.gyro_noise=0.12",       # [deg/s] the gyro's 0.1 and its A/D step
           "estimator_heading.gyro_bias_drift=0.01",  # [deg/s/sqrt(s)]
           "estimator_heading.compass_noise=0.25")    # [deg] the compass's 0.2 and its A/D step
GYRO_OFF = ("estimator_heading.gyro_noise=0",)
# (scenario, fault window [s] or None): the compass calm, bursting, held through a turn
GYRO_MISSIONS = (("autonomous", None), ("fault-compass-noise", (60.0, 80.0)),
                 ("fault-compass-dropout", (108.0, 133.0)))
GYRO_ROWS = (("thesis's heading EKF", "learning-gyro-off"),
             ("gyro-aided heading (item 4)", "learning-gyro"))


# Item 3: a thruster lag the plant has and the loop ignores, is told (a bench test's
# value) or fits on line from a guess (estimator readme "Thruster lag").
LAG_TIME_CONSTANTS = (0.2, 0.5, 1.0)  # [s] the nominal sweep
LAG_CAMPAIGN_TIME_CONSTANT = 0.5  # [s] the learning-lag-* campaigns' (tests/unit/test_beyond.py)
LAG_GUESS = 0.2  # [s] the fit's start: one sample period
LAG_MODES = ("ignored", "known", "identified")
LAG_ROWS = (("no lag (`learning-pp`)", "learning-pp"),
            ("0.5 s lag, ignored", "learning-lag-ignored"),
            ("0.5 s lag, known", "learning-lag-known"),
            ("0.5 s lag, identified", "learning-lag-identified"))
LAG_SCENARIOS = (("thesis's loop", "autonomous-baseline"), ("issue 13's loop + item 1", "autonomous"))


def lag_overrides(time_constant: float, mode: str) -> tuple:
    """Overrides giving every thruster the lag ``time_constant`` [s], which the loop
    ``mode``: "ignored" (the thesis's model), "known" (told tau) or "identified"
    (fits it on line from :data:`LAG_GUESS`)."""
    if mode not in LAG_MODES:
        raise ValueError(f"lag mode {mode!r} is not one of {LAG_MODES}")
    overrides = (f"plant.thrust_time_constant={time_constant:g}",)
    if mode == "ignored":
        return overrides
    start = time_constant if mode == "known" else LAG_GUESS
    overrides += tuple(f"estimator_{channel}.thrust_time_constant_initial={start:g}"
                       for channel in ("depth", "heading"))
    if mode == "identified":
        overrides += tuple(f"estimator_{channel}.identify_thrust_lag=true"
                           for channel in ("depth", "heading"))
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
        result = _fly(scenario, lag_overrides(time_constant, mode), seed, stop_time, fmu_dir)
        for channel in ("depth", "heading"):
            compliance = _compliance(result, channel)
            steps[channel][0] += compliance.steps_met
            steps[channel][1] += compliance.steps
            if channel == "depth":
                for step_iae, _, step_settling in _late_step_metrics(result, compliance):
                    iae.append(step_iae)
                    settling.append(step_settling)
            name = f"estimator_{channel}.thrust_time_constant"
            fitted[channel].append(float(result[name][-1]) if name in result else math.nan)
        late = result.time >= LATE_START
        delivered.append(float(np.std(result["plant.thrust_vertical_actual"][late])))
    return dict(loop=loop, time_constant=time_constant, mode=mode,
                depth_met=steps["depth"][0], depth_steps=steps["depth"][1],
                heading_met=steps["heading"][0], heading_steps=steps["heading"][1],
                iae=_mean(iae), settling=_mean(settling),
                delivered=float(np.median(delivered)) if delivered else math.nan,
                fitted_depth=float(np.median(fitted["depth"])),
                fitted_heading=float(np.median(fitted["heading"])))


def lag_cases() -> tuple:
    """(loop label, scenario, plant lag [s], mode) of the nominal rows of item 3."""
    thesis, improved = LAG_SCENARIOS
    cases = [(*thesis, 0.0, "ignored")]
    cases += [(*thesis, LAG_CAMPAIGN_TIME_CONSTANT, mode) for mode in ("ignored", "known")]
    cases += [(*improved, 0.0, "ignored")]
    cases += [(*improved, tau, mode) for tau in LAG_TIME_CONSTANTS for mode in LAG_MODES]
    cases += [(*improved, 0.0, "identified")]
    return tuple(cases)


# Item 2's two options (controller readme "Mixing", SeaSquirtEstimator readme).
SPEED_PRIORITY = ("controller_heading.mixing_priority=speed",)
PITCH_RATE = ("estimator_depth.pitch_rate_feedback=1",)

# Item 5: speed as a scheduled variable, on `autonomous-speeds` (autonomous's schedule
# at 2, 1, 3 and 2 ft/s, 480 s each), the estimators told the speed or not.
SPEED_SCENARIO = "autonomous-speeds"
SPEED_SEGMENT = 480.0  # [s]
SPEED_MODES = ("off", "pitch", "relearn", "recall")
# recall with item 2's options: speed priority, the pitch rate fed back from 2.5 ft/s
SPEED_IMPROVED = "recall + item 2"
SPEED_IMPROVED_OVERRIDES = SPEED_PRIORITY + PITCH_RATE + (
    "estimator_depth.pitch_feedback_speed=2.5",)  # [ft/s]


SPEED_ROWS = (("`off` (the thesis's loop)", "learning-speeds-off"),
              ("`recall` (the scenario's)", "learning-speeds-recall"))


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
    (:data:`SPEED_IMPROVED`: `recall` with :data:`SPEED_IMPROVED_OVERRIDES`).

    Per segment, totals over the seeds of the depth and heading steps starting
    200 s or more into it (:func:`seasquirt.metrics.segment_compliance`, the
    Monte Carlo rows' rule) and meeting the spec; the segment's speed [ft/s]
    (:func:`segment_speeds`).
    """
    schedule = "recall" if mode == SPEED_IMPROVED else mode
    overrides = tuple(f"estimator_{channel}.speed_schedule={schedule}"
                      for channel in ("depth", "heading"))
    if mode == SPEED_IMPROVED:
        overrides += SPEED_IMPROVED_OVERRIDES
    speeds = segment_speeds()
    totals = [[0, 0, 0, 0] for _ in speeds]
    for seed in seeds:
        result = _fly(SPEED_SCENARIO, overrides, seed, stop_time, fmu_dir)
        for k, segment in enumerate(segment_compliance(result, SPEED_SEGMENT)[:len(speeds)]):
            for offset, channel in enumerate(("depth", "heading")):
                totals[k][2 * offset] += segment[channel].steps_met
                totals[k][2 * offset + 1] += segment[channel].steps
    return dict(mode=mode, segments=[dict(speed=speed, depth_met=t[0], depth_steps=t[1],
                                          heading_met=t[2], heading_steps=t[3])
                                     for speed, t in zip(speeds, totals)])


# Item 2: where turns move the depth. The nominal vehicle at the thesis's flight
# speeds (the whole `autonomous` mission at one speed, the pitch term told it) and at
# 2 ft/s with the Monte Carlo set's strongest couplings (+50 % on the calibrated
# Munk moment M_uw = 0.29 or sway-yaw moment N_uv = -0.05).
# Each of the two horizontal thrusters carries half the axial drag X_u|u| u^2 at a
# steady cruise (eq. 6.2.3: 1.68 lbf at 2 ft/s).
CRUISE_DRAG = -CALIBRATED.X_uu / 2.0  # [lbf/(ft/s)^2] forward thrust per thruster over u^2
CALIBRATED_MOMENTS = {"M_uw": CALIBRATED.M_uw, "N_uv": CALIBRATED.N_uv}  # the plant default's
TURN_CONDITIONS = (("1 ft/s", 1.0, {}), ("2 ft/s (`autonomous`)", 2.0, {}), ("3 ft/s", 3.0, {}),
                   ("2 ft/s, M_uw x 1.5", 2.0, {"M_uw": 1.5 * CALIBRATED.M_uw}),
                   ("2 ft/s, N_uv x 1.5", 2.0, {"N_uv": 1.5 * CALIBRATED.N_uv}))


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
        result = _fly("autonomous", at_speed(speed, moments), seed, stop_time, fmu_dir)
        excursions += turn_excursions(result)
        compliance = _compliance(result, "depth")
        steps, in_spec = steps + compliance.steps, in_spec + compliance.steps_met
        turns = [result.time[i] for i, _, _ in command_steps(
            result.time, result["mission.heading_command"], angle=True)]
        ends = compliance.starts[1:] + [math.inf]
        for start, end, met in zip(compliance.starts, ends, compliance.met):
            if not any(start < turn < end for turn in turns):  # a hold without a turn
                calm, calm_in_spec = calm + 1, calm_in_spec + int(met)
    return dict(label=label, excursions=excursions, steps=steps, in_spec=in_spec,
                calm_steps=calm, calm_in_spec=calm_in_spec)


# Item 2 at 3 ft/s (`autonomous-fast`): the mixing rule and the rate the depth laws
# feed back, one at a time, against the state oracle; and the pitch rate fed back at
# the slower speeds, where it is not wanted.
SLOW_PITCH_RATE_SPEEDS = (1.0, 2.0)  # [ft/s] where the pitch rate fed back is measured too
FAST_SPEED = 3.0  # [ft/s] autonomous-fast's
FAST_ROWS = (("heading priority (`learning-fast`)", "learning-fast"),
             ("speed priority", "learning-fast-speed-priority"),
             ("speed priority + pitch rate fed back", "learning-fast-pitch-rate"))


TRIM_STEP = 1.0  # [lbf] the vertical thrust step of the open-loop response
TRIM_SETTLE = 60.0  # [s] flown before the step, and after it
TRIM_SPEEDS = (1.0, 2.0, 3.0)  # [ft/s]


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
    from dataclasses import replace

    from seasquirt_fmus.plant.sixdof import SixDofVehicle
    buoyancy = float(load_scenario("autonomous").components["plant"].parameters["net_buoyancy"])
    coefficients = replace(CALIBRATED, net_buoyancy=buoyancy)
    forward = CRUISE_DRAG * speed * speed  # [lbf] per horizontal thruster
    sample = 0.2  # [s]

    def fly(hold, step=0.0):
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
        (depth, _), _ = fly(hold)
        low, high = (low, hold) if depth > 100.0 else (hold, high)  # sank: less thrust
    (_, pitch), (rate, stepped_pitch) = fly(hold, TRIM_STEP)
    return dict(speed=speed, hold=hold, pitch=pitch, rate=rate / TRIM_STEP,
                pitch_change=(stepped_pitch - pitch) / TRIM_STEP)


def fast_cases() -> tuple:
    """(speed [ft/s], mixing priority, rate the depth laws feed back, scenario, overrides) of
    item 2's nominal rows at 3 ft/s, then the pitch rate fed back at the slower speeds."""
    oracle = at_speed(FAST_SPEED)
    schedule = oracle[0]  # the mission at 3 ft/s, nothing else: the thesis's loop as it is
    cases = [(FAST_SPEED, "heading (the thesis's)", "w, the thesis's loop (`autonomous-baseline`)",
              "autonomous-baseline", (schedule,)),
             (FAST_SPEED, "heading (the thesis's)", "w (`autonomous-fast`)", "autonomous-fast",
              ()),
             (FAST_SPEED, "heading (the thesis's)", "w + pitch rate", "autonomous-fast",
              PITCH_RATE),
             (FAST_SPEED, "heading (the thesis's)", "true rate and depth (state oracle)",
              "autonomous-state-oracle", oracle),
             (FAST_SPEED, "speed", "w", "autonomous-fast", SPEED_PRIORITY),
             (FAST_SPEED, "speed", "w + pitch rate", "autonomous-fast",
              SPEED_PRIORITY + PITCH_RATE),
             (FAST_SPEED, "speed", "true rate and depth (state oracle)",
              "autonomous-state-oracle", oracle + SPEED_PRIORITY)]
    for speed in SLOW_PITCH_RATE_SPEEDS:
        cases += [(speed, "heading (the thesis's)", rate, "autonomous", at_speed(speed) + extra)
                  for rate, extra in (("w", ()), ("w + pitch rate", PITCH_RATE))]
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
        result = _fly(scenario, overrides, seed, stop_time, fmu_dir)
        d, h = _compliance(result, "depth"), _compliance(result, "heading")
        depth, depth_steps = depth + d.steps_met, depth_steps + d.steps
        heading, heading_steps = heading + h.steps_met, heading_steps + h.steps
        excursions += [excursion for excursion, _ in turn_excursions(result)]
        late = result.time >= LATE_START
        if late.any():
            slowest = min(slowest, float(np.min(result["plant.surge_speed"][late])))
    return dict(speed=speed, mixing=mixing, rate=rate, depth_met=depth, depth_steps=depth_steps,
                heading_met=heading, heading_steps=heading_steps, excursions=excursions,
                slowest=slowest)


def turn_excursions(result, start: float = LATE_START) -> list:
    """(excursion, baseline) [ft] of each late turn inside a depth hold.

    The turns of :func:`seasquirt.metrics.turn_coupling` (heading steps whose
    window and baseline hold no depth step or excitation) starting at or after
    ``start``: the largest |true depth - command| in the :data:`TURN_WINDOW`
    after the step, and in the :data:`HOLD_MARGIN` before it (what the hold
    does without a turn: noise, waves).
    """
    return [(abs(turn["depth_excursion"]), turn["baseline"])
            for turn in turn_coupling(result, window=TURN_WINDOW, baseline=HOLD_MARGIN)
            if turn["time"] >= start]


def _compliance(result, channel: str):
    """:func:`seasquirt.metrics.spec_compliance` of one standard channel's true output,
    the steps from LATE_START on (a segmented mission: :func:`segment_compliance`)."""
    output, command, _, _ = CHANNELS[channel]
    return spec_compliance(result.time, result[output], result[command],
                           angle=channel == "heading", unit=SPEC_UNITS[channel])


def _late_step_metrics(result, compliance) -> list:
    """(IAE, tracking IAE, each per ft of step, settling time [s] or nan) of the late
    depth steps ``compliance`` counts."""
    late_starts = set(compliance.starts)
    return [(step.iae / abs(step.size), step.tracking_iae / abs(step.size),
             step.settling_time if step.settling_time is not None else math.nan)
            for step in channel_metrics(result, "depth") if step.start in late_starts]


def _fly(scenario: str, overrides, seed: int, stop_time: float | None, fmu_dir: Path | None):
    """The result of ``scenario`` with ``overrides`` at ``seed`` (its own stop time if None)."""
    from .run import run_scenario
    flown = apply_overrides(load_scenario(scenario), list(overrides)).with_experiment(
        seed=seed, **({} if stop_time is None else {"stop_time": stop_time}))
    return run_scenario(flown, out_dir=None, fmu_dir=fmu_dir, plot=False).result


def nominal_summary(loop: Loop, seeds=NOMINAL_SEEDS, stop_time: float | None = None,
                    fmu_dir: Path | None = None) -> dict:
    """The nominal vehicle flown by ``loop``: late depth steps, turn excursions, thrust std."""
    steps = in_spec = 0
    excursions, held, delivered, iae, tracking, settling = [], [], [], [], [], []
    trace = None
    for seed in seeds:
        result = _fly(loop.scenario, loop.overrides, seed, stop_time, fmu_dir)
        compliance = _compliance(result, "depth")
        steps, in_spec = steps + compliance.steps, in_spec + compliance.steps_met
        for step_iae, step_tracking, step_settling in _late_step_metrics(result, compliance):
            iae.append(step_iae)
            tracking.append(step_tracking)
            settling.append(step_settling)
        excursions += turn_excursions(result)
        late = result.time >= LATE_START
        held.append(float(np.std(result["plant.thrust_vertical_held"][late])))
        delivered.append(float(np.std(result["plant.thrust_vertical_actual"][late])))
        trace = result if trace is None else trace  # the first seed's, for the figure
    return dict(label=loop.label, steps=steps, in_spec=in_spec, excursions=excursions,
                iae=_mean(iae), tracking=_mean(tracking), settling=_mean(settling),
                held=float(np.median(held)) if held else math.nan,
                delivered=float(np.median(delivered)) if delivered else math.nan,
                trace=trace)


def gyro_summary(scenario: str, window, aided: bool, seeds=NOMINAL_SEEDS,
                 stop_time: float | None = None, fmu_dir: Path | None = None) -> dict:
    """One mission of :data:`GYRO_MISSIONS` with a drifting gyro, the heading aided or not.

    Medians over the seeds: the heading estimate's error against the true
    heading (rms and max after 5 s) [deg], the yaw-rate estimate's rms error
    [deg/s], and in the fault ``window`` the largest estimate error and
    |true heading - command| [deg]; totals of the late heading and depth steps
    meeting the spec.
    """
    overrides = GYRO_PLANT + (GYRO_ON if aided else GYRO_OFF)
    rows = []
    for seed in seeds:
        result = _fly(scenario, overrides, seed, stop_time, fmu_dir)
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
        heading_spec = _compliance(result, "heading")
        depth_spec = _compliance(result, "depth")
        row.update(heading_steps=heading_spec.steps, heading_met=heading_spec.steps_met,
                   depth_steps=depth_spec.steps, depth_met=depth_spec.steps_met)
        rows.append(row)
    summary = {key: float(np.median([r[key] for r in rows]))
               for key in ("rms", "max", "rate_rms", "window_max", "window_tracking")}
    for key in ("heading_steps", "heading_met", "depth_steps", "depth_met"):
        summary[key] = int(sum(r[key] for r in rows))
    summary.update(scenario=scenario, aided=aided)
    return summary


def _mean(values) -> float:
    return float(np.mean(values)) if values else math.nan


def plot_turns(nominal: list, path: Path) -> Path:
    """Depth error and pitch of seed 1 around the late turns, one line per loop."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .plot import save_png
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for summary in nominal:
        result = summary["trace"]
        if result is None:
            continue
        late = result.time >= LATE_START
        t = result.time[late]
        top.plot(t, (result["plant.depth"] - result["mission.depth_command"])[late],
                 lw=0.8, label=summary["label"])
        bottom.plot(t, result["plant.pitch"][late], lw=0.8, label=summary["label"])
    for axis in (top, bottom):
        axis.grid(True, alpha=0.3)
    top.axhline(0.05, color="k", lw=0.5, ls="--")
    top.axhline(-0.05, color="k", lw=0.5, ls="--")
    top.set_ylim(-0.15, 0.15)
    top.set_ylabel("true depth - command [ft]")
    bottom.set_ylabel("pitch [deg]")
    bottom.set_xlabel("time [s] (autonomous, seed 1; heading steps at 230, 290, 350, 410 s)")
    top.legend(loc="upper right", fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_png(figure, path, dpi=110)


def _mean_excursion(summary: dict, part: int = 0) -> float:
    values = [turn[part] for turn in summary["excursions"]]
    return float(np.mean(values)) if values else math.nan


def _share_error(share: float, count: int) -> str:
    """The binomial sampling error of a share, in percentage points."""
    if not count or not math.isfinite(share):
        return ""
    return f" (+-{100.0 * math.sqrt(share * (1.0 - share) / count):.1f})"


def _verdict(better: bool, worse: bool) -> str:
    return "yes" if better else ("no: worse" if worse else "no change")


SHARE_MARGIN = 0.02  # a Monte Carlo share must move by more than 2 points to count


def _share_verdict(before: float, after: float, lower_is_better: bool = False) -> str:
    """:func:`_verdict` of a Monte Carlo share that moved by more than SHARE_MARGIN."""
    if lower_is_better:
        return _verdict(after < before - SHARE_MARGIN, after > before + SHARE_MARGIN)
    return _verdict(after > before + SHARE_MARGIN, after < before - SHARE_MARGIN)


def _claims(nominal: list, campaigns: list) -> list:
    """(claim, measured, verdict) rows comparing the improvement with issue 13's loop."""
    thesis, before, after = nominal
    mc_before, mc_after = campaigns[1]["depth"], campaigns[2]["depth"]
    mean_before, mean_after = _mean_excursion(before), _mean_excursion(after)
    rows = [("Turns move the depth less (Chapter 7.2: 'the depth transients caused by heading "
             "changes could also be reduced' by the pitch measurement), nominal vehicle",
             f"mean turn excursion {_number(mean_before)} -> {_number(mean_after)} ft "
             f"(thesis's loop {_number(_mean_excursion(thesis))})",
             _verdict(mean_after < 0.8 * mean_before, mean_after > 1.2 * mean_before)),
            ("The nominal late depth steps are no slower (IAE of the true depth against the "
             "command, per ft of step)",
             f"{_number(before['iae'])} -> {_number(after['iae'])} ft s (tracking the reference "
             f"model {_number(before['tracking'])} -> {_number(after['tracking'])}; settling "
             f"{_number(before['settling'])} -> {_number(after['settling'])} s)",
             _verdict(after["iae"] < 0.95 * before["iae"], after["iae"] > 1.05 * before["iae"])),
            ("More late depth steps meet 5 s / 5 % (Monte Carlo)",
             f"{_percent(mc_before['step_share'])} -> {_percent(mc_after['step_share'])}"
             f"{_share_error(mc_after['step_share'], mc_after['steps'])}",
             _share_verdict(mc_before["step_share"], mc_after["step_share"])),
            ("More vehicles meet it on every depth step (Monte Carlo)",
             f"{_percent(mc_before['vehicle_share'])} -> {_percent(mc_after['vehicle_share'])}"
             f"{_share_error(mc_after['vehicle_share'], campaigns[2]['runs'])}",
             _share_verdict(mc_before["vehicle_share"], mc_after["vehicle_share"])),
            ("The vertical thrust is no busier (delivered std after 200 s, Monte Carlo median)",
             f"{_number(campaigns[1]['thrust_actual_std_median'])} -> "
             f"{_number(campaigns[2]['thrust_actual_std_median'])} lbf",
             _verdict(campaigns[2]["thrust_actual_std_median"]
                      <= campaigns[1]["thrust_actual_std_median"],
                      campaigns[2]["thrust_actual_std_median"]
                      > 1.1 * campaigns[1]["thrust_actual_std_median"]))]
    return rows


def _turn_note(nominal: list) -> str:
    """What the turns add to the hold's own wander, per loop, in a sentence."""
    added = [_mean_excursion(s) - _mean_excursion(s, part=1) for s in nominal]
    if not all(math.isfinite(a) for a in added):
        return ""
    parts = ", ".join(f"{s['label']} {_number(a)} ft" for s, a in zip(nominal, added))
    text = ("What a turn adds to the hold's own wander on the nominal vehicle (the mean turn "
            f"excursion less the mean before the turn): {parts}. ")
    if added[2] < 0.8 * added[1]:
        text += "The pitch term reduces it. "
    else:
        text += ("The pitch term does not reduce it: its gain is in the depth steps themselves, "
                 "whose thrust pitches the vehicle by 0.6-0.9 deg per lbf, which the term now "
                 "measures. ")
    text += "What the turns leave is item 2's (a feedforward from the heading loop)."
    if nominal[2]["iae"] > 1.05 * nominal[1]["iae"]:
        text += ("\n\nThe nominal steps are slower with the term (IAE and settling above). Told "
                 "the pitch, the filter identifies the heave alone, whose b2 (depth rate per lbf) "
                 "is larger (seed 1: 0.062 against 0.029-0.05), so pole placement designs "
                 "smaller gains, while the nose-up pitch a downward thrust causes still works "
                 "against the heave: the laws do not yet include the pitch path, the second "
                 "half of item 1.")
    return text


def _steps_cell(channel: dict) -> str:
    """'met/steps (share)' of one channel of a campaign row."""
    return (f"{channel['steps_in_spec']}/{channel['steps']} "
            f"({_percent(channel['step_share'])})")


def _tables(nominal: list, campaigns: list) -> str:
    lines = ["| loop | nominal late depth steps in spec | IAE / tracking IAE per ft, mean "
             "settling [s] | turn excursion mean / max [ft] "
             "(turns) | before the turn, mean [ft] | thrust std held / delivered [lbf] | "
             "Monte Carlo depth steps in spec | vehicles: every depth step | Monte Carlo "
             "thrust std held / delivered [lbf] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for summary, row in zip(nominal, campaigns):
        excursions = [turn[0] for turn in summary["excursions"]]
        excursion = (f"{_number(_mean_excursion(summary))} / {_number(max(excursions))} "
                     f"({len(excursions)}) | {_number(_mean_excursion(summary, part=1))}"
                     if excursions else "- (0) | -")
        depth = row["depth"]
        lines.append(f"| {summary['label']} | {summary['in_spec']}/{summary['steps']} | "
                     f"{_number(summary['iae'])} / {_number(summary['tracking'])}, "
                     f"{_number(summary['settling'])} | "
                     f"{excursion} | {_number(summary['held'])} / "
                     f"{_number(summary['delivered'])} | {_steps_cell(depth)} | "
                     f"{_percent(depth['vehicle_share'])} of {row['runs']} | "
                     f"{_number(row['thrust_held_std_median'])} / "
                     f"{_number(row['thrust_actual_std_median'])} |")
    return "\n".join(lines)


def _gyro_tables(gyro: list, gyro_campaigns: list) -> str:
    lines = ["| mission | heading from | estimate error rms / max [deg] | yaw-rate error rms "
             "[deg/s] | fault window: estimate error max / \\|heading - command\\| max [deg] | "
             "late heading steps in spec | late depth steps in spec |",
             "|---|---|---|---|---|---|---|"]
    for summary in gyro:
        window = (f"{_number(summary['window_max'])} / {_number(summary['window_tracking'])}"
                  if math.isfinite(summary["window_max"]) else "-")
        lines.append(f"| `{summary['scenario']}` | "
                     f"{'gyro-aided' if summary['aided'] else 'EKF (compass)'} | "
                     f"{_number(summary['rms'])} / {_number(summary['max'])} | "
                     f"{_number(summary['rate_rms'])} | {window} | "
                     f"{summary['heading_met']}/{summary['heading_steps']} | "
                     f"{summary['depth_met']}/{summary['depth_steps']} |")
    lines += ["", "| Monte Carlo, drifting gyro | late heading steps in spec | vehicles: every "
              "heading step | heading envelope exceeded by > 0.5 deg | late depth steps in spec "
              "| vehicles: every depth step |", "|---|---|---|---|---|---|"]
    for row in gyro_campaigns:
        heading, depth = row["heading"], row["depth"]
        lines.append(f"| {row['label']} | {_steps_cell(heading)} | "
                     f"{_percent(heading['vehicle_share'])} of {row['runs']} | "
                     f"{_percent(heading['envelope_over_share'])} | {_steps_cell(depth)} | "
                     f"{_percent(depth['vehicle_share'])} |")
    return "\n".join(lines)


def _gyro_claims(gyro: list, gyro_campaigns: list) -> list:
    """(claim, measured, verdict) rows of item 4: aided against the EKF, mission by mission."""
    by = {(s["scenario"], s["aided"]): s for s in gyro}
    rows = []
    calm_off, calm_on = by.get(("autonomous", False)), by.get(("autonomous", True))
    if calm_off and calm_on:
        rows.append(("The heading estimate is closer to the true heading (autonomous, drifting "
                     "gyro)", f"rms {_number(calm_off['rms'])} -> {_number(calm_on['rms'])} deg; "
                     f"yaw rate {_number(calm_off['rate_rms'])} -> "
                     f"{_number(calm_on['rate_rms'])} deg/s",
                     _verdict(calm_on["rms"] < 0.8 * calm_off["rms"],
                              calm_on["rms"] > 1.2 * calm_off["rms"])))
    for scenario, what in (("fault-compass-noise", "a 5 deg compass noise burst"),
                           ("fault-compass-dropout", "a compass held through a 90 deg turn")):
        off, on = by.get((scenario, False)), by.get((scenario, True))
        if off and on and math.isfinite(off["window_max"]):
            rows.append((f"Under {what} the estimate and the vehicle stay on course",
                         f"estimate error max {_number(off['window_max'])} -> "
                         f"{_number(on['window_max'])} deg; \\|heading - command\\| max "
                         f"{_number(off['window_tracking'])} -> "
                         f"{_number(on['window_tracking'])} deg",
                         _verdict(on["window_max"] < 0.5 * off["window_max"],
                                  on["window_max"] > 1.5 * off["window_max"])))
    if len(gyro_campaigns) == 2:
        before, after = gyro_campaigns[0]["heading"], gyro_campaigns[1]["heading"]
        rows.append(("No fewer late heading steps meet the spec (Monte Carlo, drifting gyro)",
                     f"{_percent(before['step_share'])} -> {_percent(after['step_share'])}"
                     f"{_share_error(after['step_share'], after['steps'])}",
                     _share_verdict(before["step_share"], after["step_share"])))
        over_before, over_after = before["envelope_over_share"], after["envelope_over_share"]
        rows.append(("No more vehicles leave the heading envelope (safety-net limit + 0.5 deg, "
                     "any time in the mission, Monte Carlo)",
                     f"{_percent(over_before)} -> {_percent(over_after)}"
                     f"{_share_error(over_after, gyro_campaigns[1]['runs'])}",
                     _share_verdict(over_before, over_after, lower_is_better=True)))
        depth_before, depth_after = gyro_campaigns[0]["depth"], gyro_campaigns[1]["depth"]
        rows.append(("The depth loop is unaffected (late depth steps in spec, Monte Carlo)",
                     f"{_percent(depth_before['step_share'])} -> "
                     f"{_percent(depth_after['step_share'])}"
                     f"{_share_error(depth_after['step_share'], depth_after['steps'])}",
                     _share_verdict(depth_before["step_share"], depth_after["step_share"])))
    return rows


_REPORT = """# Beyond the thesis: Chapter 7.2's improvements, measured

<!-- generated by `seasquirt beyond`; do not edit by hand -->

Each improvement is an option of the FMUs, off by default in the FMUs (their defaults are the
loop issue 13 left); a scenario turns it on. Every row flies the `autonomous` mission (Section
6.2.2, six-dof plant, 2 ft/s, depth steps at 260, 320, 380, 440 s and a heading step inside
each of the first three depth holds): on the nominal vehicle (seeds {seeds}) and on the
learning study's Monte Carlo vehicles (the first {runs} of `orchestrator/campaigns/learning-*.toml`:
coefficients +-50 %, the thrusters' set-point errors, buoyancy, gauge noise 0-0.05 ft){smoke}.
A depth step counts if it starts after 200 s and meets the spec if the true depth stays within
5 % of the step after at most 5 s per ft, with overshoot <= 5 %. The turn excursion is the
largest |true depth - command| in the {window:g} s after a heading step inside a depth hold
(no depth step or excitation from {margin:g} s before it to the window's end), after 200 s. IAE
per ft: the integral of |true depth - command| over a late step, divided by the step's size;
tracking IAE the same against the reference model the laws follow.

## 1. Pitch in the depth loop (built: `pitch_speed`)

The depth EKF reads the pitch sensor: the kinematic term -u (sin theta - trim) moves the
predicted depth (SeaSquirtEstimator readme, "Pitch in the depth model"). `autonomous` turns it
on with u = 2 ft/s.

{table}

![depth error and pitch around the late turns]({figure})

| claim | measured | verdict |
|---|---|---|
{claims}

{turn_note}

## 4. The yaw-rate gyro in the heading estimator (built: `gyro_noise`)

A model-free filter integrates the gyro less its bias, estimated on line, and corrects with the
compass, whose weight follows its noise; a bursting or held compass is suspect, corrects nothing
and teaches the identification nothing (SeaSquirtEstimator readme, "Gyro-aided heading"). The
plant's gyro is given errors to estimate ({gyro_plant}); the aided rows set {gyro_on}. Off by
default (the `autonomous` plant's gyro is ideal); on in `fault-compass-dropout`. Nominal rows:
medians of seeds {seeds} (steps: totals); the compass-noise window is the 60-80 s burst, the
dropout's 108-133 s (held 108-123 s, the 90 deg turn at 110 s: the largest |heading - command|
is the step's own 90 deg when the turn is flown).

{gyro_table}

| claim | measured | verdict |
|---|---|---|
{gyro_claims}

The gyro makes the estimate better and the loop fault-tolerant; on a calm compass it does not
make the flight better. The laws were designed on the identified model, whose rate is the
model's, and now feed back the gyro's; on the Monte Carlo vehicles the early, still-learning
heading steps overshoot a little more (median of the vehicles' largest overshoot 9.1 -> 9.9 %,
mean settling 4.29 -> 4.43 s; measured from the campaign tables), which is where the envelope
is left. So the option stays off by default: turn it on where the compass can burst or stick.

## 2. Turn-induced depth transients (built: `mixing_priority`, `pitch_rate_feedback`)

Where does the coupling matter? The nominal vehicle (seeds {seeds}) flies the whole
`autonomous` mission at one speed (forward thrust {cruise_drag:g} u^2 lbf per thruster, eq.
6.2.3; the pitch term told u), and at 2 ft/s with the Monte Carlo set's strongest couplings,
+50 % on the calibrated Munk moment M_uw or on the sway-yaw moment N_uv. Its late turns are the
heading steps of 60 and 90 deg inside the depth holds; a 1 ft step's band is 0.05 ft, a 2 ft
step's 0.1 ft.

{conditions_table}

{conditions_note}

**Why 3 ft/s, and what removes it.** The vehicle's steady flight, open loop (thrusters
calibrated, `autonomous`'s buoyancy; then 1 lbf more vertical thrust, {trim_settle:g} s each):

{trim_table}

Each horizontal thruster carries {cruise_drag:g} u^2 lbf, 3.78 lbf at 3 ft/s, and a full turn
asks for Delta T = 5 lbf. The thesis's mixing gives the heading priority (Section 6.2.1: the
speed offset yields), so in a turn at 3 ft/s the forward thrust drops to 2.5 lbf per
thruster. The vehicle slows (the lowest surge speed below), and its pitch swings: the thrust
line sits 0.091 ft above the c.d., and that thrust trims the vehicle nose down, the more so at
speed (the table). At -u sin theta the pitch moves the depth at once. Up to 2.4 ft/s
({cruise_drag:g} u^2 <= 5 - 2.5 lbf) a full turn's Delta T fits beside the forward thrust and
nothing yields. So at the top of the flight range the coupling sits in the actuator
allocation, and the multivariable answer built here goes there instead of into a feedforward.
`mixing_priority = "speed"` (heading controller) keeps the forward offset and limits Delta T to
what fits beside it, at least `turn_reserve` = 1 lbf per thruster (controller readme,
"Mixing"). Turning slower is within the spec, which gives a 90 deg step 25 s.

The depth loop at 3 ft/s then still misses most of its 1 ft steps, settling a little late.
The state oracle bounds what is left: fed the true depth and depth rate, the loop meets the
spec. The laws feed back the EKF's heave rate w, which leaves out the pitch's part, and at
3 ft/s a thrust step's pitch undoes a larger share of its heave (the table's last two
columns). `pitch_rate_feedback` = 1 (depth estimator) adds the pitch term's rate
-u (sin theta - trim) to the rate the laws see (SeaSquirtEstimator readme, "Pitch in the depth
model"). At 1 and 2 ft/s the same term costs steps (the last rows below), so
`pitch_feedback_speed` applies it only from a told speed up: 2.5 ft/s in item 5's
`{speed_improved}` row.

Nominal rows: totals over seeds {seeds}. Monte Carlo rows: the learning study's first {runs}
vehicles on `autonomous-fast` (600 s, campaigns `learning-fast*`).

{fast_table}

| claim | measured | verdict |
|---|---|---|
{fast_claims}

Both options stay off by default, so the thesis's loop is unchanged. For missions above
about 2.5 ft/s, turn on `mixing_priority = "speed"` and the pitch rate, gated by speed.

## 3. Thruster dynamics in the model (built: `thrust_time_constant_initial`, `identify_thrust_lag`)

The plant's thrusters are given a first-order lag tau (`plant.thrust_time_constant`; the
`autonomous` plant has none). Told a tau, the EKF carries the lagged thrust as a state and
moves the vehicle by each interval's mean thrust, and the pole-placement laws place a third
pole at the lag's own (SeaSquirtEstimator readme, "Thruster lag"; PolePlacementController
readme). With `identify_thrust_lag` the estimator fits tau on line from a guess, by the output
error of the depth (heading) over the 3 s after thrust changes. Nominal rows: totals over
seeds {seeds}; Monte Carlo rows: the learning vehicles with a {lag_tau:g} s lag on every thruster.

{lag_table}

| claim | measured | verdict |
|---|---|---|
{lag_claims}

Knowing the lag is worth most of what the lag costs; fitting it on line is not, except where
the lag dominates the response. {lag_note}
The fit is not at fault: on a plant that eq. 2.2.2 describes, it finds 0.3-1 s lags within
15 % from the same guess (tests/unit/test_thrust_lag.py). On the six-dof vehicle two things
defeat it. A thrust lag and the heave (yaw) pole are two first-order lags in series, whose
input-output response is the same whichever comes first, so the depth alone cannot tell a
slow thruster on a quick vehicle from the reverse; and the vehicle's own unmodelled dynamics
(pitch and heave coupling, sway and yaw) look like a lag of about half a second even when the
thrusters have none. The fitted model is then a worse design model than the thesis's. Section
7.2's claim needs what the thesis names as the alternative: a measurement of the thrust (the
propeller's rpm), or the lag from a bench test, which is what the `known` rows are.
So both options stay off by default; turn on `thrust_time_constant_initial` with a measured
tau.

## 5. Speed as a scheduled variable (built: `speed_schedule`)

`autonomous-speeds` flies `autonomous`'s schedule four times, at 2, 1, 3 and 2 ft/s (forward
thrust {cruise_drag:g} u^2 lbf per thruster, 480 s each), with the mission's forward thrust
wired to both estimators (`speed_command`). Told the speed, `pitch` gives the depth model's
pitch term the told u; `relearn` also resets the parameters' covariance and adapts for the
hold time whenever u moves by more than 0.25 ft/s; `recall` does that from the estimates it
last learned at the new speed (SeaSquirtEstimator readme, "Speed as a scheduled variable").
Late steps: those starting 200 s or more into their segment. Totals over seeds {seeds}.

{speed_table}

| claim | measured | verdict |
|---|---|---|
{speed_claims}

{speed_note} At 3 ft/s no `speed_schedule` mode meets the spec, as the loop did not at a
constant 3 ft/s with the thesis's mixing (item 2). Item 2's two options are for that speed:
the `{speed_improved}` row adds speed priority in the mixing and the pitch rate fed back from
a told 2.5 ft/s up.

On the learning study's first {runs} Monte Carlo vehicles (campaigns `learning-speeds-off` and
`learning-speeds-recall`: `learning-pp`'s draws flown on `autonomous-speeds`, each segment
judged with its own late rule), per segment the late depth steps in spec and the vehicles
meeting every one of them. (`learning-speeds-improved` adds item 2's options to `recall`; it
is not in this report yet: item 2's Monte Carlo rows at a constant 3 ft/s are.)

{speed_campaign_table}

| claim | measured | verdict |
|---|---|---|
{speed_campaign_claims}

Regenerate: `seasquirt beyond --runs N --workers 2` (the Monte Carlo rows resume the learning
study's campaigns in `results/learning/`).
"""


def _lag_cell(summary: dict) -> str:
    if summary["mode"] == "ignored":
        return "ignored" if summary["time_constant"] > 0.0 else "-"
    if summary["mode"] == "known":
        return f"known ({summary['time_constant']:g} s)"
    return f"identified from {LAG_GUESS:g} s"


def _lag_tables(lags: list, lag_campaigns: list) -> str:
    lines = ["| loop | plant's lag [s] | the loop's lag | late depth steps in spec | late "
             "heading steps in spec | IAE per ft, mean settling [s] | lag held at the end, "
             "depth / heading [s] | delivered thrust std [lbf] |",
             "|---|---|---|---|---|---|---|---|"]
    for summary in lags:
        fitted = (f"{_number(summary['fitted_depth'])} / {_number(summary['fitted_heading'])}"
                  if summary["mode"] == "identified" else "-")
        lines.append(f"| {summary['loop']} | {summary['time_constant']:g} | "
                     f"{_lag_cell(summary)} | {summary['depth_met']}/{summary['depth_steps']} | "
                     f"{summary['heading_met']}/{summary['heading_steps']} | "
                     f"{_number(summary['iae'])}, {_number(summary['settling'])} | {fitted} | "
                     f"{_number(summary['delivered'])} |")
    lines += ["", "| Monte Carlo | late depth steps in spec | vehicles: every depth step | late "
              "heading steps in spec | vehicles: every heading step | thrust std held / "
              "delivered [lbf] |", "|---|---|---|---|---|---|"]
    for row in lag_campaigns:
        depth, heading = row["depth"], row["heading"]
        lines.append(f"| {row['label']} | {_steps_cell(depth)} | "
                     f"{_percent(depth['vehicle_share'])} of {row['runs']} | "
                     f"{_steps_cell(heading)} | {_percent(heading['vehicle_share'])} | "
                     f"{_number(row['thrust_held_std_median'])} / "
                     f"{_number(row['thrust_actual_std_median'])} |")
    return "\n".join(lines)


def _find_lag(lags: list, loop: str, time_constant: float, mode: str):
    for summary in lags:
        if (summary["loop"], summary["time_constant"], summary["mode"]) == \
                (loop, time_constant, mode):
            return summary
    return None


def _lag_claims(lags: list, lag_campaigns: list) -> list:
    """(claim, measured, verdict) rows of item 3 at the campaigns' lag."""
    improved = LAG_SCENARIOS[1][0]
    tau = LAG_CAMPAIGN_TIME_CONSTANT
    free, ignored, known, fitted = (_find_lag(lags, improved, t, m) for t, m in (
        (0.0, "ignored"), (tau, "ignored"), (tau, "known"), (tau, "identified")))
    claims = []

    def steps(summary):
        return f"{summary['depth_met']}/{summary['depth_steps']}"

    if None not in (free, ignored, known, fitted):
        claims.append((f"A {tau:g} s lag the loop ignores costs late depth steps (nominal)",
                       f"{steps(free)} without a lag -> {steps(ignored)}",
                       _verdict(ignored["depth_met"] < free["depth_met"],
                                ignored["depth_met"] > free["depth_met"])))
        claims.append(("Told the lag (a bench test's tau), the loop gains it back (nominal)",
                       f"{steps(ignored)} -> {steps(known)}",
                       _verdict(known["depth_met"] > ignored["depth_met"],
                                known["depth_met"] < ignored["depth_met"])))
        claims.append(("Fitted on line from a one-sample guess, the loop gains with less a "
                       "priori knowledge (Section 7.2), nominal",
                       f"{steps(ignored)} -> {steps(fitted)}",
                       _verdict(fitted["depth_met"] > ignored["depth_met"],
                                fitted["depth_met"] < ignored["depth_met"])))
        close = all(abs(fitted[f"fitted_{c}"] - tau) <= 0.2 * tau for c in ("depth", "heading"))
        claims.append(("The fit finds the plant's lag (nominal, median of the seeds)",
                       f"depth {_number(fitted['fitted_depth'])} s, heading "
                       f"{_number(fitted['fitted_heading'])} s; truth {tau:g} s",
                       "yes" if close else "no"))
    if len(lag_campaigns) == len(LAG_ROWS):
        shares = [row["depth"]["step_share"] for row in lag_campaigns]
        vehicles = [row["depth"]["vehicle_share"] for row in lag_campaigns]
        runs = lag_campaigns[2]["runs"]
        claims.append(("Told the lag, more late depth steps meet 5 s / 5 % (Monte Carlo)",
                       f"{_percent(shares[1])} -> {_percent(shares[2])}"
                       f"{_share_error(shares[2], 4 * runs)} (no lag {_percent(shares[0])})",
                       _share_verdict(shares[1], shares[2])))
        claims.append(("Told the lag, more vehicles meet it on every depth step (Monte Carlo)",
                       f"{_percent(vehicles[1])} -> {_percent(vehicles[2])}"
                       f"{_share_error(vehicles[2], runs)} (no lag {_percent(vehicles[0])})",
                       _share_verdict(vehicles[1], vehicles[2])))
        claims.append(("Fitted on line, more late depth steps meet 5 s / 5 % (Monte Carlo)",
                       f"{_percent(shares[1])} -> {_percent(shares[3])}"
                       f"{_share_error(shares[3], 4 * runs)}",
                       _share_verdict(shares[1], shares[3])))
    return claims


def _lag_note(lags: list) -> str:
    """Fitted against ignored at each lag, and what the fit holds without one, from the rows."""
    improved = LAG_SCENARIOS[1][0]
    pairs = [(tau, _find_lag(lags, improved, tau, "ignored"),
              _find_lag(lags, improved, tau, "identified")) for tau in LAG_TIME_CONSTANTS]
    compared = ", ".join(f"{tau:g} s: {ignored['depth_met']} -> {fitted['depth_met']}"
                         for tau, ignored, fitted in pairs if ignored and fitted)
    free = _find_lag(lags, improved, 0.0, "identified")
    text = (f"Late depth steps in spec (of 20), the lag ignored -> fitted: {compared}."
            if compared else "")
    if free is not None:
        text += (f" On the nominal vehicle with no lag at all the fit holds "
                 f"{_number(free['fitted_depth'])} s (depth) and "
                 f"{_number(free['fitted_heading'])} s (heading), and the loop meets "
                 f"{free['depth_met']} of its {free['depth_steps']} late depth steps.")
    return text.strip()


def _speed_table(speeds: list) -> str:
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


def _speed_campaign_table(speed_campaigns: list) -> str:
    """The Monte Carlo rows of item 5: per segment, late depth steps in spec and the
    vehicles meeting every one of them."""
    rows = [row for row in speed_campaigns if row.get("segments")]
    if not rows:
        return "Not measured."
    speeds = segment_speeds()
    lines = [f"| Monte Carlo, {rows[0]['runs']} vehicles | " + " | ".join(
                 f"segment {k + 1}: {speed:.3g} ft/s, depth steps / vehicles"
                 for k, speed in enumerate(speeds)) + " | heading steps, all segments "
             "| failed runs |", "|---|" + "---|" * (len(speeds) + 2)]
    for row in rows:
        cells = [f"{_steps_cell(segment['depth'])} / {_percent(segment['depth']['vehicle_share'])}"
                 for segment in row["segments"]]
        met = sum(segment["heading"]["steps_in_spec"] for segment in row["segments"])
        steps = sum(segment["heading"]["steps"] for segment in row["segments"])
        lines.append(f"| {row['label']} | " + " | ".join(cells)
                     + f" | {met}/{steps} | {row['failed']} |")
    return "\n".join(lines)


def _speed_campaign_claims(speed_campaigns: list) -> list:
    """(claim, measured, verdict) rows of item 5 on the Monte Carlo vehicles, per segment
    after the first: `recall` against `off`, step shares moving by more than SHARE_MARGIN."""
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
                       f"{_percent(before['step_share'])} -> {_percent(after['step_share'])}"
                       f"{_share_error(after['step_share'], after['steps'])}; vehicles meeting "
                       f"every one {_percent(before['vehicle_share'])} -> "
                       f"{_percent(after['vehicle_share'])}",
                       _share_verdict(before["step_share"], after["step_share"])))
    return claims


def _speed_claims(speeds: list) -> list:
    """(claim, measured, verdict) rows of item 5, segment by segment."""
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
                       _verdict(met("recall", k) > met("off", k),
                                met("recall", k) < met("off", k))))
    total = {mode: sum(s["depth_met"] for s in by_mode[mode]) for mode in SPEED_MODES}
    claims.append(("Re-learning adds to the pitch term told the speed (all segments)",
                   f"{total['pitch']} -> {total['relearn']} (`recall` {total['recall']})",
                   _verdict(total["relearn"] > total["pitch"],
                            total["relearn"] < total["pitch"])))
    if SPEED_IMPROVED in by_mode:
        for k, speed in enumerate(speeds_of[1:], start=1):
            claims.append((f"With item 2's options (`{SPEED_IMPROVED}`), the loop meets more "
                           f"late depth steps in segment {k + 1} ({speed:.3g} ft/s)",
                           f"{cell('recall', k)} -> {cell(SPEED_IMPROVED, k)}",
                           _verdict(met(SPEED_IMPROVED, k) > met("recall", k),
                                    met(SPEED_IMPROVED, k) < met("recall", k))))
    return claims


def _speed_note(speeds: list, conditions: list) -> str:
    """The 1 ft/s segment against the mission flown at 1 ft/s throughout (item 2)."""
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
            f"{constant['steps']} late depth steps (item 2's table); arriving there from 2 ft/s "
            f"with the 2 ft/s model it meets {off['depth_met']} of {off['depth_steps']}, and "
            f"with only the pitch term told the speed {pitch['depth_met']}: that term is "
            "-u sin theta, so a u left at 2 ft/s doubles it.")


def _trim_table(trims: list) -> str:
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


def _fast_table(fast: list, fast_campaigns: list) -> str:
    """Item 2's 3 ft/s rows (and the pitch rate at the slower speeds), then the Monte Carlo."""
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
                     f"{_number(_mean(turns))} / {_number(max(turns) if turns else math.nan)} | "
                     f"{_number(case['slowest'])} |")
    if fast_campaigns:
        lines += ["", f"| Monte Carlo at 3 ft/s, {fast_campaigns[0]['runs']} vehicles | late "
                  "depth steps in spec | vehicles: every depth step | late heading steps in "
                  "spec | vehicles: every heading step | failed runs |",
                  "|---|---|---|---|---|---|"]
        for row in fast_campaigns:
            depth, heading = row["depth"], row["heading"]
            lines.append(f"| {row['label']} | {_steps_cell(depth)} | "
                         f"{_percent(depth['vehicle_share'])} | {_steps_cell(heading)} | "
                         f"{_percent(heading['vehicle_share'])} | {row['failed']} |")
    return "\n".join(lines)


def _find_fast(fast: list, speed: float, mixing: str, rate: str):
    """The case of :func:`fast_cases` at ``speed`` whose mixing starts so, with that rate."""
    return next((c for c in fast if c["speed"] == speed and c["mixing"].startswith(mixing)
                 and c["rate"] == rate), None)


def _fast_claims(fast: list, fast_campaigns: list) -> list:
    """(claim, measured, verdict) rows of item 2's options."""
    claims = []
    thesis, speed_w, both = (_find_fast(fast, FAST_SPEED, mixing, rate) for mixing, rate in
                             (("heading", "w (`autonomous-fast`)"), ("speed", "w"),
                              ("speed", "w + pitch rate")))
    if thesis and speed_w and both:
        turn = [_mean(c["excursions"]) for c in (thesis, speed_w)]
        claims.append(("At 3 ft/s, speed priority in the mixing takes the turn out of the depth "
                       "(mean turn excursion, nominal)",
                       f"{_number(turn[0])} -> {_number(turn[1])} ft; lowest surge speed "
                       f"{_number(thesis['slowest'])} -> {_number(speed_w['slowest'])} ft/s",
                       _verdict(turn[1] < 0.5 * turn[0], turn[1] > turn[0])))
        claims.append(("Speed priority keeps the heading steps in spec (slower turns, 3 ft/s)",
                       f"{thesis['heading_met']}/{thesis['heading_steps']} -> "
                       f"{speed_w['heading_met']}/{speed_w['heading_steps']}",
                       _verdict(speed_w["heading_met"] >= thesis["heading_met"],
                                speed_w["heading_met"] < thesis["heading_met"])))
        claims.append(("At 3 ft/s the loop meets the depth spec after learning: speed priority, "
                       "then the pitch rate fed back (nominal)",
                       f"{thesis['depth_met']}/{thesis['depth_steps']} -> "
                       f"{speed_w['depth_met']}/{speed_w['depth_steps']} -> "
                       f"{both['depth_met']}/{both['depth_steps']}",
                       _verdict(both["depth_met"] > speed_w["depth_met"] > thesis["depth_met"],
                                both["depth_met"] < thesis["depth_met"])))
    by_name = {row["spec"]: row for row in fast_campaigns}
    names = [name for _, name in FAST_ROWS]
    if all(name in by_name for name in names):
        shares = [by_name[name]["depth"]["step_share"] for name in names]
        claims.append(("The same on the Monte Carlo vehicles at 3 ft/s (late depth steps in "
                       "spec)", " -> ".join(_percent(share) for share in shares)
                       + _share_error(shares[-1], by_name[names[-1]]["depth"]["steps"]),
                       _share_verdict(shares[0], shares[-1])))
    for speed in SLOW_PITCH_RATE_SPEEDS:
        without, fed = (_find_fast(fast, speed, "heading", rate) for rate in
                        ("w", "w + pitch rate"))
        if without and fed:
            claims.append((f"The pitch rate fed back helps at {speed:g} ft/s too (nominal)",
                           f"{without['depth_met']}/{without['depth_steps']} -> "
                           f"{fed['depth_met']}/{fed['depth_steps']}",
                           _verdict(fed["depth_met"] > without["depth_met"],
                                    fed["depth_met"] < without["depth_met"])))
    return claims


def _conditions_table(conditions: list) -> str:
    lines = ["| condition | turns | turn excursion mean / max [ft] | before the turn, mean [ft] "
             "| turns beyond 0.05 / 0.1 ft | late depth steps in spec |",
             "|---|---|---|---|---|---|"]
    for c in conditions:
        turns = [excursion for excursion, _ in c["excursions"]]
        before = [baseline for _, baseline in c["excursions"]]
        beyond = [sum(e > limit for e in turns) for limit in (0.05, 0.1)]
        lines.append(f"| {c['label']} | {len(turns)} | {_number(_mean(turns))} / "
                     f"{_number(max(turns) if turns else math.nan)} | {_number(_mean(before))} | "
                     f"{beyond[0]} / {beyond[1]} | {c['in_spec']}/{c['steps']} |")
    return "\n".join(lines)


def _conditions_note(conditions: list) -> str:
    """Where the turn adds most to the hold's own wander, from the measured conditions."""
    added = [(_mean([e for e, _ in c["excursions"]]) - _mean([b for _, b in c["excursions"]]),
              c) for c in conditions if c["excursions"]]
    if not added:
        return "No late turn was measured."
    worst_added, worst = max(added, key=lambda pair: pair[0])
    others = [value for value, c in added if c is not worst]
    turns = [e for e, _ in worst["excursions"]]
    spread = (f"{_number(min(others))} to {_number(max(others))}" if others else "-")
    return (f"A turn adds most to the hold's own wander at {worst['label']}: "
            f"{_number(worst_added)} ft on average (the others: {spread} ft), "
            f"{sum(e > 0.1 for e in turns)} of its {len(turns)} turns leave a 2 ft step's band, "
            f"and {worst['in_spec']} of its {worst['steps']} late depth steps meet the spec "
            f"({worst['calm_in_spec']} of the {worst['calm_steps']} whose hold has no turn). "
            "That is where the heading loop's coupling to the depth has its case; "
            "elsewhere a turn moves the depth about as much as the hold does without one."
            + (" Taking the turn out alone would not restore the spec there: the steps "
               "without a turn miss it too, so the depth loop itself flies that condition "
               "worse (below: both, and what removes them)."
               if worst["calm_in_spec"] < worst["calm_steps"] else ""))


def _claim_rows(claims) -> str:
    """The markdown rows of a claims table from (claim, measured, verdict)."""
    return "\n".join(f"| {claim} | {measured} | {verdict} |" for claim, measured, verdict in claims)


def write_report(nominal: list, campaigns: list, docs: Path, runs: int,
                 stop_time: float | None = None, seeds=NOMINAL_SEEDS, gyro=(),
                 gyro_campaigns=(), conditions=(), lags=(), lag_campaigns=(),
                 speeds=(), speed_campaigns=(), fast=(), fast_campaigns=(),
                 trims=()) -> Path:
    """Write ``docs/beyond.md`` and its figure from :func:`nominal_summary` and campaign rows."""
    from .results import atomic_write_text
    docs = Path(docs)
    figure = plot_turns(nominal, docs / "figures" / FIGURE_FILE)
    claims = _claim_rows(_claims(nominal, campaigns))
    smoke = (f"; the stop time cut to {stop_time:g} s (a smoke test)"
             if stop_time is not None else "")
    text = _REPORT.format(turn_note=_turn_note(nominal), seeds=", ".join(map(str, seeds)),
                          runs=runs, smoke=smoke,
                          window=TURN_WINDOW, margin=HOLD_MARGIN,
                          table=_tables(nominal, campaigns),
                          figure=os.path.relpath(figure, docs), claims=claims,
                          gyro_plant=", ".join(f"`{o}`" for o in GYRO_PLANT),
                          gyro_on=", ".join(f"`{o}`" for o in GYRO_ON),
                          gyro_table=_gyro_tables(list(gyro), list(gyro_campaigns)),
                          gyro_claims=_claim_rows(_gyro_claims(list(gyro),
                                                               list(gyro_campaigns))),
                          cruise_drag=CRUISE_DRAG,
                          conditions_table=_conditions_table(list(conditions)),
                          conditions_note=_conditions_note(list(conditions)),
                          speed_improved=SPEED_IMPROVED, trim_settle=TRIM_SETTLE,
                          trim_table=_trim_table(list(trims)),
                          fast_table=_fast_table(list(fast), list(fast_campaigns)),
                          fast_claims=_claim_rows(_fast_claims(list(fast), list(fast_campaigns))),
                          lag_tau=LAG_CAMPAIGN_TIME_CONSTANT,
                          lag_table=_lag_tables(list(lags), list(lag_campaigns)),
                          lag_claims=_claim_rows(_lag_claims(list(lags), list(lag_campaigns))),
                          lag_note=_lag_note(list(lags)),
                          speed_table=_speed_table(list(speeds)),
                          speed_note=_speed_note(list(speeds), list(conditions)),
                          speed_claims=_claim_rows(_speed_claims(list(speeds))),
                          speed_campaign_table=_speed_campaign_table(list(speed_campaigns)),
                          speed_campaign_claims=_claim_rows(
                              _speed_campaign_claims(list(speed_campaigns))))
    path = docs / REPORT_FILE
    atomic_write_text(path, text)
    return path


def _summaries(jobs, workers: int) -> list:
    """The results of ``jobs``, (function, arguments, keywords), in order: in ``workers``
    processes of their own when > 1 (each loads its FMUs itself), else here.

    Every flight is seeded, so where it runs does not change its result.
    """
    if workers <= 1 or len(jobs) <= 1:
        return [function(*arguments, **keywords) for function, arguments, keywords in jobs]
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(function, *arguments, **keywords)
                   for function, arguments, keywords in jobs]
        return [future.result() for future in futures]


def run_beyond(runs: int = DEFAULT_RUNS, out: Path = DEFAULT_OUT, docs: Path = DEFAULT_DOCS,
               workers: int = 2, client=None, fmu_dir: Path | None = None,
               stop_time: float | None = None, progress: bool = True, stream=None,
               seeds=NOMINAL_SEEDS, run_timeout: float = DEFAULT_RUN_TIMEOUT) -> Path:
    """Fly :data:`LOOPS` on the nominal vehicle and the Monte Carlo vehicles; write the report.

    The arguments are :func:`seasquirt.learning.run_learning`'s (``runs``: the
    Monte Carlo vehicles per loop), and ``seeds``, the nominal missions' seeds.
    The nominal flights run in ``workers`` processes (:func:`_summaries`), the
    longest (the speed missions) first.
    """
    stream = stream or sys.stderr
    started = wallclock.perf_counter()
    flown = dict(seeds=tuple(seeds), stop_time=stop_time, fmu_dir=fmu_dir)
    sections = {
        "speeds": [(speed_summary, (mode,)) for mode in SPEED_MODES + (SPEED_IMPROVED,)],
        "nominal": [(nominal_summary, (loop,)) for loop in LOOPS],
        "gyro": [(gyro_summary, (scenario, window, aided))
                 for scenario, window in GYRO_MISSIONS for aided in (False, True)],
        "conditions": [(turn_condition_summary, case) for case in TURN_CONDITIONS],
        "lags": [(lag_summary, case) for case in lag_cases()],
        "fast": [(fast_case_summary, case) for case in fast_cases()]}
    jobs = [(function, arguments, flown) for calls in sections.values()
            for function, arguments in calls]
    summaries = iter(_summaries(jobs, workers))
    done = {name: [next(summaries) for _ in calls] for name, calls in sections.items()}
    trims = [trim_at_speed(speed) for speed in TRIM_SPEEDS]
    print(f"beyond: nominal vehicle flown ({wallclock.perf_counter() - started:.0f} s)",
          file=stream, flush=True)
    nominal, gyro, conditions = done["nominal"], done["gyro"], done["conditions"]
    lags, fast, speeds = done["lags"], done["fast"], done["speeds"]
    campaigns = run_rows(ROWS + GYRO_ROWS + LAG_ROWS + FAST_ROWS + SPEED_ROWS, runs=runs,
                         out=out, workers=workers, client=client, fmu_dir=fmu_dir,
                         stop_time=stop_time, progress=progress, stream=stream,
                         run_timeout=run_timeout)
    gyro_end = len(ROWS) + len(GYRO_ROWS)
    lag_end = gyro_end + len(LAG_ROWS)
    fast_end = lag_end + len(FAST_ROWS)
    path = write_report(nominal, campaigns[:len(ROWS)], docs, runs=runs, stop_time=stop_time,
                        seeds=tuple(seeds), gyro=gyro,
                        gyro_campaigns=campaigns[len(ROWS):gyro_end], conditions=conditions,
                        lags=lags, lag_campaigns=campaigns[gyro_end:lag_end], speeds=speeds,
                        speed_campaigns=campaigns[fast_end:], fast=fast,
                        fast_campaigns=campaigns[lag_end:fast_end], trims=trims)
    print(f"wrote {path} ({wallclock.perf_counter() - started:.0f} s)", file=stream)
    return path


def _cmd_beyond(args) -> int:
    if args.seeds < 1:
        print(f"seasquirt: error: --seeds {args.seeds} must be >= 1", file=sys.stderr)
        return 2
    return run_with_client(args, run_beyond, seeds=range(1, args.seeds + 1))


def register(subparsers) -> None:
    """Add ``seasquirt beyond`` to the CLI."""
    parser = subparsers.add_parser(
        "beyond", help="Chapter 7.2's improvements against the thesis's loop: docs/beyond.md")
    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS,
                        help=f"Monte Carlo vehicles per loop (default {DEFAULT_RUNS}); the "
                             "campaigns are the learning study's, shared")
    parser.add_argument("--seeds", type=int, default=len(NOMINAL_SEEDS),
                        help=f"nominal missions, seeds 1..N (default {len(NOMINAL_SEEDS)})")
    add_study_arguments(parser, REPORT_FILE)
    parser.set_defaults(func=_cmd_beyond)
