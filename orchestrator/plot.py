"""Plots of a run in the manner of the thesis's figures: outputs with commands, thrusts,
parameter estimates."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on servers and CI
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_result", "save_png"]

_PARAMETERS = ("b1", "a1", "a2", "b2", "c")


def _estimators(result):
    return sorted({n.split(".", 1)[0] for n in result.names if n.endswith(".b2")})


def _panels(result):
    panels = []
    depth = [n for n in ("plant.depth", "plant.depth_measured", "mission.depth_command")
             if n in result] + [n for n in result.names if n.endswith(".desired")
                                and "depth" in n.split(".")[0]]
    if depth:
        panels.append(("depth [ft]", depth, True))
    heading = [n for n in ("plant.heading", "mission.heading_command") if n in result] + [
        n for n in result.names if n.endswith(".desired") and "heading" in n.split(".")[0]]
    if heading:
        panels.append(("heading [deg]", heading, False))
    thrusts = [n for n in ("plant.thrust_vertical_held", "plant.thrust_port_actual",
                           "plant.thrust_starboard_actual") if n in result]
    if not thrusts:
        thrusts = [n for n in result.names if n.endswith(".control")]
    if thrusts:
        panels.append(("thrust [lbf]", thrusts, False))
    for estimator in _estimators(result):
        names = [f"{estimator}.{p}" for p in _PARAMETERS if f"{estimator}.{p}" in result]
        panels.append((f"{estimator} estimates", names, False))
    return panels


def plot_result(result, path: Path, title: str = "") -> Path:
    """Write a PNG of the run's outputs, commands, thrusts and estimates."""
    panels = _panels(result)
    if not panels:
        raise ValueError("nothing to plot: the result has none of the standard columns")
    figure, axes = plt.subplots(len(panels), 1, figsize=(10, 2.6 * len(panels)), sharex=True,
                                squeeze=False)
    for axis, (label, names, invert) in zip(axes[:, 0], panels):
        for name in names:
            series = result[name]
            if label.endswith("estimates") and name.endswith((".b1", ".b2")):
                axis.plot(result.time, series * 10.0, label=f"{name} x10", linewidth=1)
            else:
                axis.plot(result.time, series, label=name, linewidth=1,
                          drawstyle="steps-post" if "command" in name else "default")
        axis.set_ylabel(label)
        if invert:
            axis.invert_yaxis()
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(title)
    figure.tight_layout()
    return save_png(figure, path, dpi=110)


def save_png(figure, path: Path, dpi: int, **savefig) -> Path:
    """Write ``figure`` to ``path`` as PNG atomically, then close it.

    The figure goes to a hidden temporary beside ``path`` and is renamed over
    it, so a reader (or an interrupted run) never sees half a PNG.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The finished figure (laid out by the caller).
    path : Path
        The PNG; its folder is created if missing.
    dpi : int
        Resolution.
    **savefig
        Further keyword arguments of ``Figure.savefig`` (e.g. ``metadata``).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.tmp.png")
    figure.savefig(temporary, dpi=dpi, **savefig)
    plt.close(figure)
    temporary.replace(path)
    return path
