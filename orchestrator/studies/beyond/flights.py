"""One nominal flight of the beyond study and the measures every section takes of it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...metrics import (CHANNELS, LATE_START, SPEC_UNITS, channel_metrics, spec_compliance,
                        turn_coupling)
from ...scenario import apply_overrides, load_scenario
from .settings import HOLD_MARGIN, TURN_WINDOW

__all__ = ["fly", "compliance", "late_step_metrics", "turn_excursions", "mean",
           "mean_excursion", "late_std"]


def fly(scenario: str, overrides, seed: int, stop_time: float | None, fmu_dir: Path | None):
    """The result of ``scenario`` with ``overrides`` at ``seed`` (its own stop time if None)."""
    from ...run import run_scenario
    flown = apply_overrides(load_scenario(scenario), list(overrides)).with_experiment(
        seed=seed, **({} if stop_time is None else {"stop_time": stop_time}))
    return run_scenario(flown, out_dir=None, fmu_dir=fmu_dir, plot=False).result


def compliance(result, channel: str):
    """:func:`seasquirt.metrics.spec_compliance` of one standard channel's true output,
    the steps from LATE_START on (a segmented mission: :func:`segment_compliance`)."""
    output, command, _, _ = CHANNELS[channel]
    return spec_compliance(result.time, result[output], result[command],
                           angle=channel == "heading", unit=SPEC_UNITS[channel])


def late_step_metrics(result, steps_in_spec) -> list:
    """(IAE, tracking IAE, each per ft of step, settling time [s] or nan) of the late
    depth steps ``steps_in_spec`` (a :func:`compliance`) counts."""
    late_starts = set(steps_in_spec.starts)
    return [(step.iae / abs(step.size), step.tracking_iae / abs(step.size),
             step.settling_time if step.settling_time is not None else math.nan)
            for step in channel_metrics(result, "depth") if step.start in late_starts]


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


def late_std(result, name: str) -> float:
    """The standard deviation of ``name`` from LATE_START on."""
    late = result.time >= LATE_START
    return float(np.std(result[name][late]))


def mean(values) -> float:
    """The mean, nan for no values."""
    return float(np.mean(values)) if len(values) else math.nan


def mean_excursion(summary: dict, part: int = 0) -> float:
    """The mean turn excursion (``part`` 0) or the mean before the turn (1) of a summary."""
    return mean([turn[part] for turn in summary["excursions"]])
