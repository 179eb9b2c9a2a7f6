"""Section 4.1 (FBI) and 4.2 studies: the FMUs on the six-dof plant, depth only.

The thesis ran Section 4.2 on its six-degree-of-freedom simulation with the EKF,
quantization (.7 in) and, per study, noise, a sinusoidal thrust disturbance or poor
initial estimates. Here each controller FMU runs in the tethered-base scenario (six-dof,
horizontal thrusters off) with the thesis's simulation settings: no thruster
miscalibration, net buoyancy 1 lbf (Section 4.2.3), random depth steps for learning and
a final 5 -> 6 ft step for the comparison. The initial-convergence and converged studies
are the two ends of the same runs, as in the thesis ("the response after parameter
convergence shown in Figure 4.4 was obtained by continuing the simulation in Figures
4.9a and 4.9b").

The settings, the comparison schedule and the instruments the five studies
share are in :mod:`seasquirt.studies.chapter4_runs`; this module re-exports
the names it always had (``LAWS``, ``Timeline``, ``learning_scenario``, ...).
"""

from __future__ import annotations

import math

import numpy as np

from .chapter4_runs import (FULL, LAWS, PARAMETERS, SHORT, SIMULATION_PLANT, Timeline,  # noqa: F401
                            convergence_time, fbi_time, final_estimate, learning_scenario,
                            plot_estimates, plot_thrusts, step_segment_metrics)
from .common import (Claim, StudyReport, plot_depths, random_depth_schedule, run, schedule_text,
                     segment, variant, write_columns)

__all__ = ["LAWS", "Timeline", "FULL", "SHORT", "learning_scenario", "step_segment_metrics",
           "fast_buoyancy_id", "controllers_converged", "controllers_noise",
           "disturbance_rejection", "initial_convergence"]

# -- fast-buoyancy-id -----------------------------------------------------------
def fast_buoyancy_id(context) -> StudyReport:
    stop = context.sized(500.0, 40.0)
    rng = np.random.default_rng(11)
    schedule = schedule_text(random_depth_schedule(rng, stop, start_depth=5.0, dwell=(30.0, 50.0)))
    results = {}
    for label, enabled in (("without FBI", False), ("with FBI", True)):
        scenario = learning_scenario("PP", f"fbi-{'on' if enabled else 'off'}", stop=stop,
                                     estimator={"fbi_enable": enabled}, schedule=schedule)
        results[label] = run(scenario, context, "with-fbi" if enabled else "without-fbi")
    tolerance = {"b1": 0.002, "a1": 0.05, "a2": 0.1, "b2": 0.005, "c": 0.2}
    values = {}
    for label, key in (("without FBI", "off"), ("with FBI", "on")):
        result = results[label]
        times = {name: convergence_time(result, name, tolerance[name]) for name in PARAMETERS}
        values[f"t_c_{key}"] = times["c"]
        values[f"t_all_{key}"] = max(times.values())
        values[f"c_{key}"] = final_estimate(result, "c")
        values[f"b2_{key}"] = final_estimate(result, "b2")
        values[f"a1_{key}"] = final_estimate(result, "a1")
    values["t1"] = fbi_time(results["with FBI"])
    values["ratio"] = values["t_all_on"] / values["t_all_off"]
    values["ratio_c"] = values["t_c_on"] / values["t_c_off"]
    plot_estimates(context, "without", {"without FBI": results["without FBI"]}, stop,
                    "Fig. 4.3a: parameter convergence without fast buoyancy id")
    plot_estimates(context, "with", {"with FBI": results["with FBI"]}, stop / 2,
                    "Fig. 4.3b: parameter convergence with fast buoyancy id (half the time "
                    "scale)", marks={"t1": values["t1"]})
    holds = "yes" if values["ratio_c"] <= 0.6 else ("partly" if values["ratio_c"] < 1.0
                                                    else "no")
    claims = [
        Claim("the parameters with the improved buoyancy identification method converge to "
              "approximately the same value as those [without it] in half the time",
              "Section 4.1, Figs. 4.3a, 4.3b",
              "c within 0.2 lbf of its final value for good: {t_c_off:.0f} s without FBI, "
              "{t_c_on:.0f} s with (ratio {ratio_c:.2f}); every estimate within its band: "
              "{t_all_off:.0f} s vs {t_all_on:.0f} s; final c {c_off:.2f} vs {c_on:.2f} lbf, "
              "b2 {b2_off:.4f} vs {b2_on:.4f}, a1 {a1_off:.3f} vs {a1_on:.3f}",
              holds,
              ("" if holds == "yes" else
               f"Same final values, yes; half the time, not here: the EKF alone (Q_c = 1) "
               f"already finds c within {values['t_c_off']:.0f} s, so FBI has little to speed "
               f"up. ") + ("The slow drift of a2 and a1 on the six-dof plant (quadratic "
                           "heave drag only, a1 -> 1) means no run has all five estimates "
                           "settled within its bands before the end. "
                           if max(values["t_all_off"], values["t_all_on"]) > 0.9 * stop
                           else "") +
              "Bands: b1 .002, a1 .05, a2 .1, b2 .005, c .2 lbf; the thesis does not say how "
              "it judged convergence.", values),
        Claim("FBI occurs at time t1", "Fig. 4.3b", "first FBI correction at {t1:.1f} s",
              "yes" if math.isfinite(values["t1"]) else "no", "", values),
    ]
    return StudyReport("fast-buoyancy-id", "Fast buoyancy identification (Figs. 4.3a, 4.3b)",
                       f"Adaptive PP on the six-dof plant from the poor start, random depth "
                       f"steps, {stop:.0f} s, with and without FBI (estimator parameter "
                       f"`fbi_enable`), identical commands.",
                       claims, context.figures, context.data)


