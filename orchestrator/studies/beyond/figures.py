"""One figure per improvement of the beyond study, drawn from the sections' summaries.

Each function takes what the section's table shows and writes one PNG; it
returns None (and writes nothing) when the summaries hold nothing to draw,
so a section that measured nothing gets no figure rather than an empty one.
"""

from __future__ import annotations

import math
from pathlib import Path

from .settings import LAG_MODES, LAG_SCENARIOS

__all__ = ["FIGURES", "plot_pitch", "plot_gyro", "plot_turns", "plot_lag", "plot_speeds"]

# section -> (file in DOCS/figures, alt text)
FIGURES = {"pitch": ("beyond-turn.png", "depth error and pitch around the late turns"),
           "gyro": ("beyond-gyro.png", "heading estimate error with and without the gyro"),
           "turns": ("beyond-fast.png", "turn excursions by condition, late depth steps at "
                                        "3 ft/s by option"),
           "lag": ("beyond-lag.png", "late depth steps in spec against the thruster lag"),
           "speeds": ("beyond-speeds.png", "late depth steps in spec per speed segment")}
_DPI = 110


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")  # files only
    import matplotlib.pyplot as plt
    return plt


def _save(figure, path: Path) -> Path:
    from ...plot import save_png
    figure.tight_layout()
    return save_png(figure, Path(path), dpi=_DPI)


def plot_pitch(nominal: list, path: Path) -> Path | None:
    """Depth error and pitch of seed 1 after 200 s (each summary's ``trace``), one line
    per loop."""
    traced = [s for s in nominal if s.get("trace")]
    if not traced:
        return None
    plt = _pyplot()
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for summary in traced:
        trace = summary["trace"]
        top.plot(trace["time"], trace["depth_error"], lw=0.8, label=summary["label"])
        bottom.plot(trace["time"], trace["pitch"], lw=0.8, label=summary["label"])
    for axis in (top, bottom):
        axis.grid(True, alpha=0.3)
    top.axhline(0.05, color="k", lw=0.5, ls="--")
    top.axhline(-0.05, color="k", lw=0.5, ls="--")
    top.set_ylim(-0.15, 0.15)
    top.set_ylabel("true depth - command [ft]")
    bottom.set_ylabel("pitch [deg]")
    bottom.set_xlabel("time [s] (autonomous, seed 1; heading steps at 230, 290, 350, 410 s)")
    top.legend(loc="upper right", fontsize=8)
    return _save(figure, path)


def _bars(axis, labels: list, series: dict, ylabel: str, log: bool = False) -> None:
    """Grouped bars: one group per label, one bar per series (name -> values); on a
    logarithmic axis when ``log`` (values a decade or more apart)."""
    width = 0.8 / max(len(series), 1)
    for k, (name, values) in enumerate(series.items()):
        axis.bar([i + (k - (len(series) - 1) / 2) * width for i in range(len(labels))], values,
                 width=width, label=name)
    axis.set_xticks(range(len(labels)))
    axis.set_xticklabels(labels, fontsize=8)
    axis.set_ylabel(ylabel)
    axis.grid(True, axis="y", alpha=0.3)
    positive = [v for values in series.values() for v in values if math.isfinite(v) and v > 0]
    if log and positive:
        axis.set_yscale("log")
        low, high = axis.get_ylim()
        axis.set_ylim(low, high * (high / low) ** 0.3)  # room for the legend above the bars
    else:
        low, high = axis.get_ylim()
        axis.set_ylim(low, high + 0.25 * (high - low))
    axis.legend(fontsize=8, loc="upper center", ncol=min(len(series), 3))


