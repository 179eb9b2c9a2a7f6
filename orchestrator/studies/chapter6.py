"""Chapter 6 studies: the FMUs on the six-dof plant through run_scenario.

- tethered-comparison (Figs. 6.1-6.4): tethered-pp, tethered-lqg, tethered-sm;
- autonomous (Figs. 6.5-6.10): the autonomous scenario;
- excitation-readapt (Figs. 6.11, 6.12): constant depth, estimates corrupted at 150 s;
- safety-net-limits (Fig. 6.13, Table 6.1): heading safety-net limits 0.05 ... 10 deg.
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import step_metrics
from .common import (Claim, StudyReport, plot_depths, plt, run, schedule_text, segment,
                     variant, write_columns)

__all__ = ["tethered_comparison", "autonomous", "excitation_readapt", "safety_net_limits",
           "TABLE_6_1", "estimator_has_parameter", "safety_net_segment_metrics"]

PARAMETERS = ("b1", "a1", "a2", "b2", "c")
TETHERED = {"PP": "tethered-pp", "LQG": "tethered-lqg", "SM": "tethered-sm"}
# Table 6.1: (start [s], end [s], heading safety-net limit [deg])
TABLE_6_1 = ((0.0, 60.0, 0.05), (60.0, 120.0, 0.2), (120.0, 180.0, 3.0),
             (180.0, 240.0, 6.0), (240.0, 340.0, 10.0))
CORRUPTED = (0.0, 0.5, 0.0, 0.01, -1.0)  # Section 6.2.2: b1, a1, a2, b2, c at 150 s


def _estimates_figure(context, stem, result, estimator, title, t0=0.0, t1=None, marks=()):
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


def _channel_figure(context, stem, result, channel, title, t0=0.0, t1=None, envelope=None,
                    invert=None, marks=()):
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


def _fbi_times(result, estimator="estimator_depth"):
    count = result[f"{estimator}.buoyancy_identifications"]
    return [float(result.time[i + 1]) for i in np.flatnonzero(np.diff(count) > 0)]


# -- tethered-comparison ------------------------------------------------------------------
def tethered_comparison(context) -> StudyReport:
    stop = context.sized(None, 40.0)  # None: the scenarios' 480 s
    results = {}
    for law, name in TETHERED.items():
        scenario = variant(name, stop_time=stop) if stop else variant(name)
        results[law] = run(scenario, context, law.lower())
    last_step = context.sized(440.0, 20.0)  # [s] the last command step of the run
    end = float(results["PP"].time[-1]) + 0.2
    metrics, values = {}, {}
    initial_window = 100.0
    rows = {"controller": [], "last_settle": [], "last_overshoot": [], "thrust_mean_end": [],
            "c_final": [], "safety_net_samples_first_100s": [], "initial_error_std": [],
            "initial_max_error": [], "fallback_share_first_20s": [], "first_fbi": []}
    for law, result in results.items():
        steps = step_metrics(result.time, result["plant.depth"], result["mission.depth_command"],
                             result["plant.thrust_vertical_held"])
        last = [s for s in steps if abs(s.start - last_step) < 1e-6][0]
        first_mask = result.time < initial_window
        error = result["plant.depth"][first_mask] - result["estimator_depth.desired"][first_mask]
        net = result["estimator_depth.safety_net_active"][first_mask]
        fbi = _fbi_times(result)
        tail = segment(result.time, end - 15.0, end)
        m = dict(last_settle=last.settling_time if last.settling_time is not None else math.nan,
                 last_overshoot=last.overshoot_percent,
                 thrust_mean_end=float(np.mean(result["plant.thrust_vertical_held"][tail])),
                 c_final=float(result["estimator_depth.c"][-1]),
                 safety_net_samples_first_100s=float(np.sum(net > 0.5)),
                 initial_error_std=float(np.std(error)),
                 initial_max_error=float(np.max(np.abs(error))),
                 fallback_share_first_20s=float(np.mean(
                     result["controller_depth.robust_active"][result.time < 20.0] > 0.5)),
                 first_fbi=fbi[0] if fbi else math.nan)
        metrics[law] = m
        rows["controller"].append(law)
        for key, value in m.items():
            rows[key].append(value)
            values[f"{law.lower()}_{key}"] = value
    write_columns(context.csv_path("metrics"), rows)
    lo = last_step - 5.0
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
        _channel_figure(context, f"fig6-3{letter}", results[law], "depth",
                        f"Fig. 6.3{letter}: {law} during initial parameter convergence",
                        0.0, initial_window, envelope=1.0)
        fbi = metrics[law]["first_fbi"]
        _estimates_figure(context, f"fig6-4{letter}", results[law], "estimator_depth",
                          f"Fig. 6.4{letter}: parameter estimates, {law}", 0.0, initial_window,
                          marks=(("t1", fbi),))
    settles = [m["last_settle"] for m in metrics.values()]
    values["settle_spread"] = max(settles) - min(settles)
    reached = [law for law, m in metrics.items() if m["safety_net_samples_first_100s"] > 0]
    most_oscillation = max(metrics, key=lambda k: metrics[k]["initial_error_std"])
    least_oscillation = min(metrics, key=lambda k: metrics[k]["initial_error_std"])
    thrusts = [m["thrust_mean_end"] for m in metrics.values()]
    cs = [m["c_final"] for m in metrics.values()]
    values["thrust_min"], values["thrust_max"] = min(thrusts), max(thrusts)
    values["c_min"], values["c_max"] = min(cs), max(cs)
    claims = [
        Claim("All the controllers performed almost identically in this test as the simulation "
              "in Section 4.2.1 predicted", "Section 6.1.1, Fig. 6.1",
              "last step 5 -> 1 ft: settling PP {pp_last_settle:.1f} s, LQG {lqg_last_settle:.1f} "
              "s, SM {sm_last_settle:.1f} s; overshoot PP {pp_last_overshoot:.1f} %, LQG "
              "{lqg_last_overshoot:.1f} %, SM {sm_last_overshoot:.1f} %",
              "yes" if values["settle_spread"] <= 2.0 else "partly", "", values),
        Claim("the thrusts shown in Figure 6.2 settle to 2 pounds instead of zero even though the "
              "vehicle's net buoyancy was only about 0.25 pounds ... the adaptive controllers "
              "incorporated the 2 pound offset into the buoyancy term, c", "Section 6.1.1, "
              "Fig. 6.2",
              "mean thrust over the last 15 s: {thrust_min:.2f} to {thrust_max:.2f} lbf; final c "
              "{c_min:.2f} to {c_max:.2f} lbf",
              "yes" if 1.7 <= values["thrust_min"] and values["thrust_max"] <= 2.3
              and -2.3 <= values["c_min"] and values["c_max"] <= -1.7 else "partly",
              "The plant has the 1.8 lbf forward set-point error of the vertical thruster and "
              "0.25 lbf net buoyancy, as the text describes.", values),
        Claim("Only the sliding mode controller actually reached this limit [the 1 ft safety "
              "net] ... Both the PP and LQG controllers stayed within the desired trajectory "
              "envelope", "Section 6.1.2, Figs. 6.3a-c",
              "samples with the safety net active in the first 100 s: PP "
              "{pp_safety_net_samples_first_100s:.0f}, LQG {lqg_safety_net_samples_first_100s:.0f}, "
              "SM {sm_safety_net_samples_first_100s:.0f}; largest |depth - desired|: PP "
              "{pp_initial_max_error:.2f}, LQG {lqg_initial_max_error:.2f}, SM "
              "{sm_initial_max_error:.2f} ft",
              "yes" if reached == ["SM"] else ("partly" if "SM" in reached else "no"),
              "" if reached == ["SM"] else
              "In the replication the safety net engages for " + (", ".join(reached) or "none")
              + ". While b2 is below the controllers' design floor (the first seconds from the "
              "poor start: fallback share in the first 20 s PP {:.2f}, LQG {:.2f}, SM {:.2f}) "
              "every law applies the same robust law, so the laws differ only once the "
              "estimates are usable; the thesis's SM excursion (in water, with tether forces) "
              "is not reproduced.".format(metrics["PP"]["fallback_share_first_20s"],
                                          metrics["LQG"]["fallback_share_first_20s"],
                                          metrics["SM"]["fallback_share_first_20s"]),
              values),
        Claim("the SM controller shows more oscillations than the other two controllers with the "
              "pole-placement oscillating the least during the initial parameter estimation",
              "Section 6.1.2",
              "std of depth about the desired trajectory, first 100 s: PP "
              "{pp_initial_error_std:.3f}, LQG {lqg_initial_error_std:.3f}, SM "
              "{sm_initial_error_std:.3f} ft",
              "yes" if most_oscillation == "SM" and least_oscillation == "PP" else (
                  "partly" if most_oscillation == "SM" or least_oscillation == "PP" else "no"),
              "" if most_oscillation == "SM" else
              f"{most_oscillation}, not SM, oscillates most here; the thesis itself notes that "
              "SM did better in its off-line simulation (4.2.3) than in the water, so the "
              "in-water ranking may owe to the tether.", values),
        Claim("The steady state tracking error ... during the first depth command is eliminated "
              "at time t1 when the buoyancy estimate is adjusted using the fast buoyancy "
              "identification", "Section 6.1.2, Figs. 6.4a-c",
              "first FBI correction: PP {pp_first_fbi:.1f} s, LQG {lqg_first_fbi:.1f} s, SM "
              "{sm_first_fbi:.1f} s",
              "yes" if all(math.isfinite(m["first_fbi"]) and m["first_fbi"] < 68
                           for m in metrics.values()) else "partly",
              "" if all(math.isfinite(m["first_fbi"]) and m["first_fbi"] < 68
                        for m in metrics.values()) else
              "The first command lasts 20 s to 68 s; an FBI correction needs a quiet 16 s "
              "window inside the adaptation period that follows a command change (estimator "
              "readme), which the replication does not always offer during the first command; "
              "the EKF removes the steady-state error by itself meanwhile.", values),
    ]
    return StudyReport("tethered-comparison", "Tethered depth-control comparison (Figs. 6.1-6.4)",
                       "The scenarios tethered-pp, tethered-lqg and tethered-sm: six-dof plant, "
                       "horizontal thrusters off, ten depth waypoints in 8 minutes (last 5 -> 1 "
                       "ft), EKF with the Chapter 5 safety features from the poor start, "
                       "0.25 lbf net buoyancy, 1.8 lbf vertical set-point error, 0.02 ft noise.",
                       claims, context.figures, context.data)


# -- autonomous ---------------------------------------------------------------------------
def _autonomous_scenario(stop=None):
    # 6.2.2: "The buoyancy of the vehicle was very close to zero for all the autonomous tests
    # and therefore, the thrust values ... settle to a value close to zero": the 1.8 lbf
    # vertical set-point error of the tethered tests (6.1.1) is not present here.
    return variant("autonomous", stop_time=stop,
                   parameters={"plant": {"vertical_forward_setpoint_error": 0.0}})


def autonomous(context) -> StudyReport:
    stop = context.sized(None, 60.0)  # None: the scenario's 480 s; 60 s holds one turn
    result = run(_autonomous_scenario(stop), context, "run")
    heading_steps = step_metrics(result.time, result["plant.heading"],
                                 result["mission.heading_command"],
                                 result["plant.thrust_differential_held"], angle=True)
    depth_steps = step_metrics(result.time, result["plant.depth"],
                               result["mission.depth_command"],
                               result["plant.thrust_vertical_held"])
    rows = {"channel": [], "start": [], "size": [], "overshoot": [], "steady_state_error": [],
            "settle": [], "depth_rise_after_turn": []}
    rises = []
    for s in heading_steps:
        window = segment(result.time, s.start, s.start + 15.0)
        depth = result["plant.depth"][window]
        rise = float(np.max(depth) - depth[0])
        fall = float(depth[0] - np.min(depth))
        rises.append(rise - fall)
        for key, value in (("channel", "heading"), ("start", s.start), ("size", s.size),
                           ("overshoot", s.overshoot_percent),
                           ("steady_state_error", s.steady_state_error),
                           ("settle", s.settling_time if s.settling_time is not None else math.nan),
                           ("depth_rise_after_turn", rise - fall)):
            rows[key].append(value)
    for s in depth_steps:
        for key, value in (("channel", "depth"), ("start", s.start), ("size", s.size),
                           ("overshoot", s.overshoot_percent),
                           ("steady_state_error", s.steady_state_error),
                           ("settle", s.settling_time if s.settling_time is not None else math.nan),
                           ("depth_rise_after_turn", math.nan)):
            rows[key].append(value)
    write_columns(context.csv_path("steps"), rows)
    end = float(result.time[-1]) + 0.2
    tail = segment(result.time, end - 20.0, end)
    values = dict(
        first_overshoot=heading_steps[0].overshoot_percent,
        last_overshoot=heading_steps[-1].overshoot_percent,
        first_sse=abs(heading_steps[0].steady_state_error),
        last_sse=abs(heading_steps[-1].steady_state_error),
        hc=float(result["estimator_heading.c"][-1]),
        port=float(np.mean(result["controller_heading.thrust_port"][tail])),
        starboard=float(np.mean(result["controller_heading.thrust_starboard"][tail])),
        deeper=float(sum(r > 0 for r in rises)), turns=float(len(rises)),
        net_share=float(np.mean(result["estimator_depth.safety_net_active"] > 0.5)),
        thrust_ptp=float(np.ptp(result["plant.thrust_vertical_held"][tail])),
        thrust_mean=float(np.mean(result["plant.thrust_vertical_held"][tail])),
        c=float(result["estimator_depth.c"][-1]),
        heading_net_share=float(np.mean(result["estimator_heading.safety_net_active"] > 0.5)))
    values["mismatch"] = values["starboard"] - values["port"]
    first_turn = heading_steps[0].start if heading_steps else 0.0
    before = result.time < first_turn
    index = max(int(np.searchsorted(result.time, first_turn)) - 1, 0)
    values.update(first_turn=first_turn,
                  pre_exciting=float(np.mean(result["estimator_heading.exciting"][before] > 0.5)),
                  pre_robust=float(np.mean(result["controller_heading.robust_active"][before]
                                           > 0.5)),
                  hb2_first=float(result["estimator_heading.b2"][index]),
                  hc_first=float(result["estimator_heading.c"][index]))
    _channel_figure(context, "fig6-5", result, "heading",
                    "Fig. 6.5: autonomous pole-placement heading control", invert=False)
    figure, axis = plt.subplots(figsize=(7, 3.0))
    axis.plot(result.time, result["controller_heading.thrust_port"], linewidth=0.8, label="port")
    axis.plot(result.time, result["controller_heading.thrust_starboard"], linewidth=0.8,
              label="starboard")
    axis.set_xlabel("time [s]")
    axis.set_ylabel("thrust [lbf]")
    axis.legend(fontsize=8)
    axis.set_title("Fig. 6.6: port and starboard thrust commands", fontsize=9)
    context.save_figure(figure, "fig6-6")
    _estimates_figure(context, "fig6-7", result, "estimator_heading",
                      "Figs. 6.7a, 6.7b: heading parameter estimates")
    _channel_figure(context, "fig6-8", result, "depth",
                    "Fig. 6.8: depth control corresponding to Fig. 6.5 (dashes: heading changes)",
                    marks=[s.start for s in heading_steps])
    figure, axis = plt.subplots(figsize=(7, 3.0))
    axis.plot(result.time, result["plant.thrust_vertical_held"], linewidth=0.8)
    for s in heading_steps:
        axis.axvline(s.start, color="0.6", linestyle="--", linewidth=0.6)
    axis.set_xlabel("time [s]")
    axis.set_ylabel("vertical thrust [lbf]")
    axis.set_title("Fig. 6.9: vertical thrust corresponding to Fig. 6.8 (dashes: heading "
                   "changes)", fontsize=9)
    context.save_figure(figure, "fig6-9")
    _estimates_figure(context, "fig6-10", result, "estimator_depth",
                      "Figs. 6.10a, 6.10b: depth parameter estimates")
    claims = [
        Claim("the response to step changes in the heading setpoint improves significantly over "
              "time with the overshoots and oscillations being almost eliminated at the end of "
              "the run", "Section 6.2.2, Fig. 6.5",
              "heading overshoot: first step {first_overshoot:.1f} %, last step "
              "{last_overshoot:.1f} %; before the first turn at {first_turn:.0f} s: robust law "
              "{pre_robust:.2f} and excitation {pre_exciting:.2f} of the time, hb2 "
              "{hb2_first:.2f}, hc {hc_first:.2f} lbf",
              "yes" if values["last_overshoot"] < 0.5 * values["first_overshoot"]
              and values["last_overshoot"] < 5 else "partly",
              "" if values["last_overshoot"] < 0.5 * values["first_overshoot"] else
              "The end state holds (no overshoot at the end), but there is nothing left to "
              "improve: the 0.5 lbf miscalibration keeps the heading off the desired "
              "trajectory while the command is constant, Table 5.1 adds excitation, and the "
              "estimates converge before the first commanded turn, whereas the thesis's "
              "first turns came while its estimates were still poor.", values),
        Claim("the steady-state error apparent in the first few step changes is eliminated ... "
              "the hc parameter was adjusted correctly by the extended Kalman Filter",
              "Section 6.2.2, Figs. 6.5, 6.7",
              "|steady-state heading error| first step {first_sse:.2f} deg, last {last_sse:.2f} "
              "deg; final hc {hc:.2f} lbf",
              "yes" if values["last_sse"] < values["first_sse"] or values["last_sse"] < 0.5
              else "partly",
              "The plant's starboard thruster has a 0.5 lbf forward set-point error; hc absorbs "
              "it (sign by the T_p - T_s convention).", values),
        Claim("the starboard thrust settles to about 1.75 pounds while the port thrust settles "
              "to about 1.25 pounds for constant heading commands", "Section 6.2.2, Fig. 6.6",
              "last 20 s: port {port:.2f} lbf, starboard {starboard:.2f} lbf (difference "
              "{mismatch:.2f} lbf)",
              "yes" if abs(values["mismatch"] - 0.5) < 0.15 else "partly",
              "Port and starboard commanded thrusts; 1.68 lbf each is 2 ft/s. The difference "
              "compensates the 0.5 lbf miscalibration.", values),
        Claim("The fact that the depth always increased during turns indicates that the vehicle "
              "pitched downward", "Section 6.2.2, Fig. 6.8",
              "depth went deeper after {deeper:.0f} of {turns:.0f} heading changes (net depth "
              "excursion in the 15 s after each turn)",
              "yes" if values["deeper"] == values["turns"] else (
                  "partly" if values["deeper"] > values["turns"] / 2 else "no"),
              "" if values["deeper"] == values["turns"] else
              "fmus/plant/readme.md: in the six-dof model a turn pushes the depth down below "
              "about 1.9 ft/s (speed loss, roll, outward slip), and above it the lost speed "
              "reduces the Munk dive so the depth goes up; at this run's 2 ft/s both occur. "
              "The thesis's 'pitched downward' is not the model's mechanism.", values),
        Claim("the safety net feature discussed in Chapter 5 is never used as the vehicle path "
              "shown in Figure 6.8 never leaves the desired trajectory envelope",
              "Section 6.2.2, Fig. 6.8",
              "depth safety net active {net_share:.3f} of the time (heading "
              "{heading_net_share:.3f})",
              "yes" if values["net_share"] == 0 else "no", "", values),
        Claim("During constant depth control the thrust commands settle to within about .3 "
              "pounds towards the end of the run", "Section 6.2.2, Fig. 6.9",
              "vertical thrust over the last 20 s: peak-to-peak {thrust_ptp:.2f} lbf about a mean "
              "of {thrust_mean:.2f} lbf",
              "yes" if values["thrust_ptp"] <= 0.6 else "partly",
              "Read as a band of +-0.3 lbf (peak-to-peak 0.6).", values),
        Claim("As expected the buoyancy term, c, settles to a value close to zero",
              "Section 6.2.2, Fig. 6.10", "final c {c:.2f} lbf",
              "yes" if abs(values["c"]) < 0.5 else "no",
              "Net buoyancy 0.25 lbf and no vertical set-point error in this run; the dead zone "
              "of the thruster model (0.5 lbf) also enters c.", values),
    ]
    return StudyReport("autonomous", "Autonomous depth and heading control (Figs. 6.5-6.10)",
                       "The autonomous scenario (six-dof, 2 ft/s, poor initial estimates, PP "
                       "on both channels, 0.5 lbf starboard miscalibration), without the "
                       "tethered tests' vertical set-point error.",
                       claims, context.figures, context.data)


# -- excitation-readapt -------------------------------------------------------------------
def estimator_has_parameter(name, fmu_dir=None) -> bool:
    """Whether the built SeaSquirtEstimator FMU declares parameter ``name``."""
    from fmpy import read_model_description

    from ..master import resolve_fmu

    description = read_model_description(str(resolve_fmu("SeaSquirtEstimator", fmu_dir)))
    return any(v.name == name for v in description.modelVariables)


def excitation_readapt(context) -> StudyReport:
    if not estimator_has_parameter("corruption_time", context.fmu_dir):
        claim = Claim("the controller correctly added excitation to the depth command to allow "
                      "adaptation when it was necessary", "Section 6.2.2, Figs. 6.11, 6.12",
                      "not run", "not run",
                      "The built SeaSquirtEstimator has no corruption_time parameter yet "
                      "(being added by the estimator's owner); rebuild the FMUs and re-run.")
        return StudyReport("excitation-readapt", "Re-adaptation with added excitation "
                           "(Figs. 6.11, 6.12)", "Not run.", [claim], context.figures,
                           context.data)
    stop = context.sized(340.0, 50.0)
    corrupted_at = context.sized(150.0, 25.0)  # [s] t2
    learn = run(_autonomous_scenario(context.sized(None, 40.0)), context, "learning")
    good = {f"{p}_initial": float(learn[f"estimator_depth.{p}"][-1]) for p in PARAMETERS}
    good_heading = {f"{p}_initial": float(learn[f"estimator_heading.{p}"][-1])
                    for p in PARAMETERS}
    schedule = schedule_text([(0, 5, 0, 1.68), (60, 5, 30, 1.68), (110, 5, 0, 1.68),
                              (200, 5, -30, 1.68), (260, 5, 0, 1.68)])
    corruption = " ".join(f"{v:g}" for v in CORRUPTED)
    scenario = variant(_autonomous_scenario(), "excitation-readapt", stop_time=stop,
                       parameters={"mission": {"schedule": schedule},
                                   "plant": {"initial_speed": 2.0},
                                   "estimator_depth": {**good, "corruption_time": corrupted_at,
                                                       "corruption_estimates": corruption},
                                   "estimator_heading": good_heading})
    result = run(scenario, context, "run")
    time = result.time
    adapting = result["estimator_depth.adapting"] > 0.5
    exciting = result["estimator_depth.exciting"] > 0.5
    after = time >= corrupted_at
    t_off = float(time[np.flatnonzero(~adapting & (time < corrupted_at))[0]]) \
        if np.any(~adapting & (time < corrupted_at)) else math.nan
    t3 = float(time[np.flatnonzero(exciting & after)[0]]) if np.any(exciting & after) else math.nan
    fbi = [t for t in _fbi_times(result) if t > corrupted_at]
    t4 = fbi[0] if fbi else math.nan
    stopped = np.flatnonzero(after & (time > (t3 if math.isfinite(t3) else stop)) & ~exciting
                             & ~adapting)
    t5 = float(time[stopped[0]]) if len(stopped) else math.nan
    depth_error = result["plant.depth"] - result["mission.depth_command"]
    before = segment(time, corrupted_at - 50.0, corrupted_at)
    late = segment(time, stop - 40.0, stop)
    values = dict(t1=t_off, t3=t3, delay=t3 - corrupted_at, t4=t4, t5=t5,
                  c_after_fbi=float(result["estimator_depth.c"][np.searchsorted(time, t4)])
                  if math.isfinite(t4) else math.nan,
                  c_before=float(result["estimator_depth.c"][np.searchsorted(
                      time, corrupted_at - 1.0)]),
                  err_before=float(np.std(depth_error[before])),
                  err_late=float(np.std(depth_error[late])))
    write_columns(context.csv_path("events"), {"event": ["t1", "t3", "t4", "t5"],
                                               "time [s]": [t_off, t3, t4, t5]})
    _channel_figure(context, "fig6-11", result, "depth",
                    "Fig. 6.11: depth control with parameter change at 150 s (dashes: heading "
                    "changes)", marks=(60.0, 110.0, 200.0, 260.0))
    _estimates_figure(context, "fig6-12", result, "estimator_depth",
                      "Figs. 6.12a, 6.12b: depth estimates (t2 = 150 s corruption)",
                      marks=(("t1", t_off), ("t2", corrupted_at), ("t3", t3), ("t4", t4),
                             ("t5", t5)))
    claims = [
        Claim("adaptation was turned off (flat region) at time t1 (i.e. 20 seconds after the "
              "last command change)", "Section 6.2.2, Fig. 6.12",
              "adaptation first off at {t1:.1f} s", "yes" if math.isfinite(t_off) else "no",
              "", values),
        Claim("As was desired the controller correctly added excitation to the depth command to "
              "allow adaptation when it was necessary ... The time delay between when the "
              "parameter estimates were changed and when the excitation was added is due to the "
              "fact that the residual average was used", "Section 6.2.2, Fig. 6.11",
              "estimates corrupted at 150 s; excitation on at {t3:.1f} s (delay {delay:.1f} s)",
              "yes" if math.isfinite(t3) and t3 > corrupted_at + 0.2 else "no", "", values),
        Claim("the fast buoyancy identification re-adjusts the buoyancy estimate, c, to nearly "
              "the correct value at time t4", "Section 6.2.2, Fig. 6.12a",
              ("FBI after the corruption at {t4:.1f} s: c -> {c_after_fbi:.2f} lbf (before the "
               "corruption {c_before:.2f} lbf)") if math.isfinite(t4) else
              "no FBI correction after the corruption (before it c was {c_before:.2f} lbf)",
              "yes" if math.isfinite(t4) and abs(values["c_after_fbi"] - values["c_before"]) < 0.3
              else ("partly" if math.isfinite(t4) else "no"),
              "" if math.isfinite(t4) else
              "No FBI correction fires after the corruption in this run: the excitation keeps "
              "the reference moving, and a quiet 16 s window with a constant reference is "
              "needed. The EKF brings c back by itself (final c {:.2f} lbf).".format(
                  float(result["estimator_depth.c"][-1])), values),
        Claim("At time t5 the parameter estimates had converged sufficiently ... and adaptation "
              "and excitation was stopped ... the tracking performance ... after t5 [is] "
              "approximately the same as it was before the parameter estimates were changed",
              "Section 6.2.2, Figs. 6.11, 6.12",
              "excitation and adaptation off at {t5:.1f} s; depth error std 100-150 s "
              "{err_before:.3f} ft, last 40 s {err_late:.3f} ft",
              "yes" if math.isfinite(t5) and values["err_late"] < 2 * values["err_before"] + 0.02
              else "partly", "", values),
    ]
    return StudyReport("excitation-readapt", "Re-adaptation with added excitation (Figs. 6.11, "
                       "6.12)",
                       "Good initial estimates (the autonomous run's final ones), constant 5 ft "
                       "depth command at 2 ft/s with heading changes; the depth estimates are "
                       "set to (0, .5, 0, .01, -1) at 150 s (estimator parameters "
                       "corruption_time, corruption_estimates).",
                       claims, context.figures, context.data)


# -- safety-net-limits --------------------------------------------------------------------
def _heading_segment_scenario(limit, duration, name, robust_only=False):
    # heading steps inside each segment; depth held by the fixed-gain robust law so the
    # heading channel is studied alone
    rows = [(0, 5, 0, 1.68), (10, 5, 30, 1.68), (35, 5, -30, 1.68)]
    if duration > 60:
        rows += [(60, 5, 30, 1.68), (85, 5, 0, 1.68)]
    fmus = {"controller_depth": "RobustController"}
    if robust_only:
        fmus["controller_heading"] = "RobustController"
    return variant(_autonomous_scenario(), name, stop_time=duration,
                   parameters={"mission": {"schedule": schedule_text(rows)},
                               "plant": {"initial_speed": 2.0},
                               "estimator_heading": {"safety_net_limit": float(limit)}},
                   fmus=fmus)


def safety_net_segment_metrics(result):
    """Share of samples on the robust law and mean |heading error| of one segment."""
    robust = result["controller_heading.robust_active"] > 0.5
    error = np.mod(result["plant.heading"] - result["mission.heading_command"] + 180, 360) - 180
    return dict(robust_share=float(np.mean(robust)),
                mean_abs_error=float(np.mean(np.abs(error))))


def safety_net_limits(context) -> StudyReport:
    cases = list(TABLE_6_1) + [(340.0, 440.0, 18.0)]
    results, rows = {}, {"start [s]": [], "end [s]": [], "limit [deg]": [], "robust_share": [],
                         "mean_abs_error [deg]": []}
    for start, end, limit in cases:
        key = f"limit-{limit:g}"
        duration = context.sized(end - start, 20.0)
        result = run(_heading_segment_scenario(limit, duration, key), context, key)
        results[limit] = (start, result)
        m = safety_net_segment_metrics(result)
        for column, value in zip(rows, (start, end, limit, m["robust_share"],
                                        m["mean_abs_error"])):
            rows[column].append(value)
    robust = run(_heading_segment_scenario(18.0, context.sized(60.0, 40.0), "robust-only",
                                           robust_only=True), context, "robust-only")
    steady = segment(robust.time, 25.0, 35.0)
    robust_error = float(np.mean(robust["plant.heading"][steady]
                                 - robust["mission.heading_command"][steady]))
    write_columns(context.csv_path("table-6-1"), rows)
    figure, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for limit, (start, result) in results.items():
        if limit == 18.0:
            continue
        t = result.time + start
        axes[0].step(t, result["mission.heading_command"], "k", where="post", linewidth=0.7)
        axes[0].plot(t, result["plant.heading"], "C0", linewidth=0.9)
        axes[1].plot(t, result["controller_heading.robust_active"], "C3", linewidth=0.8)
        for axis in axes:
            axis.axvline(start, color="0.5", linestyle="--", linewidth=0.7)
        axes[0].annotate(f"{limit:g} deg", (start + 2, 40), fontsize=7)
    axes[0].set_ylabel("heading [deg]")
    axes[1].set_ylabel("robust active")
    axes[1].set_xlabel("time [s] (segments run separately, placed at Table 6.1's times)")
    axes[0].set_title("Fig. 6.13: heading control with the safety-net limits of Table 6.1",
                      fontsize=9)
    context.save_figure(figure, "fig6-13")
    share = {limit: rows["robust_share"][i] for i, limit in enumerate(rows["limit [deg]"])}
    error = {limit: rows["mean_abs_error [deg]"][i] for i, limit in enumerate(rows["limit [deg]"])}
    values = {f"share_{str(k).replace('.', '_')}": v for k, v in share.items()}
    values.update({f"error_{str(k).replace('.', '_')}": v for k, v in error.items()})
    values["robust_error"] = robust_error
    small = [share[k] for k in (0.05, 0.2, 3.0)]
    values["small_min"] = min(small)
    claims = [
        Claim("Since the safety net limits were set to values less than or equal to 3 degrees "
              "for the first 180 seconds of the run ... the response for this time period is "
              "almost completely determined by the robust controller", "Section 6.2.2, Fig. "
              "6.13, Table 6.1",
              "share of samples on the robust law: 0.05 deg {share_0_05:.2f}, 0.2 deg "
              "{share_0_2:.2f}, 3 deg {share_3_0:.2f}, 6 deg {share_6_0:.2f}, 10 deg "
              "{share_10_0:.2f}, 18 deg {share_18_0:.2f}",
              "yes" if values["small_min"] >= 0.8 else ("partly" if values["small_min"] >= 0.5
                                                        else "no"),
              "Each Table 6.1 segment is run separately from reset heading estimates (0, .5, 0, "
              "0, 0) at 2 ft/s, which is what the thesis's resets every 60 s amount to; the "
              "depth channel is held by the fixed-gain law.", values),
        Claim("The miscalibration of the thrusters caused the robust controller to have a "
              "steady-state error of about 5 to 10 degrees", "Section 6.2.2",
              "robust law alone, 0.5 lbf starboard set-point error: steady-state heading error "
              "{robust_error:.2f} deg",
              "yes" if 4.0 <= abs(robust_error) <= 11.0 else "no",
              "The robust law has no bias term, so its steady error is the thrust mismatch / kp "
              "= 0.5 lbf / 0.0305 lbf/deg = 16.4 deg, as measured. The thesis's 5 to 10 deg "
              "implies a stiffer robust heading law (kp ~ .05 to .1 lbf/deg) than the one "
              "designed here at poles .85, .9 on HEADING_NOMINAL, or a smaller effective "
              "mismatch; its gains are not published." if not 4.0 <= abs(robust_error)
              <= 11.0 else "", values),
        Claim("the heading response greatly improves for the last two step command changes when "
              "the parameter estimates had converged sufficiently to allow adaptive control",
              "Section 6.2.2, Fig. 6.13",
              "mean |heading error|: 0.05 deg {error_0_05:.1f}, 3 deg {error_3_0:.1f}, 10 deg "
              "{error_10_0:.1f}, 18 deg {error_18_0:.1f} deg",
              "yes" if error[10.0] < error[0.05] else "no", "", values),
        Claim("the limit should be chosen larger than 10 degrees. The normal value used for the "
              "safety net limits ... was 18 degrees", "Section 6.2.2",
              "robust share at 18 deg {share_18_0:.2f}, mean |error| {error_18_0:.1f} deg",
              "yes" if share[18.0] < 0.3 else "partly", "", values),
    ]
    return StudyReport("safety-net-limits", "Safety-net limits (Fig. 6.13, Table 6.1)",
                       "Heading PP from reset estimates with each heading safety-net limit of "
                       "Table 6.1 (and the normal 18 deg), one run per segment, 2 ft/s, 0.5 lbf "
                       "starboard miscalibration; plus the robust law alone.",
                       claims, context.figures, context.data)