# -- the converged / initial comparison runs -------------------------------------
def _comparison_runs(context, plant=None, seed=1, stem="", laws=("PP", "LQG", "SM"), raw=False):
    timeline = context.sized(FULL, SHORT)
    stop = timeline.stop
    results = {}
    for law in laws:
        scenario = learning_scenario(law, f"{law.lower()}{stem}", stop=stop, plant=plant,
                                     seed=seed, timeline=timeline)
        results[law] = run(scenario, context, f"{law.lower()}{stem}")
    if raw:
        scenario = learning_scenario("PP", f"pp-raw{stem}", stop=stop, plant=plant, raw=True,
                                     seed=seed, timeline=timeline)
        results["PP raw"] = run(scenario, context, f"pp-raw{stem}")
    return results


def controllers_converged(context) -> StudyReport:
    timeline = context.sized(FULL, SHORT)
    results = _comparison_runs(context, raw=True)
    metrics = {law: step_segment_metrics(r, timeline.step_at, timeline.stop)
               for law, r in results.items()}
    rows = {"controller": list(metrics), **{k: [m[k] for m in metrics.values()]
                                            for k in next(iter(metrics.values()))}}
    write_columns(context.csv_path("metrics"), rows)
    plot_depths(context, "depth", {k: results[k] for k in LAWS}, timeline.step_at - 5,
                timeline.stop,
                "Fig. 4.4: controllers after parameter convergence (quantization only)")
    plot_thrusts(context, "thrust", results, timeline.step_at - 5, timeline.stop,
                  "Fig. 4.5: thrust commands; PP raw = PP fed the measured depth and its "
                  "first difference")
    values = {}
    for law, m in metrics.items():
        key = law.lower().replace(" ", "_")
        for name in ("settle", "overshoot", "chatter", "thrust_std"):
            values[f"{key}_{name}"] = m[name]
    adaptive = [metrics[k] for k in LAWS]
    values["settle_spread"] = max(m["settle"] for m in adaptive) - min(m["settle"] for m in adaptive)
    values["chatter_max"] = max(m["chatter"] for m in adaptive)
    values["chatter_ratio"] = metrics["PP raw"]["chatter"] / values["chatter_max"]
    similar = values["settle_spread"] <= 2.0 and all(m["overshoot"] < 10 for m in adaptive)
    claims = [
        Claim("Since all the adaptive controllers have been designed to meet the same "
              "performance specifications, it is not surprising that they all behave in a "
              "similar fashion after the parameters have converged", "Section 4.2.1, Fig. 4.4",
              "5 -> 6 ft step at 330 s: settling PP {pp_settle:.1f} s, LQG {lqg_settle:.1f} s, "
              "SM {sm_settle:.1f} s (spread {settle_spread:.1f} s); overshoot PP "
              "{pp_overshoot:.1f} %, LQG {lqg_overshoot:.1f} %, SM {sm_overshoot:.1f} %",
              "yes" if similar else "partly",
              "Converged = after 300 s of random steps from the poor start (same run as "
              "initial-convergence).", values),
        Claim("there is almost no noticeable difference in the control action of the 3 adaptive "
              "controllers using the KF state estimates, [while PP fed the measured depth and "
              "its first difference] shows considerable chattering due to the unfiltered "
              "quantization noise", "Section 4.2.1, Fig. 4.5",
              "mean |thrust change| per sample: PP {pp_chatter:.3f}, LQG {lqg_chatter:.3f}, SM "
              "{sm_chatter:.3f}, PP raw {pp_raw_chatter:.3f} lbf ({chatter_ratio:.1f} x the "
              "largest adaptive one)",
              "yes" if values["chatter_ratio"] >= 3 else (
                  "partly" if values["chatter_ratio"] > 1.5 else "no"),
              "PP raw keeps the EKF's parameter estimates and only replaces its states, as "
              "Fig. 4.5d does.", values),
    ]
    return StudyReport("controllers-converged", "Controllers after parameter convergence "
                       "(Figs. 4.4, 4.5)",
                       "PP, LQG and SM FMUs (and PP fed the raw measurement) on the six-dof "
                       "plant, EKF from the poor start, net buoyancy 1 lbf, quantization only, "
                       "random steps for 300 s, then 5 ft and a 5 -> 6 ft step at 330 s.",
                       claims, context.figures, context.data)


