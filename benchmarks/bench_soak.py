"""Soak: the autonomous vehicle for many simulated hours on a generated random mission.

The complete vehicle of ``autonomous.toml`` (six-dof plant, two estimators, two
adaptive pole-placement controllers) flies a mission schedule drawn from
``numpy.random.default_rng(seed)``: a new row every 30-90 s, depth commands a
random walk of +-3 ft steps kept in [3, 40] ft (inside the 60 ft gauge),
heading commands +-90 deg steps, speed offset 1.0-2.5 lbf. Nothing is recorded
row by row (24 h would be 432 000 rows); instead every step checks, on the
master's output arrays:

- every Real and Integer output is finite (no NaN, no inf);
- the estimators' parameter estimates lie in their projection boxes (estimator
  readme, "Guards"), their state estimates within ``depth_error_bound`` ft /
  ``heading_error_bound`` deg of the truth (worst values reported);

and every ``rss_interval`` simulated seconds the process's resident set size
(/proc/self/statm) is sampled. The memory slope is the least-squares slope of
RSS against simulated time after a warm-up, in MB per simulated hour.

Measurements, not assertions: ``python benchmarks/bench_soak.py [--hours 24]``
prints a JSON document and writes results/bench_soak.json. The
short version is tests/integration/test_fuzz_soak.py.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from seasquirt.master import Master  # noqa: E402
from seasquirt.scenario import Component, load_scenario  # noqa: E402

PAGE_MB = os.sysconf("SC_PAGE_SIZE") / 2**20  # [MB] per page

# Projection boxes of the estimator readme ("Guards"), (low, high) per estimate.
BOXES = {
    "depth": {"b1": (0.0, 0.05), "a1": (0.01, 0.999), "a2": (-2.0, 0.0),
              "b2": (0.001, 0.5), "c": (-10.0, 10.0)},
    "heading": {"b1": (0.0, 5.0), "a1": (0.01, 0.999), "a2": (-0.5, 0.0),
                "b2": (0.05, 50.0), "c": (-5.0, 5.0)},
}


def random_schedule(hours: float, seed: int) -> str:
    """A mission schedule string of rows 'time depth heading speed' covering ``hours``."""
    rng = np.random.default_rng(seed)
    rows = []
    time_s, depth, heading = 0.0, 5.0, 0.0
    while time_s < hours * 3600.0:
        speed = rng.uniform(1.0, 2.5)  # [lbf]
        rows.append(f"{time_s:.1f} {depth:.3f} {heading:.3f} {speed:.3f}")
        time_s += rng.uniform(30.0, 90.0)  # [s]
        depth = float(np.clip(depth + rng.uniform(-3.0, 3.0), 3.0, 40.0))  # [ft]
        heading = (heading + rng.uniform(-90.0, 90.0) + 180.0) % 360.0 - 180.0  # [deg]
    return "; ".join(rows)


def soak_scenario(hours: float, seed: int):
    base = load_scenario("autonomous")
    components = dict(base.components)
    mission = components["mission"]
    components["mission"] = Component(mission.name, mission.fmu,
                                      {**mission.parameters,
                                       "schedule": random_schedule(hours, seed)})
    scenario = replace(base, name="soak", components=components)
    return scenario.with_experiment(stop_time=hours * 3600.0, seed=seed)


def rss_mb() -> float:
    with open("/proc/self/statm") as stream:
        return int(stream.read().split()[1]) * PAGE_MB


def soak(hours: float = 24.0, seed: int = 7, rss_interval: float = 300.0,
         warmup: float = 600.0, depth_error_bound: float = 3.0,
         heading_error_bound: float = 30.0, drain_log: bool = True) -> dict:
    """Run the soak; return the measurements (see the module docstring).

    ``drain_log``: tally the master's in-memory FMU log (``Master.log``, a
    list that grows by one record per FMU message) and empty it at every RSS
    sample, so the slope measures the FMUs and the master's loop, not that
    list; with False the list is kept and its growth shows in the slope.
    """
    scenario = soak_scenario(hours, seed)
    warmup = min(warmup, hours * 3600.0 / 3.0)  # [s] short runs: the first third
    h = scenario.experiment.communication_step
    every = max(1, int(round(rss_interval / h)))
    started = time.perf_counter()
    with Master(scenario) as master:
        master.initialize()
        real = master.values["Real"]
        integer = master.values["Integer"]
        idx = {k: v[1] for k, v in master.index.items() if v[0] == "Real"}
        box_index = [(f"estimator_{ch}.{p}", idx[f"estimator_{ch}.{p}"], lo, hi)
                     for ch, box in BOXES.items() for p, (lo, hi) in box.items()]
        i_depth, i_depth_est = idx["plant.depth"], idx["estimator_depth.state_estimate"]
        i_head, i_head_est = idx["plant.heading"], idx["estimator_heading.state_estimate"]
        stats = {"nonfinite_steps": 0, "first_nonfinite": None, "box_violations": 0,
                 "first_box_violation": None, "max_depth_error": 0.0,
                 "max_heading_error": 0.0, "depth_error_exceed_steps": 0,
                 "heading_error_exceed_steps": 0, "max_depth": -math.inf,
                 "min_depth": math.inf}
        samples = []  # (simulated s, RSS MB)
        names = list(master.index)
        log_tally = {"records": 0, "warnings": 0, "errors": 0, "kinds": {}}

        def drain():
            for r in master.log:
                log_tally["records"] += 1
                log_tally["warnings"] += r.status == 1
                log_tally["errors"] += r.status >= 2
                kind = "".join(ch for ch in r.message.split(":")[-1][:48] if not ch.isdigit())
                key = f"{r.instance}: {kind.strip()}"
                log_tally["kinds"][key] = log_tally["kinds"].get(key, 0) + 1
            if drain_log:
                master.log.clear()

        total = master.experiment.steps

        def check(done, t):  # the master's on_step hook: t = t0 + done h
            if not (np.isfinite(real).all() and np.isfinite(integer).all()):
                stats["nonfinite_steps"] += 1
                if stats["first_nonfinite"] is None:
                    bad = [names[k] for k in np.flatnonzero(~np.isfinite(real))][:5]
                    stats["first_nonfinite"] = {"t": t, "outputs": bad}
            for name, k, lo, hi in box_index:
                if not lo - 1e-12 <= real[k] <= hi + 1e-12:
                    stats["box_violations"] += 1
                    if stats["first_box_violation"] is None:
                        stats["first_box_violation"] = {"t": t, "estimate": name,
                                                        "value": float(real[k])}
            depth_error = abs(real[i_depth_est] - real[i_depth])
            heading_error = abs((real[i_head_est] - real[i_head] + 180.0) % 360.0 - 180.0)
            if depth_error > stats["max_depth_error"]:
                stats["max_depth_error"] = float(depth_error)
            if heading_error > stats["max_heading_error"]:
                stats["max_heading_error"] = float(heading_error)
            stats["depth_error_exceed_steps"] += int(depth_error > depth_error_bound)
            stats["heading_error_exceed_steps"] += int(heading_error > heading_error_bound)
            stats["max_depth"] = max(stats["max_depth"], float(real[i_depth]))
            stats["min_depth"] = min(stats["min_depth"], float(real[i_depth]))
            if done % every == 0 or done == total:
                drain()
                samples.append((t, rss_mb()))

        samples.append((0.0, rss_mb()))
        steps = master.run(on_step=check)
        warnings, errors = log_tally["warnings"], log_tally["errors"]
        log_records = log_tally["records"]
        top_kinds = dict(sorted(log_tally["kinds"].items(), key=lambda kv: -kv[1])[:8])
    wall = time.perf_counter() - started
    times = np.array([s[0] for s in samples])
    rss = np.array([s[1] for s in samples])
    late = times >= warmup
    slope = float(np.polyfit(times[late] / 3600.0, rss[late], 1)[0]) if late.sum() >= 3 \
        else math.nan
    return {
        "hours": hours, "seed": seed, "steps": steps, "wall_time_s": wall,
        "real_time_factor": hours * 3600.0 / wall,
        **stats,
        "depth_error_bound_ft": depth_error_bound,
        "heading_error_bound_deg": heading_error_bound,
        "rss_first_mb": float(rss[0]), "rss_after_warmup_mb": float(rss[late][0]),
        "rss_last_mb": float(rss[-1]), "rss_max_mb": float(rss.max()),
        "rss_slope_mb_per_hour": slope,
        "rss_growth_after_warmup_mb": float(rss[-1] - rss[late][0]),
        "rss_samples": [[float(a), float(b)] for a, b in samples],
        "fmu_log_records": log_records, "fmu_warnings": warnings, "fmu_errors": errors,
        "fmu_log_top_messages": top_kinds, "log_drained": drain_log,
        "python": platform.python_version(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--hours", type=float, default=24.0, help="simulated hours")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--keep-log", action="store_true",
                        help="keep Master.log in memory (its growth then shows in the slope)")
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).resolve().parents[1] / "results" / "bench_soak.json")
    args = parser.parse_args(argv)
    result = soak(args.hours, args.seed, drain_log=not args.keep_log)
    text = json.dumps(result, indent=2)
    summary = {k: v for k, v in result.items() if k != "rss_samples"}
    print(json.dumps(summary, indent=2))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    from seasquirt.results import atomic_write_text
    atomic_write_text(args.out, text + "\n")
    plot_rss(result, args.out.with_suffix(".png"))
    return 0


def plot_rss(result: dict, path: Path) -> None:
    """RSS against simulated time, with the fitted slope (the memory-flatness figure)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = np.array(result["rss_samples"])
    hours = samples[:, 0] / 3600.0
    figure, axis = plt.subplots(figsize=(7, 3.5))
    axis.plot(hours, samples[:, 1], ".-", label="RSS")
    axis.set_xlabel("simulated time [h]")
    axis.set_ylabel("resident set size [MB]")
    axis.set_title(f"soak {result['hours']:g} h, seed {result['seed']}: slope "
                   f"{result['rss_slope_mb_per_hour']:.3f} MB/h after warm-up, "
                   f"{result['nonfinite_steps']} non-finite steps")
    axis.grid(True, alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


if __name__ == "__main__":
    sys.exit(main())