def plot_gyro(gyro: list, path: Path) -> Path | None:
    """Per mission, the heading estimate's rms error and, in the fault window, its
    largest error, with the thesis's EKF and gyro-aided."""
    missions = list(dict.fromkeys(s["scenario"] for s in gyro))
    if not missions:
        return None
    by = {(s["scenario"], s["aided"]): s for s in gyro}
    names = {False: "EKF (compass)", True: "gyro-aided"}

    def values(key, aided):
        return [by[(m, aided)][key] if (m, aided) in by else float("nan") for m in missions]
    plt = _pyplot()
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    _bars(left, missions, {names[a]: values("rms", a) for a in (False, True)},
          "estimate error rms after 5 s [deg]", log=True)
    _bars(right, missions, {names[a]: values("window_max", a) for a in (False, True)},
          "fault window: estimate error max [deg]", log=True)
    left.set_title("drifting gyro, median of the seeds", fontsize=9)
    return _save(figure, path)


def plot_turns(conditions: list, fast: list, path: Path) -> Path | None:
    """The turn excursions by condition (mean and max), and the late depth steps in spec
    of the 3 ft/s cases and the pitch rate at the slower speeds."""
    if not conditions and not fast:
        return None
    plt = _pyplot()
    figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.5),
                                         gridspec_kw={"width_ratios": (1, 1.4)})
    labels = [c["label"].replace(" (`autonomous`)", "") for c in conditions]
    turns = [[excursion for excursion, _ in c["excursions"]] for c in conditions]
    _bars(left, labels, {"mean": [sum(t) / len(t) if t else float("nan") for t in turns],
                         "max": [max(t) if t else float("nan") for t in turns]},
          "turn excursion [ft]")
    left.axhline(0.1, color="k", lw=0.5, ls="--")  # a 2 ft step's 5 % band
    left.tick_params(axis="x", labelrotation=20)
    names = [f"{c['speed']:g} ft/s, {c['mixing'].split()[0]} priority, "
             f"{c['rate'].replace('`', '')}" for c in fast]
    shares = [c["depth_met"] / c["depth_steps"] if c["depth_steps"] else 0.0 for c in fast]
    right.barh(range(len(fast)), shares)
    right.set_yticks(range(len(fast)))
    right.set_yticklabels(names, fontsize=7)
    right.invert_yaxis()
    right.set_xlim(0.0, 1.0)
    right.set_xlabel("late depth steps in spec (share of the seeds' steps)")
    right.grid(True, axis="x", alpha=0.3)
    return _save(figure, path)


def plot_lag(lags: list, path: Path) -> Path | None:
    """The late depth steps in spec against the plant's thruster lag, one line per way
    the loop treats it (the FMUs' defaults + pitch term; the thesis's loop as markers)."""
    if not lags:
        return None
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(7, 4))
    for loop, style in ((LAG_SCENARIOS[1][0], "-o"), (LAG_SCENARIOS[0][0], "s")):
        for mode in LAG_MODES:
            rows = sorted((s["time_constant"], s["depth_met"] / s["depth_steps"])
                          for s in lags if s["loop"] == loop and s["mode"] == mode
                          and s["depth_steps"])
            if rows:
                axis.plot([t for t, _ in rows], [share for _, share in rows], style,
                          label=f"{loop}, lag {mode}", mfc="none" if style == "s" else None)
    axis.set_xlabel("plant's thruster lag [s]")
    axis.set_ylabel("late depth steps in spec (share)")
    axis.set_ylim(-0.05, 1.05)
    axis.grid(True, alpha=0.3)
    if axis.get_legend_handles_labels()[0]:  # rows without late depth steps draw no line
        axis.legend(fontsize=8)
    return _save(figure, path)


def plot_speeds(speeds: list, path: Path) -> Path | None:
    """Per speed segment, the late depth steps in spec of each ``speed_schedule`` mode."""
    if not speeds:
        return None
    segments = speeds[0]["segments"]
    labels = [f"{k + 1}: {s['speed']:.3g} ft/s" for k, s in enumerate(segments)]
    series = {summary["mode"]: [s["depth_met"] / s["depth_steps"] if s["depth_steps"] else 0.0
                                for s in summary["segments"]] for summary in speeds}
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(9, 4))
    axis.set_ylim(0.0, 1.0)
    _bars(axis, labels, series, "late depth steps in spec (share)")
    axis.set_xlabel("segment of autonomous-speeds")
    return _save(figure, path)