def controllers_noise(context) -> StudyReport:
    timeline = context.sized(FULL, SHORT)
    seeds = context.sized((1, 2, 3), (1,))
    noise = 0.1  # [ft] standard deviation ("a variance of .1 ft", read as a std, docs/design.md)
    per_seed = []
    first = None
    for seed in seeds:
        results = _comparison_runs(context, plant={"depth_noise_std": noise}, seed=seed,
                                   stem=f"-noise-seed{seed}")
        first = first or results
        per_seed.append({law: step_segment_metrics(r, timeline.step_at, timeline.stop)
                         for law, r in results.items()})
    rows = {"seed": [], "controller": [], "depth_std": [], "thrust_std": [], "settle": []}
    for seed, metrics in zip(seeds, per_seed):
        for law, m in metrics.items():
            rows["seed"].append(seed)
            rows["controller"].append(law)
            for key in ("depth_std", "thrust_std", "settle"):
                rows[key].append(m[key])
    write_columns(context.csv_path("metrics"), rows)
    mean = {law: {k: float(np.mean([m[law][k] for m in per_seed]))
                  for k in ("depth_std", "thrust_std")} for law in LAWS}
    lo, hi = timeline.step_at - 5, timeline.stop
    plot_depths(context, "sm", {"SM": first["SM"]}, lo, hi,
                "Fig. 4.6a: SM after convergence, noise std 0.1 ft")
    plot_depths(context, "pp-lqg", {"PP": first["PP"], "LQG": first["LQG"]}, lo, hi,
                "Fig. 4.6b: PP and LQG after convergence, noise std 0.1 ft", reference=False)
    plot_thrusts(context, "thrust", first, lo, hi,
                  "Fig. 4.7: thrust commands corresponding to Figs. 4.6a and 4.6b")
    values = {f"{law.lower()}_{k}": v for law, m in mean.items() for k, v in m.items()}
    values["seeds"] = len(seeds)
    lqg_worse_depth = mean["LQG"]["depth_std"] > max(mean["PP"]["depth_std"],
                                                     mean["SM"]["depth_std"])
    lqg_worse_thrust = mean["LQG"]["thrust_std"] > max(mean["PP"]["thrust_std"],
                                                       mean["SM"]["thrust_std"])
    claims = [
        Claim("the LQG design causes more depth oscillations than the other two methods for "
              "the same noise level", "Section 4.2.2, Figs. 4.6a, 4.6b",
              "depth std about 6 ft over the last 20 s (mean of {seeds:.0f} seeds): PP "
              "{pp_depth_std:.4f}, LQG {lqg_depth_std:.4f}, SM {sm_depth_std:.4f} ft",
              "yes" if lqg_worse_depth else "no",
              "Noise std 0.1 ft added before the 10-bit A/D.", values),
        Claim("The control action of the LQG is more oscillatory than that of the "
              "pole-placement and sliding mode controllers", "Section 4.2.2, Fig. 4.7",
              "thrust std over the last 20 s: PP {pp_thrust_std:.3f}, LQG {lqg_thrust_std:.3f}, "
              "SM {sm_thrust_std:.3f} lbf",
              "yes" if lqg_worse_thrust else "no",
              "Our LQG (Q = diag(4, 1), R = .15) has lower gains than PP (K1 4.8 vs 14.3), so "
              "it passes less noise to the thrust; the thesis's weights are not published."
              if not lqg_worse_thrust else "", values),
        Claim("The SM and PP performance is again almost the same, but the PP actuator "
              "commands have better characteristics (less oscillations)", "Section 4.2.2, "
              "Fig. 4.7",
              "thrust std PP {pp_thrust_std:.3f} vs SM {sm_thrust_std:.3f} lbf; depth std PP "
              "{pp_depth_std:.4f} vs SM {sm_depth_std:.4f} ft",
              "yes" if mean["PP"]["thrust_std"] < mean["SM"]["thrust_std"] else "no", "",
              values),
    ]
    return StudyReport("controllers-noise", "Controllers with sensor noise (Figs. 4.6, 4.7)",
                       f"As controllers-converged with depth noise std {noise} ft, seeds "
                       f"{list(seeds)}; the parameters converge with the noise present.",
                       claims, context.figures, context.data)


