"""tethered-comparison (Section 6.1, Figs. 6.1-6.4): PP, LQG and SM in the tethered depth test.

The scenarios tethered-pp, tethered-lqg and tethered-sm run; :func:`measure` turns each run
into the numbers the claims are about, :func:`draw` makes the figures, and :data:`CLAIMS`
words each claim as the thesis does with its verdict and explanation as functions of the
measured values.
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import step_metrics
from .common import ClaimSpec, StudyReport, plot_depths, plt, run, segment, variant, write_columns
from .in_water import channel_figure, estimates_figure, fbi_times

__all__ = ["TETHERED", "CLAIMS", "simulate", "measure", "draw", "tethered_comparison"]

TETHERED = {"PP": "tethered-pp", "LQG": "tethered-lqg", "SM": "tethered-sm"}
INITIAL_WINDOW = 100.0  # [s] "during the initial parameter estimation" (Figs. 6.3, 6.4)
TITLE = "Tethered depth-control comparison (Figs. 6.1-6.4)"
SUMMARY = ("The scenarios tethered-pp, tethered-lqg and tethered-sm: six-dof plant, horizontal "
           "thrusters off, ten depth waypoints in 8 minutes (last 5 -> 1 ft), EKF with the "
           "Chapter 5 safety features from the poor start, 0.25 lbf net buoyancy, 1.8 lbf "
           "vertical set-point error, 0.02 ft noise.")


def simulate(context) -> dict:
    """{law: Result} of the three tethered scenarios (short mode: their first 40 s)."""
    stop = context.sized(None, 40.0)  # None: the scenarios' 480 s
    results = {}
    for law, name in TETHERED.items():
        scenario = variant(name, stop_time=stop) if stop else variant(name)
        results[law] = run(scenario, context, law.lower())
    return results


def _law_metrics(result, last_step, end) -> dict:
    steps = step_metrics(result.time, result["plant.depth"], result["mission.depth_command"],
                         result["plant.thrust_vertical_held"])
    last = [s for s in steps if abs(s.start - last_step) < 1e-6][0]
    first_mask = result.time < INITIAL_WINDOW
    error = result["plant.depth"][first_mask] - result["estimator_depth.desired"][first_mask]
    net = result["estimator_depth.safety_net_active"][first_mask]
    fbi = fbi_times(result)
    tail = segment(result.time, end - 15.0, end)
    return dict(last_settle=last.settling_time if last.settling_time is not None else math.nan,
                last_overshoot=last.overshoot_percent,
                thrust_mean_end=float(np.mean(result["plant.thrust_vertical_held"][tail])),
                c_final=float(result["estimator_depth.c"][-1]),
                safety_net_samples_first_100s=float(np.sum(net > 0.5)),
                initial_error_std=float(np.std(error)),
                initial_max_error=float(np.max(np.abs(error))),
                fallback_share_first_20s=float(np.mean(
                    result["controller_depth.robust_active"][result.time < 20.0] > 0.5)),
                first_fbi=fbi[0] if fbi else math.nan)


def measure(results, last_step) -> tuple[dict, dict]:
    """Per-law metrics {law: {name: value}} and the claims' values {law_name: value, ...}."""
    end = float(results["PP"].time[-1]) + 0.2
    metrics = {law: _law_metrics(result, last_step, end) for law, result in results.items()}
    values = {f"{law.lower()}_{key}": value for law, m in metrics.items()
              for key, value in m.items()}
    settles = [m["last_settle"] for m in metrics.values()]
    values["settle_spread"] = max(settles) - min(settles)
    thrusts = [m["thrust_mean_end"] for m in metrics.values()]
    cs = [m["c_final"] for m in metrics.values()]
    values["thrust_min"], values["thrust_max"] = min(thrusts), max(thrusts)
    values["c_min"], values["c_max"] = min(cs), max(cs)
    return metrics, values


def draw(context, results, metrics, last_step) -> None:
    """Figs. 6.1 and 6.2 (the last step), 6.3a-c and 6.4a-c (the first 100 s)."""
    lo = last_step - 5.0
    end = float(results["PP"].time[-1]) + 0.2
    plot_depths(context, "fig6-1", results, lo, end,
                "Fig. 6.1: tethered comparison after parameter convergence", reference=False)
    mask = segment(results["PP"].time, lo, end)
    figure, axis = plt.subplots(figsize=(7, 3.0))
    for law, result in results.items():
        axis.plot(result.time[mask], result["plant.thrust_vertical_held"][mask], linewidth=1,
                  label=law)
    axis.set_xlabel("time [s]")
    axis.set_ylabel("vertical thrust [lbf]")
    axis.legend(fontsize=8)
    axis.set_title("Fig. 6.2: thrust commands corresponding to Fig. 6.1", fontsize=9)
    context.save_figure(figure, "fig6-2")
    for letter, law in zip("abc", ("PP", "SM", "LQG")):
        channel_figure(context, f"fig6-3{letter}", results[law], "depth",
                       f"Fig. 6.3{letter}: {law} during initial parameter convergence",
                       0.0, INITIAL_WINDOW, envelope=1.0)
        estimates_figure(context, f"fig6-4{letter}", results[law], "estimator_depth",
                         f"Fig. 6.4{letter}: parameter estimates, {law}", 0.0, INITIAL_WINDOW,
                         marks=(("t1", metrics[law]["first_fbi"]),))


# -- the claims: wording, verdict and explanation from the measured values -----------------
def _reached(values):
    """The laws whose safety net engaged in the first 100 s."""
    return [law for law in TETHERED if values[f"{law.lower()}_safety_net_samples_first_100s"] > 0]


