"""What a campaign reports: each run's row of metrics, and the summary figure.

Every row carries, besides the step metrics, the learning study's columns
(:data:`seasquirt.metrics.LEARNING_COLUMNS`): per channel the command steps
after 200 s, how many meet Section 3.2's specification on the true output, and
whether all do, the learned-by time, the safety-net envelope exceedance; the
depth thrust's standard deviation after 200 s, and the delivered thrust's in the
holds after 200 s (10 s after each depth command change left out); the final
depth c and forward set-point error.

The columns are fixed (:data:`METRIC_COLUMNS`), so a table's header is written
before the first run finishes and its rows never change shape.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..metrics import LEARNING_COLUMNS, SAFETY_NET_LIMITS, learning_metrics
from ..scenario import Scenario
from .spec import CampaignSpec

__all__ = ["METRIC_COLUMNS", "HASH_PREFIX", "run_metrics", "safety_net_limits", "plot_summary",
           "float_column"]

# Per-run scalar metrics, in table order. A fixed list, so the header can be
# written before the first run finishes and rows never change shape.
_CHANNEL_METRICS = ("steps", "settled_share", "mean_settling_time", "max_overshoot_percent",
                    "mean_abs_steady_state_error", "iae", "mean_output_variance",
                    "mean_control_variance")
_SUPERVISOR_METRICS = ("buoyancy_identifications", "adapting_share", "exciting_share",
                       "safety_net_active_share")
METRIC_COLUMNS = tuple(
    [f"{channel}.{m}" for channel in ("depth", "heading") for m in _CHANNEL_METRICS]
    + [f"estimator_{channel}.{m}" for channel in ("depth", "heading") for m in _SUPERVISOR_METRICS]
    + list(LEARNING_COLUMNS)
    + ["non_finite_values", "steps_completed", "wall_time_s", "real_time_factor"])
# Column fmu_sha256.<component>: the SHA-256 of the component's FMU file, after
# the metrics (seasquirt.campaign.task.hash_columns).
HASH_PREFIX = "fmu_sha256."



def safety_net_limits(scenario: Scenario) -> dict:
    """{channel: envelope half-width} of the scenario's estimators (their defaults if unset)."""
    limits = dict(SAFETY_NET_LIMITS)
    for channel in limits:
        component = scenario.components.get(f"estimator_{channel}")
        value = component.parameters.get("safety_net_limit", -1.0) if component else -1.0
        if isinstance(value, (int, float)) and value > 0:
            limits[channel] = float(value)
    return limits


def run_metrics(summary: dict, result=None, limits: dict | None = None) -> dict:
    """The fixed scalar columns of :data:`METRIC_COLUMNS` from a run summary.

    Parameters
    ----------
    summary : dict
        The run's summary (``run_scenario(...).summary``).
    result : Result, optional
        The recorded run, for the learning columns
        (:func:`seasquirt.metrics.learning_metrics`); NaN without it.
    limits : dict, optional
        {channel: safety-net envelope half-width}, see :func:`safety_net_limits`.

    Returns
    -------
    dict
        Every column of :data:`METRIC_COLUMNS`, in order.
    """
    metrics = summary.get("metrics", {}) or {}
    row = {column: math.nan for column in METRIC_COLUMNS}
    if result is not None:
        row.update(learning_metrics(result, limits))
    for channel, steps in metrics.get("channels", {}).items():
        if channel not in ("depth", "heading"):
            continue
        settled = [s["settling_time"] for s in steps if s["settling_time"] is not None]
        row[f"{channel}.steps"] = len(steps)
        if steps:
            row[f"{channel}.settled_share"] = len(settled) / len(steps)
            row[f"{channel}.mean_settling_time"] = float(np.mean(settled)) if settled else math.nan
            row[f"{channel}.max_overshoot_percent"] = max(s["overshoot_percent"] for s in steps)
            row[f"{channel}.mean_abs_steady_state_error"] = float(np.mean(
                [abs(s["steady_state_error"]) for s in steps]))
            row[f"{channel}.iae"] = float(sum(s["iae"] for s in steps))
            row[f"{channel}.mean_output_variance"] = float(np.mean(
                [s["output_variance"] for s in steps]))
            row[f"{channel}.mean_control_variance"] = float(np.mean(
                [s["control_variance"] for s in steps]))
    for estimator, entry in metrics.get("supervisors", {}).items():
        for metric in _SUPERVISOR_METRICS:
            column = f"{estimator}.{metric}"
            if column in row and metric in entry:
                row[column] = entry[metric]
    row["non_finite_values"] = metrics.get("non_finite_values", math.nan)
    row["steps_completed"] = summary.get("steps_completed", 0)
    row["wall_time_s"] = summary.get("wall_time_s", math.nan)
    row["real_time_factor"] = summary.get("real_time_factor") or math.nan
    return row


_PLOTTED = {"depth.iae": "ft s", "heading.iae": "deg s", "depth.max_overshoot_percent": "%",
            "heading.max_overshoot_percent": "%", "depth.mean_settling_time": "s",
            "heading.mean_settling_time": "s"}


def float_column(rows, column) -> np.ndarray:
    """One column of a campaign table (:func:`~seasquirt.campaign.runner.read_rows`) as
    floats; an empty or non-numeric cell is NaN."""
    values = []
    for row in rows:
        try:
            values.append(float(row.get(column, "nan")))
        except ValueError:
            values.append(math.nan)
    return np.array(values)


def plot_summary(rows: list, path: Path, spec: CampaignSpec) -> Path:
    """Histograms of the main metrics and the depth IAE against each varied input."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..studies.ceiling import FIT_COLUMNS
    from ..plot import save_png
    varied = [c for c in rows[0] if c not in METRIC_COLUMNS and c not in FIT_COLUMNS
              and c not in ("run", "seed", "error") and not c.startswith(HASH_PREFIX)]
    scatter = varied[:6]
    panels = len(_PLOTTED) + len(scatter)
    columns = 3
    lines = -(-panels // columns)
    figure, axes = plt.subplots(lines, columns, figsize=(12, 3.2 * lines), squeeze=False)
    for ax in axes.flat[panels:]:
        ax.set_visible(False)
    for ax, metric in zip(axes.flat, _PLOTTED):
        values = float_column(rows, metric)
        finite = values[np.isfinite(values)]
        if len(finite):
            ax.hist(finite, bins=min(30, max(5, len(finite) // 3)), color="tab:blue", alpha=0.8)
        ax.set_title(f"{metric} ({len(finite)}/{len(values)} finite)", fontsize=9)
        ax.set_xlabel(f"[{_PLOTTED[metric]}]", fontsize=8)
        ax.set_ylabel("runs", fontsize=8)
    iae = float_column(rows, "depth.iae")
    for ax, column in zip(list(axes.flat)[len(_PLOTTED):], scatter):
        ax.plot(float_column(rows, column), iae, ".", alpha=0.6)
        ax.set_xlabel(column, fontsize=8)
        ax.set_ylabel("depth.iae [ft s]", fontsize=8)
    failed = sum(1 for r in rows if r.get("error"))
    figure.suptitle(f"campaign {spec.name}: {len(rows)} runs, {failed} failed", fontsize=11)
    figure.tight_layout()
    return save_png(figure, path, dpi=90)