def disturbance_rejection(context) -> StudyReport:
    period = 30.0  # [s] a low-frequency wave
    timeline = context.sized(FULL, SHORT)
    stop = context.sized(150.0, 40.0)
    plant = {"net_buoyancy": 0.0}
    results, learned = {}, {}
    for law in LAWS:
        learn = run(learning_scenario(law, f"{law.lower()}-learn", stop=timeline.learn_end,
                                      plant=plant, timeline=timeline),
                    context, f"{law.lower()}-learn")
        learned[law] = {f"{p}_initial": final_estimate(learn, p) for p in PARAMETERS}
        frozen = {**learned[law], "hold_time": 0.2, "residual_limit": 1e3,
                  "excitation_enable": False, "fbi_enable": False}
        scenario = learning_scenario(law, f"{law.lower()}-disturbed", stop=stop,
                                     plant={**plant, "thrust_disturbance_amplitude": 1.0,
                                            "thrust_disturbance_period": period},
                                     estimator=frozen, schedule="0 5 0 0")
        results[law] = run(scenario, context, f"{law.lower()}-disturbed")
    open_loop = variant("tethered-base", "open-loop", stop_time=stop,
                        parameters={"plant": {**SIMULATION_PLANT, **plant,
                                              "thrust_disturbance_amplitude": 1.0,
                                              "thrust_disturbance_period": period}},
                        remove=("estimator_depth", "controller_depth"))
    results["open loop"] = run(open_loop, context, "open-loop")
    late = {k: segment(r.time, stop - 2 * period, stop) for k, r in results.items()}
    p2p = {k: float(np.ptp(r["plant.depth"][late[k]])) for k, r in results.items()}
    write_columns(context.csv_path("metrics"), {"case": list(p2p), "depth_peak_to_peak [ft]":
                                                list(p2p.values())})
    plot_depths(context, "depth", results, 0, stop,
                 f"Fig. 4.8: depth under a 1 lbf sinusoidal thrust disturbance (period "
                 f"{period:.0f} s), adaptation stopped", reference=False)
    values = {f"{k.lower().replace(' ', '_')}_p2p": v for k, v in p2p.items()}
    closed = [p2p[k] for k in LAWS]
    values["ratio"] = p2p["open loop"] / max(closed)
    lqg_worst = p2p["LQG"] > max(p2p["PP"], p2p["SM"])
    claims = [
        Claim("the disturbance rejection of the PP and SM controllers was somewhat better than "
              "that of the LQG controller", "Section 4.2.2, Fig. 4.8",
              "depth peak-to-peak over the last two periods: PP {pp_p2p:.3f}, LQG {lqg_p2p:.3f}, "
              "SM {sm_p2p:.3f} ft",
              "yes" if lqg_worst else ("partly" if min(p2p["PP"], p2p["SM"]) < p2p["LQG"]
                                       else "no"),
              "" if max(closed) < 0.5 else
              "All three reject the wave far less than their gains suggest (PP K1 ~ 6 lbf/ft "
              "would hold 1 lbf to ~0.2 ft): the EKF's prediction does not know the "
              "disturbance, and with R = 10 its state estimates follow the measured depth "
              "slowly, so the laws act late on estimated states that lag the vehicle. The "
              "six-dof vehicle also has no linear heave damping at zero speed (identified a1 "
              "~ 1).", values),
        Claim("The open loop response of the Sea Squirt is included to demonstrate the effect a "
              "1 pound sinusoid thrust command would have on the depth if no feedback control "
              "was used", "Section 4.2.2, Fig. 4.8",
              "open loop peak-to-peak {open_loop_p2p:.2f} ft, {ratio:.0f} x the worst closed loop",
              "yes" if values["ratio"] > 3 else "partly",
              "Open loop: no controller, zero thrust, neutral buoyancy.", values),
    ]
    return StudyReport("disturbance-rejection", "Sinusoidal thrust disturbance (Fig. 4.8)",
                       f"Each law first learns for 300 s (random steps, neutral buoyancy); "
                       f"its final estimates then start a {stop:.0f} s run at 5 ft with a 1 lbf "
                       f"sinusoidal vertical force of period {period:.0f} s, adaptation stopped "
                       f"(hold_time 0.2 s, no excitation, no FBI); plus the open loop.",
                       claims, context.figures, context.data)


