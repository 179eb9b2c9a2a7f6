"""What the Chapter 6 studies share: the six-dof FMU runs of the in-water tests and their figures.

The Chapter 6 studies run the FMUs on the six-dof plant through ``run_scenario``, one
module each:

- :mod:`.tethered_comparison` (Figs. 6.1-6.4): tethered-pp, tethered-lqg, tethered-sm;
- :mod:`.autonomous` (Figs. 6.5-6.10): the autonomous scenario;
- :mod:`.excitation_readapt` (Figs. 6.11, 6.12): constant depth, estimates corrupted at 150 s;
- :mod:`.safety_net_limits` (Fig. 6.13, Table 6.1): heading safety-net limits 0.05 ... 10 deg.
"""

from __future__ import annotations

import math

import numpy as np

from .common import plt, segment, variant

__all__ = ["PARAMETERS", "autonomous_scenario", "estimates_figure", "channel_figure",
           "fbi_times"]

PARAMETERS = ("b1", "a1", "a2", "b2", "c")


def autonomous_scenario(stop=None):
    """The autonomous scenario as Section 6.2.2 ran it (``stop`` [s], None: its 480 s)."""
    # 6.2.2: "The buoyancy of the vehicle was very close to zero for all the autonomous tests
    # and therefore, the thrust values ... settle to a value close to zero": the 1.8 lbf
    # vertical set-point error of the tethered tests (6.1.1) is not present here.
    return variant("autonomous", stop_time=stop,
                   parameters={"plant": {"vertical_forward_setpoint_error": 0.0}})


def estimates_figure(context, stem, result, estimator, title, t0=0.0, t1=None, marks=()):
    """The five parameter estimates of ``estimator`` over [t0, t1), with labelled marks."""
    figure, axes = plt.subplots(len(PARAMETERS), 1, figsize=(7, 6.5), sharex=True)
    mask = segment(result.time, t0, t1 if t1 is not None else result.time[-1] + 1)
    for axis, name in zip(axes, PARAMETERS):
        axis.plot(result.time[mask], result[f"{estimator}.{name}"][mask], linewidth=1)
        axis.set_ylabel(name if estimator.endswith("depth") else f"h{name}")
        for label, when in marks:
            if math.isfinite(when):
                axis.axvline(when, color="0.5", linestyle="--", linewidth=0.7)
    for label, when in marks:
        if math.isfinite(when):
            axes[0].annotate(label, (when, axes[0].get_ylim()[1]), fontsize=7)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title, fontsize=9)
    context.save_figure(figure, stem)


def channel_figure(context, stem, result, channel, title, t0=0.0, t1=None, envelope=None,
                   invert=None, marks=()):
    """One channel's command, desired trajectory (and safety-net band) and true output."""
    output = f"plant.{channel}"
    command = f"mission.{channel}_command"
    desired = f"estimator_{channel}.desired"
    mask = segment(result.time, t0, t1 if t1 is not None else result.time[-1] + 1)
    figure, axis = plt.subplots(figsize=(7, 3.4))
    axis.step(result.time[mask], result[command][mask], "k", where="post", linewidth=0.8,
              label="command")
    if desired in result:
        axis.plot(result.time[mask], result[desired][mask], "k:", linewidth=0.8,
                  label="desired trajectory")
        if envelope is not None:
            axis.fill_between(result.time[mask], result[desired][mask] - envelope,
                              result[desired][mask] + envelope, color="0.9",
                              label=f"safety net +-{envelope:g}")
    axis.plot(result.time[mask], result[output][mask], linewidth=1, label=channel)
    for when in marks:
        axis.axvline(when, color="0.6", linestyle="--", linewidth=0.6)
    if invert if invert is not None else channel == "depth":
        axis.invert_yaxis()
    axis.set_xlabel("time [s]")
    axis.set_ylabel("depth [ft]" if channel == "depth" else "heading [deg]")
    axis.legend(fontsize=7)
    axis.set_title(title, fontsize=9)
    context.save_figure(figure, stem)


def fbi_times(result, estimator="estimator_depth"):
    """Times [s] of the fast buoyancy identification corrections of ``estimator``."""
    count = result[f"{estimator}.buoyancy_identifications"]
    return [float(result.time[i + 1]) for i in np.flatnonzero(np.diff(count) > 0)]