def _oscillation(values, pick):
    return pick(TETHERED, key=lambda law: values[f"{law.lower()}_initial_error_std"])


def _fbi_in_first_command(values):
    return all(math.isfinite(values[f"{law.lower()}_first_fbi"])
               and values[f"{law.lower()}_first_fbi"] < 68 for law in TETHERED)


def _safety_net_explanation(values):
    reached = _reached(values)
    if reached == ["SM"]:
        return ""
    return ("In the replication the safety net engages for " + (", ".join(reached) or "none")
            + ". While b2 is below the controllers' design floor (the first seconds from the "
            "poor start: fallback share in the first 20 s PP {:.2f}, LQG {:.2f}, SM {:.2f}) "
            "every law applies the same robust law, so the laws differ only once the "
            "estimates are usable; the thesis's SM excursion (in water, with tether forces) "
            "is not reproduced.".format(values["pp_fallback_share_first_20s"],
                                        values["lqg_fallback_share_first_20s"],
                                        values["sm_fallback_share_first_20s"]))


def _oscillation_verdict(values):
    most, least = _oscillation(values, max), _oscillation(values, min)
    if most == "SM" and least == "PP":
        return "yes"
    return "partly" if most == "SM" or least == "PP" else "no"


def _oscillation_explanation(values):
    most = _oscillation(values, max)
    return "" if most == "SM" else (
        f"{most}, not SM, oscillates most here; the thesis itself notes that SM did better in "
        "its off-line simulation (4.2.3) than in the water, so the in-water ranking may owe to "
        "the tether.")


CLAIMS = (
    ClaimSpec(
        "All the controllers performed almost identically in this test as the simulation in "
        "Section 4.2.1 predicted", "Section 6.1.1, Fig. 6.1",
        "last step 5 -> 1 ft: settling PP {pp_last_settle:.1f} s, LQG {lqg_last_settle:.1f} "
        "s, SM {sm_last_settle:.1f} s; overshoot PP {pp_last_overshoot:.1f} %, LQG "
        "{lqg_last_overshoot:.1f} %, SM {sm_last_overshoot:.1f} %",
        lambda v: "yes" if v["settle_spread"] <= 2.0 else "partly"),
    ClaimSpec(
        "the thrusts shown in Figure 6.2 settle to 2 pounds instead of zero even though the "
        "vehicle's net buoyancy was only about 0.25 pounds ... the adaptive controllers "
        "incorporated the 2 pound offset into the buoyancy term, c", "Section 6.1.1, Fig. 6.2",
        "mean thrust over the last 15 s: {thrust_min:.2f} to {thrust_max:.2f} lbf; final c "
        "{c_min:.2f} to {c_max:.2f} lbf",
        lambda v: "yes" if 1.7 <= v["thrust_min"] and v["thrust_max"] <= 2.3
        and -2.3 <= v["c_min"] and v["c_max"] <= -1.7 else "partly",
        "The plant has the 1.8 lbf forward set-point error of the vertical thruster and 0.25 "
        "lbf net buoyancy, as the text describes."),
    ClaimSpec(
        "Only the sliding mode controller actually reached this limit [the 1 ft safety net] "
        "... Both the PP and LQG controllers stayed within the desired trajectory envelope",
        "Section 6.1.2, Figs. 6.3a-c",
        "samples with the safety net active in the first 100 s: PP "
        "{pp_safety_net_samples_first_100s:.0f}, LQG {lqg_safety_net_samples_first_100s:.0f}, "
        "SM {sm_safety_net_samples_first_100s:.0f}; largest |depth - desired|: PP "
        "{pp_initial_max_error:.2f}, LQG {lqg_initial_max_error:.2f}, SM "
        "{sm_initial_max_error:.2f} ft",
        lambda v: "yes" if _reached(v) == ["SM"] else ("partly" if "SM" in _reached(v)
                                                       else "no"),
        _safety_net_explanation),
    ClaimSpec(
        "the SM controller shows more oscillations than the other two controllers with the "
        "pole-placement oscillating the least during the initial parameter estimation",
        "Section 6.1.2",
        "std of depth about the desired trajectory, first 100 s: PP {pp_initial_error_std:.3f}, "
        "LQG {lqg_initial_error_std:.3f}, SM {sm_initial_error_std:.3f} ft",
        _oscillation_verdict, _oscillation_explanation),
    ClaimSpec.test(
        "The steady state tracking error ... during the first depth command is eliminated at "
        "time t1 when the buoyancy estimate is adjusted using the fast buoyancy "
        "identification", "Section 6.1.2, Figs. 6.4a-c",
        "first FBI correction: PP {pp_first_fbi:.1f} s, LQG {lqg_first_fbi:.1f} s, SM "
        "{sm_first_fbi:.1f} s",
        _fbi_in_first_command, "partly",
        "The first command lasts 20 s to 68 s; an FBI correction needs a quiet 16 s window "
        "inside the adaptation period that follows a command change (estimator readme), which "
        "the replication does not always offer during the first command; the EKF removes the "
        "steady-state error by itself meanwhile."),
)


def tethered_comparison(context) -> StudyReport:
    results = simulate(context)
    last_step = context.sized(440.0, 20.0)  # [s] the last command step of the run
    metrics, values = measure(results, last_step)
    write_columns(context.csv_path("metrics"),
                  {"controller": list(metrics),
                   **{key: [m[key] for m in metrics.values()] for key in metrics["PP"]}})
    draw(context, results, metrics, last_step)
    return StudyReport("tethered-comparison", TITLE, SUMMARY,
                       [claim.evaluate(values) for claim in CLAIMS], context.figures,
                       context.data)
