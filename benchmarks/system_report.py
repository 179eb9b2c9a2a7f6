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
          "master_python_core": "project master, plant compiled_core = false",
          "fmpy_master_python_core": "plain fmpy master, plant compiled_core = false",
          "in_process": "slave classes in process, no FMI (the plant's Python core)"}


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
    """Per part, the project master beside the plain fmpy master (CPU time)."""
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
    """The campaign phases, the efficiency's two factors and where the cores went."""
    lines = [f"Campaign: the first {c['missions']} missions of `{c['spec']}` (600 s each) on a "
             f"loopback LocalCluster; phases in this order: {c['order']}; each cluster "
             "started and its workers warmed before the timing.", "",
             "| phase | workers | runs | cluster start [s] | warm-up [s] | runs wall [s] | "
             "run children CPU per run [s] | other processes' share | dask gaps [s] | "
             "tails [s] | task beyond its run [ms/run] | table writes [ms] |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for number, p in enumerate(c["phases"], 1):
        warm = max((v for v in p["warm_up_s"].values() if isinstance(v, float)), default=0.0)
        cpu = p["cpu"]
        lines.append(f"| {number} | {p['workers']} | {p['runs']} | {p['cluster_start_s']:.2f} | "
                     f"{warm:.2f} | {p['runs_wall_s']:.1f} | "
                     f"{cpu['core_s']['run children'] / p['runs']:.3f} | "
                     f"{cpu['other_processes_share_of_capacity']:.0%} | {p['gaps_s']:.2f} | "
                     f"{p['tail_s']:.2f} | {p['outside_run_s_per_run'] * 1e3:.0f} | "
                     f"{p['table_writes_s'] * 1e3:.1f} |")
    one, two = c["workers_1"], c["workers_2"]
    lines += ["", f"Parallel efficiency {c['parallel_efficiency']:.3f} = occupancy ratio "
              f"{c['occupancy_ratio']:.3f} (run children's share of the workers' cores: 2 "
              f"workers {two['occupancy']:.3f}, 1 worker {one['occupancy']:.3f}) x CPU per "
              f"run ratio {c['cpu_per_run_ratio']:.3f} (1 worker {one['cpu_per_run_s']:.3f} s, "
              f"2 workers {two['cpu_per_run_s']:.3f} s). Throughput: 1 worker "
              f"{one['throughput'] * 60:.1f}, 2 workers {two['throughput'] * 60:.1f} missions "
              f"per minute; 1000 learning missions on 2 workers: "
              f"{c['learning_1000_estimate_min']:.1f} min (estimated from this campaign, "
              "start-up included). The same runs' own wall time (run_scenario's), 1 worker "
              f"over 2: {c['same_runs_wall_ratio_1_over_2']:.3f}.", "",
              "Where the 2 workers' cores went while they flew:", "",
              "| to | share of the cores |", "|---|---:|"]
    lines += [f"| {name} | {share:.1%} |" for name, share in c["breakdown_2_workers"].items()]
    pair = c.get("pairing")
    if pair:
        lines += ["", "The same learning mission, flown in a process of its own with a twin "
                  f"beside it, costs {pair['paired_over_alone']:.3f} x its CPU time alone "
                  "(medians of "
                  f"{len(pair['alone_cpu_s'])} alternating runs; the alone runs spread by "
                  f"{pair['alone_spread']:.0%}): what sharing the machine itself costs a run."]
    house = c.get("housekeeping")
    if house:
        lines += ["", "dask's housekeeping on an idle 2-worker cluster (its tasks sleeping): "
                  + "; ".join(f"{name} {v['share_of_machine']:.1%} of the machine "
                              f"({v['core_s_per_s']:.3f} core-s/s)" for name, v in house.items())
                  + "."]
    return lines


def _targets(d: dict) -> list:
    """The speed targets: each a ratio of this run, instructions and CPU time beside."""
    def cell(value):
        return "" if value is None else f"{value:.3g}"

    lines = ["| target | bound | instructions | CPU time | wall | met by | note |",
             "|---|---|---:|---:|---:|---|---|"]
    for name, t in d["targets"].items():
        bound = "reported" if t["target"] is None else f"{t['bound']} {t['target']:g}"
        met = ", ".join(f"{'yes' if ok else 'NO'} ({by.replace('_', ' ')})"
                        for by, ok in t.get("met_by", {}).items() if ok is not None)
        lines.append(f"| {name} | {bound} | {cell(t.get('instructions'))} | "
                     f"{cell(t.get('cpu_time'))} | {cell(t.get('wall'))} | {met} | "
                     f"{t.get('note', '')} |")
    return lines


def _instructions(d: dict) -> list:
    """Instructions per step per FMU under both masters (callgrind)."""
    counts = d.get("instructions")
    if not counts:
        return []
    if "per_fmu" not in counts:
        return ["", f"Instruction counts: none ({counts})."]
    lines = ["", f"Instructions per 0.2 s step (callgrind, {counts['steps']} steps counted after "
             f"{counts['warm_steps']}; the plant's default core; each FMU's doStep is the "
             "same call under both masters, counted under the project's):", "",
             "| part | project master [kIr] | share | plain fmpy master [kIr] | share |",
             "|---|---:|---:|---:|---:|"]
    master, fmpy = counts["per_fmu"]["master"], counts["per_fmu"]["fmpy_master"]
    for part in master["ir_per_step"]:
        lines.append(f"| {part} | {master['ir_per_step'][part] / 1e3:.0f} | "
                     f"{master['share'][part]:.1%} | {fmpy['ir_per_step'][part] / 1e3:.0f} | "
                     f"{fmpy['share'][part]:.1%} |")
    lines.append(f"| total | {master['total'] / 1e3:.0f} | | {fmpy['total'] / 1e3:.0f} | |")
    lines += ["", "| measurement | kIr per step |", "|---|---:|"]
    lines += [f"| {name} | {value / 1e3:.1f} |" for name, value in counts["ir_per_step"].items()]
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
             f"the start, {end:.2f} at the end.", "", "Speed targets, each a ratio of this run:",
             ""]
    lines += _targets(d)
    plant = d.get("plant_doStep_us")
    if plant:
        lines += ["", f"Plant FMU alone on the mission's inputs ({plant['steps']} steps, blocks "
                  f"alternating): doStep {plant['compiled_us']:.1f} us compiled core, "
                  f"{plant['python_us']:.1f} us Python core (CPU time)."]
    lines += [""] + _systems(d)
    lines += ["", "Per part, every FMI call timed inside (thread CPU time; the round with the "
              "smallest total; the timing wrappers' own cost, measured on a no-op, subtracted): "
              "the master's own Python is that round's CPU time minus the time inside the FMI "
              "calls and the wrappers; the floor rows are the same for the do-nothing FMUs. "
              "The plain fmpy master gives the same final outputs as the project master: "
              + ("yes" if d["fmpy_master_same_final_outputs_as_master"] else "NO") + ".", ""]
    lines += _parts(d)
    lines += ["", "| ratio (same run) | value |", "|---|---:|"]
    lines += [f"| {name} | {value:.3g} |" for name, value in d["ratios"].items()]
    lines += ["", "In process, per component (CPU us per step of its do_step, best of rounds):",
              "", "| component | us per step |", "|---|---:|"]
    breakdown = d["in_process_component_us_per_step"]
    lines += [f"| {name} | {value:.1f} |" for name, value in breakdown.items()]
    lines += [f"| total | {sum(breakdown.values()):.1f} |", "",
              "Bare six-dof vehicle (us per call):", "", "| algorithm | value |", "|---|---:|"]
    lines += [f"| {name} | {value:.3g} |" for name, value in d["algorithm_us_per_call"].items()]
    lines += _instructions(d)
    lines += [""] + _hot_spots(d)
    lines += ["", f"Master start-up (six FMUs loaded, instantiated, initialized): "
              f"{d['master_startup_s']:.2f} s."]
    if d.get("campaign"):
        lines += [""] + _campaign(d["campaign"])
    return "\n".join(lines) + "\n"
