"""The Section 4.1 and 4.2 runs' shared set-up: the thesis's simulation settings and instruments.

Each controller FMU runs in the tethered-base scenario (six-dof, horizontal
thrusters off) with the thesis's simulation settings (:data:`SIMULATION_PLANT`),
random depth steps until :attr:`Timeline.learn_end` and a 5 -> 6 ft comparison
step; :func:`step_segment_metrics` measures that step and the plot functions
draw the figures the studies of :mod:`seasquirt.studies.chapter4` share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .common import first_time_within, plt, random_depth_schedule, schedule_text, segment, variant

__all__ = ["LAWS", "PARAMETERS", "SIMULATION_PLANT", "Timeline", "FULL", "SHORT",
           "comparison_schedule", "learning_scenario", "step_segment_metrics", "final_estimate",
           "plot_thrusts", "plot_estimates", "fbi_time", "convergence_time"]

LAWS = {"PP": "PolePlacementController", "LQG": "LQGController", "SM": "SlidingModeController"}
LEARN_END = 300.0  # [s] random steps until here
STEP_AT = 330.0  # [s] comparison step 5 -> 6 ft
STOP = 370.0  # [s]
PARAMETERS = ("b1", "a1", "a2", "b2", "c")
SIMULATION_PLANT = {"net_buoyancy": 1.0, "vertical_forward_setpoint_error": 0.0,
                    "depth_noise_std": 0.0, "initial_depth": 5.0}


@dataclass(frozen=True)
class Timeline:
    """When the Section 4.2 runs stop learning, take the comparison step and end [s]."""

    learn_end: float
    step_at: float
    stop: float


FULL = Timeline(LEARN_END, STEP_AT, STOP)
SHORT = Timeline(20.0, 30.0, 50.0)  # the smoke runs of StudyContext.sized


def comparison_schedule(seed=4, timeline=FULL):
    rng = np.random.default_rng(seed)
    rows = random_depth_schedule(rng, timeline.learn_end - 10.0, start_depth=5.0)
    rows += [(timeline.learn_end, 5.0, 0.0, 0.0), (timeline.step_at, 6.0, 0.0, 0.0)]
    return schedule_text(rows)


def learning_scenario(law, name, *, stop=STOP, plant=None, estimator=None, raw=False, seed=1,
                      schedule=None, timeline=FULL):
    """tethered-base with controller ``law`` and the thesis's simulation settings."""
    connections = []
    if raw:  # PP fed the measured depth and its first difference (Fig. 4.5d)
        connections = [("plant.depth_measured", "controller_depth.state_estimate"),
                       ("estimator_depth.measurement_rate", "controller_depth.rate_estimate")]
    return variant("tethered-base", name, stop_time=stop, seed=seed,
                   fmus={"controller_depth": LAWS[law]},
                   parameters={"plant": {**SIMULATION_PLANT, **(plant or {})},
                               "estimator_depth": dict(estimator or {}),
                               "mission": {"schedule": schedule or
                                           comparison_schedule(timeline=timeline)}},
                   connections=connections)


def step_segment_metrics(result, t0=STEP_AT, t1=STOP, target=6.0, size=1.0, tail=20.0):
    """Settling, overshoot, output and thrust spread of the step at t0."""
    time = result.time
    mask = segment(time, t0, t1)
    depth = result["plant.depth"][mask]
    thrust = result["plant.thrust_vertical_held"][mask]
    t = time[mask] - t0
    settle = first_time_within(t, depth, target, 0.05 * size)
    overshoot = max(0.0, float(np.max(depth - target))) / size * 100.0
    late = t >= (t1 - t0) - tail
    return dict(settle=settle, overshoot=overshoot,
                depth_std=float(np.std(depth[late] - target)),
                thrust_std=float(np.std(thrust[late])),
                chatter=float(np.mean(np.abs(np.diff(thrust)))))


def final_estimate(result, name):
    """The depth estimator's last estimate of parameter ``name`` (b1, a1, a2, b2, c)."""
    return float(result[f"estimator_depth.{name}"][-1])


def plot_thrusts(context, stem, results, t0, t1, title):
    """One panel per result of the held vertical thrust from ``t0`` to ``t1`` [s], saved as ``stem``.

    Parameters
    ----------
    context : StudyContext
        Where the figure is saved.
    stem : str
        The figure's file stem.
    results : dict
        {panel label: Result}.
    t0, t1 : float
        [s] The time window shown.
    title : str
        The top panel's title.
    """
    figure, axes = plt.subplots(len(results), 1, figsize=(7, 1.6 * len(results) + 0.8),
                                sharex=True, squeeze=False)
    for axis, (label, result) in zip(axes[:, 0], results.items()):
        mask = segment(result.time, t0, t1)
        axis.plot(result.time[mask], result["plant.thrust_vertical_held"][mask], linewidth=0.9)
        axis.set_ylabel(f"{label}\n[lbf]", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(title, fontsize=9)
    context.save_figure(figure, stem)


def plot_estimates(context, stem, results, t1, title, marks=None):
    """The depth estimates of :data:`PARAMETERS` before ``t1`` [s], one panel each, saved as ``stem``.

    Parameters
    ----------
    context, stem, title
        As for :func:`plot_thrusts`.
    results : dict
        {line label: Result}, drawn on every panel.
    t1 : float
        [s] The end of the window shown (from the start).
    marks : dict, optional
        {label: time [s]}: dashed vertical lines on the last panel (None or NaN: none).
    """
    figure, axes = plt.subplots(len(PARAMETERS), 1, figsize=(7, 7), sharex=True)
    for label, result in results.items():
        mask = result.time < t1
        for axis, name in zip(axes, PARAMETERS):
            axis.plot(result.time[mask], result[f"estimator_depth.{name}"][mask],
                      linewidth=1, label=label)
            axis.set_ylabel(name)
    for label, when in (marks or {}).items():
        if when is not None and math.isfinite(when):
            axes[-1].axvline(when, color="0.5", linestyle="--", linewidth=0.8)
            axes[-1].annotate(label, (when, axes[-1].get_ylim()[1]), fontsize=7)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title, fontsize=9)
    context.save_figure(figure, stem)


def fbi_time(result):
    """[s] Time of the depth estimator's first fast buoyancy identification; NaN if none."""
    count = result["estimator_depth.buoyancy_identifications"]
    events = np.flatnonzero(np.diff(count) > 0)
    return float(result.time[events[0] + 1]) if len(events) else math.nan


def convergence_time(result, name, tolerance):
    """Time after which estimate ``name`` stays within tolerance of its final value."""
    series = result[f"estimator_depth.{name}"]
    return first_time_within(result.time, series, series[-1], tolerance)
