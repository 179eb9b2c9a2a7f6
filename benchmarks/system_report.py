"""Markdown of bench_system's document: rendering only, no measuring."""

from __future__ import annotations

LABELS = {"master_recorded": "project master, Gauss-Seidel, recording every output",
          "master": "project master, Gauss-Seidel",
          "master_jacobi": "project master, Jacobi",
          "fmpy_master": "plain fmpy FMU2Slave master, Gauss-Seidel",
          "floor_master": "FMI floor (pass-through FMUs), project master",
          "floor_master_jacobi": "FMI floor, project master, Jacobi",
          "floor_fmpy_master": "FMI floor, plain fmpy master",
          "libcosim": "libcosim, same FMUs", "floor_libcosim": "FMI floor, libcosim",
          "master_plant_step_0.05": "project master, plant internal_step = 0.05 s",
          "in_process": "slave classes in process, no FMI"}


def _systems(d: dict) -> list:
    us, rtf = d["us_per_step"], d["real_time_factor"]
    lines = ["| system | CPU us per 0.2 s step | wall us per step | real-time factor (CPU) |",
             "|---|---:|---:|---:|"]
    for name, label in LABELS.items():
        if name in us:
            lines.append(f"| {label} | {us[name]:.1f} | {d['wall_us_per_step'][name]:.1f} | "
                         f"{rtf[name]:.0f} |")
    return lines


def _parts(d: dict) -> list:
    """Issue 14's table: per part, the project master beside the plain fmpy master."""
    p = d["parts_us_per_step"]
    lines = ["| part (us per 0.2 s step) | project master | plain fmpy FMU2Slave master |",
             "|---|---:|---:|"]
    for key in p["master"]:
        lines.append(f"| {key} | {p['master'][key]:.1f} | {p['fmpy_master'][key]:.1f} |")
    for key in ("total", "inside FMI calls", "master's own Python",
                "total, uninstrumented run"):
        lines.append(f"| floor (do-nothing FMUs): {key} | {p['floor_master'][key]:.1f} | "
                     f"{p['floor_fmpy_master'][key]:.1f} |")
    return lines


def _campaign(c: dict) -> list:
    lines = [f"Campaign: {c['missions']} missions of {c['mission_time_s']:g} s on a "
             "loopback LocalCluster:", "",
             "| workers | wall [s] | s per mission | missions per minute |",
             "|---:|---:|---:|---:|"]
    for workers in (1, 2):
        w = c[f"workers_{workers}"]
        lines.append(f"| {workers} | {w['wall_s']:.1f} | {w['s_per_mission']:.2f} | "
                     f"{w['missions_per_minute']:.1f} |")
    lines += ["", f"Parallel efficiency 1 -> 2 workers: {c['parallel_efficiency_1_to_2']:.2f} "
              f"(speed-up {c['speedup_1_to_2']:.2f}); 1000 missions on 2 workers: "
              f"{c['extrapolated_1000_missions_2_workers_s'] / 60:.1f} min extrapolated."]
    return lines


def _hot_spots(d: dict) -> list:
    lines = ["cProfile hot spots (own time; cProfile inflates call-heavy code):", ""]
    for area, entry in d["profile_hot_spots"].items():
        lines.append(f"- **{area}** ({entry['profiled_own_us_per_step']:.0f} us/step profiled): "
                     + "; ".join(f"{t['function']} {t['share_of_area_own_time'] * 100:.0f}% "
                                 f"({t['calls_per_step']:.0f} calls/step)"
                                 for t in entry["top"][:4])
                     + f"; C functions called from it {entry['c_functions_us_per_step']:.0f} "
                       "us/step, most: "
                     + "; ".join(f"{t['function']} {t['own_us_per_step']:.1f} us "
                                 f"({t['calls_per_step']:.0f}/step)"
                                 for t in entry["top_c_functions"][:3]))
    return lines


def render_markdown(d: dict) -> str:
    start, end = d["load_average_at_start"][0], d["load_average_at_end"][0]
    lines = ["# bench_system: the autonomous mission (six FMUs)", "",
             f"Python {d['python']}, {d['cpus']} CPUs, {d['stop_time_s']:g} s simulated per run, "
             f"best of {d['rounds']} interleaved rounds (CPU time); load average {start:.2f} at "
             f"the start, {end:.2f} at the end.", ""]
    lines += _systems(d)
    lines += ["", "Per part, every FMI call timed inside (thread CPU time; the round with the "
              "smallest total; the timing wrappers' own cost, measured on a no-op, subtracted): "
              "the master's own Python is that round's CPU time minus the time inside the FMI "
              "calls and the wrappers; the floor rows are the same for the do-nothing FMUs. "
              "The plain fmpy master gives the same final outputs as the "
              f"project master: {'yes' if d['fmpy_master_same_final_outputs_as_master'] else 'NO'}.",
              ""]
    lines += _parts(d)
    lines += ["", "| ratio (same run) | value |", "|---|---:|"]
    lines += [f"| {name} | {value:.3g} |" for name, value in d["ratios"].items()]
    lines += ["", "| target (issue 14) | target | measured | met |", "|---|---:|---:|---|"]
    for name, target in d["targets"].items():
        lines.append(f"| {name} | {target['target']:g} | {target['measured']:.3g} | "
                     f"{'yes' if target['met'] else 'NO'} |")
    lines += ["", f"Stretch: {d['targets']['rtf_800']['share_of_stretch_1000']:.0%} of 1000x "
              "real time.", "",
              "In process, per component (CPU us per step of its do_step, best of rounds):", "",
              "| component | us per step |", "|---|---:|"]
    breakdown = d["in_process_component_us_per_step"]
    lines += [f"| {name} | {value:.1f} |" for name, value in breakdown.items()]
    lines += [f"| total | {sum(breakdown.values()):.1f} |", "",
              "Bare six-dof vehicle (us per call):", "", "| algorithm | value |", "|---|---:|"]
    lines += [f"| {name} | {value:.3g} |" for name, value in d["algorithm_us_per_call"].items()]
    lines += [""] + _hot_spots(d)
    lines += ["", f"Master start-up (six FMUs loaded, instantiated, initialized): "
              f"{d['master_startup_s']:.2f} s."]
    if d.get("campaign"):
        lines += [""] + _campaign(d["campaign"])
    return "\n".join(lines) + "\n"
