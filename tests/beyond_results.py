"""A small synthetic result of every section of the beyond study, shaped as `seasquirt
beyond` stores it (:func:`seasquirt.studies.beyond.report.save_results`), for the
renderer's tests, which need no flight; and how those tests read a report."""

from __future__ import annotations

import re

import numpy as np

from seasquirt.studies.beyond.fast import fast_cases
from seasquirt.studies.beyond.lag import lag_cases
from seasquirt.studies.beyond.settings import (FAST_ROWS, GYRO_MISSIONS, GYRO_ROWS, LAG_ROWS,
                                               SPEED_IMPROVED, SPEED_MODES, SPEED_ROWS,
                                               TRIM_SPEEDS, TURN_CONDITIONS, loop_rows, loops)

RUNS = 4  # [vehicles] per Monte Carlo row
SEGMENT_SPEEDS = (2.0, 1.0, 3.0, 2.0)  # [ft/s] autonomous-speeds'


def _channel(generator, steps: int, envelope: bool = False) -> dict:
    met = int(generator.integers(0, steps + 1))
    channel = dict(steps=steps, steps_in_spec=met, step_share=met / steps,
                   vehicle_share=float(generator.integers(0, RUNS + 1)) / RUNS)
    if envelope:
        channel["envelope_over_share"] = float(generator.integers(0, RUNS + 1)) / RUNS
    return channel


def _campaign(generator, label: str, spec: str, segments: int = 0) -> dict:
    row = dict(label=label, spec=spec, runs=RUNS, failed=0,
               depth=_channel(generator, 4 * RUNS), heading=_channel(generator, 4 * RUNS, True),
               thrust_held_std_median=float(generator.uniform(0.5, 1.5)),
               thrust_actual_std_median=float(generator.uniform(0.3, 1.0)))
    if segments:
        row["segments"] = [dict(depth=_channel(generator, 4 * RUNS),
                                heading=_channel(generator, 4 * RUNS)) for _ in range(segments)]
    return row


def _turns(generator, count: int = 4) -> list:
    return [(float(generator.uniform(0.02, 0.2)), float(generator.uniform(0.01, 0.04)))
            for _ in range(count)]


def _steps(generator, prefix: str = "depth", steps: int = 4) -> dict:
    return {f"{prefix}_steps": steps, f"{prefix}_met": int(generator.integers(0, steps + 1))}


def synthetic_results(seed: int = 7) -> dict:
    """Every section with a few rows of made-up numbers, one seed, :data:`RUNS` vehicles."""
    generator = np.random.default_rng(seed)
    time = np.arange(200.0, 250.0, 0.2)  # [s]
    trace = dict(time=time.tolist(), depth_error=(0.05 * np.sin(time / 7.0)).tolist(),
                 pitch=(0.5 * np.cos(time / 5.0)).tolist())
    nominal = [dict(label=loop.label, steps=4, in_spec=int(generator.integers(0, 5)),
                    excursions=_turns(generator), iae=float(generator.uniform(2, 3)),
                    tracking=float(generator.uniform(0.5, 1)), settling=4.5,
                    held=1.2, delivered=0.6, trace=trace) for loop in loops()]
    gyro = [dict(scenario=scenario, aided=aided, rms=float(generator.uniform(0.1, 2)),
                 max=3.0, rate_rms=0.2,
                 window_max=float(generator.uniform(1, 10)) if window else float("nan"),
                 window_tracking=float(generator.uniform(1, 10)) if window else float("nan"),
                 **_steps(generator, "heading"), **_steps(generator))
            for scenario, window in GYRO_MISSIONS for aided in (False, True)]
    conditions = [dict(label=label, excursions=_turns(generator), steps=4,
                       in_spec=int(generator.integers(0, 5)), calm_steps=1,
                       calm_in_spec=int(generator.integers(0, 2)))
                  for label, _, _ in TURN_CONDITIONS]
    trims = [dict(speed=speed, hold=0.18, pitch=-1.0 * speed, rate=0.5, pitch_change=0.7)
             for speed in TRIM_SPEEDS]
    fast = [dict(speed=speed, mixing=mixing, rate=rate, **_steps(generator),
                 **_steps(generator, "heading"),
                 excursions=[e for e, _ in _turns(generator, 2)], slowest=2.5)
            for speed, mixing, rate, _, _ in fast_cases()]
    lags = [dict(loop=loop, time_constant=tau, mode=mode, **_steps(generator),
                 **_steps(generator, "heading"), iae=2.5, settling=5.0, delivered=0.5,
                 fitted_depth=0.4 if mode == "identified" else float("nan"),
                 fitted_heading=0.6 if mode == "identified" else float("nan"))
            for loop, _, tau, mode in lag_cases()]
    speeds = [dict(mode=mode, segments=[dict(speed=speed, **_steps(generator),
                                             **_steps(generator, "heading"))
                                        for speed in SEGMENT_SPEEDS])
              for mode in SPEED_MODES + (SPEED_IMPROVED,)]

    def rows(group, segments=0):
        return [_campaign(generator, label, spec, segments) for label, spec in group]
    return dict(runs=RUNS, stop_time=None, seeds=[1], nominal=nominal,
                campaigns=rows(loop_rows()), gyro=gyro, gyro_campaigns=rows(GYRO_ROWS),
                conditions=conditions, trims=trims, fast=fast, fast_campaigns=rows(FAST_ROWS),
                lags=lags, lag_campaigns=rows(LAG_ROWS), speeds=speeds,
                speed_campaigns=rows(SPEED_ROWS, segments=len(SEGMENT_SPEEDS)))


def report_sections(report: str) -> dict:
    """Heading -> the section's text, for every `## ` heading of a report."""
    parts = re.split(r"^## (.+)$", report, flags=re.MULTILINE)
    return dict(zip(parts[1::2], parts[2::2]))


def claim_table_rows(text: str) -> list:
    """The rows of the claims tables in ``text``: (claim, measured, verdict)."""
    rows, inside = [], False
    for line in text.splitlines():
        if line.startswith("| claim | measured | verdict |"):
            inside = True
        elif inside and line.startswith("|") and not line.startswith("|---"):
            rows.append(tuple(cell.strip() for cell in line.strip("|").split(" | ")))
        elif not line.startswith("|"):
            inside = False
    return rows