def initial_convergence(context) -> StudyReport:
    results = _comparison_runs(context)
    window = 80.0
    values, rows = {}, {"controller": [], "tracking_iae": [], "max_error": [], "fbi_time": [],
                        "c_jump": [], **{p: [] for p in PARAMETERS}}
    for law, result in results.items():
        mask = result.time < window
        error = result["plant.depth"][mask] - result["estimator_depth.desired"][mask]
        iae = float(np.sum(np.abs(error)) * 0.2)
        t1 = fbi_time(result)
        c = result["estimator_depth.c"]
        jump = float(c[np.searchsorted(result.time, t1)] - c[np.searchsorted(result.time, t1) - 1]) \
            if math.isfinite(t1) else math.nan
        rows["controller"].append(law)
        rows["tracking_iae"].append(iae)
        rows["max_error"].append(float(np.max(np.abs(error))))
        rows["fbi_time"].append(t1)
        rows["c_jump"].append(jump)
        for p in PARAMETERS:
            rows[p].append(final_estimate(result, p))
        key = law.lower()
        values[f"{key}_iae"], values[f"{key}_t1"], values[f"{key}_jump"] = iae, t1, jump
        values[f"{key}_max"] = float(np.max(np.abs(error)))
        for p in ("a1", "b2", "c"):
            values[f"{key}_{p}"] = final_estimate(result, p)
    write_columns(context.csv_path("metrics"), rows)
    plot_depths(context, "sm", {"SM": results["SM"]}, 0, window,
                 "Fig. 4.9a: SM during initial parameter convergence")
    plot_depths(context, "pp-lqg", {"PP": results["PP"], "LQG": results["LQG"]}, 0, window,
                 "Fig. 4.9b: PP and LQG during initial parameter convergence")
    plot_estimates(context, "estimates", results, window,
                    "Figs. 4.10a-c: parameter estimates (first 80 s)",
                    marks={f"t1 {k}": values[f"{k.lower()}_t1"] for k in LAWS})
    best = min(LAWS, key=lambda k: values[f"{k.lower()}_iae"])
    values["spread_c"] = float(np.ptp([values[f"{k.lower()}_c"] for k in LAWS]))
    values["spread_b2"] = float(np.ptp([values[f"{k.lower()}_b2"] for k in LAWS]))
    values["spread_a1"] = float(np.ptp([values[f"{k.lower()}_a1"] for k in LAWS]))
    fbi_all = all(math.isfinite(values[f"{k.lower()}_t1"]) for k in LAWS)
    sm_first = fbi_all and values["sm_t1"] < min(values["pp_t1"], values["lqg_t1"])
    claims = [
        Claim("The performance of all of the adaptive controllers in this simulation is almost "
              "the same with the sliding mode performing slightly better than the others",
              "Section 4.2.3, Figs. 4.9a, 4.9b",
              "IAE of depth about the reference trajectory, first 80 s: PP {pp_iae:.1f}, LQG "
              "{lqg_iae:.1f}, SM {sm_iae:.1f} ft s; max error PP {pp_max:.2f}, LQG {lqg_max:.2f}, "
              "SM {sm_max:.2f} ft",
              "yes" if best == "SM" else "partly",
              "" if best == "SM" else f"{best} tracks best here; SM is not the best in this "
              "replication.", values),
        Claim("The large correction in the buoyancy estimate, c, (at time t1) ... demonstrates "
              "the effectiveness of the fast buoyancy identification", "Section 4.2.3, Fig. 4.10",
              "first FBI: PP {pp_t1:.1f} s (c jump {pp_jump:+.2f} lbf), LQG {lqg_t1:.1f} s "
              "({lqg_jump:+.2f}), SM {sm_t1:.1f} s ({sm_jump:+.2f})",
              "yes" if fbi_all else "partly", "", values),
        Claim("The FBI occurs at a different time for the SM controller than for the PP and LQG "
              "controllers because the SM controller caused less depth oscillations during the "
              "first step command", "Section 4.2.3",
              "FBI times as above: SM {sm_t1:.1f} s vs PP {pp_t1:.1f} s, LQG {lqg_t1:.1f} s",
              "yes" if sm_first else "no", "" if sm_first else
              "SM's FBI is not the earliest here: FBI needs a quiet 16 s window while the "
              "estimator still adapts, and which law offers it first depends on the start-up "
              "transient, which here is largely the common robust fallback (b2 below the "
              "design floor).", values),
        Claim("all parameter estimates converge to the same values", "Section 4.2.3",
              "final (370 s) spread across the three laws: a1 {spread_a1:.3f}, b2 "
              "{spread_b2:.4f}, c {spread_c:.2f} lbf (c: PP {pp_c:.2f}, LQG {lqg_c:.2f}, SM "
              "{sm_c:.2f})",
              "yes" if values["spread_c"] < 0.3 and values["spread_a1"] < 0.05 else "partly",
              "", values),
    ]
    return StudyReport("initial-convergence", "Initial parameter convergence (Figs. 4.9, 4.10)",
                       "The runs of controllers-converged (PP, LQG, SM from (0, .5, 0, 0, 0), "
                       "net buoyancy 1 lbf, quantization only), first 80 s.",
                       claims, context.figures, context.data)
