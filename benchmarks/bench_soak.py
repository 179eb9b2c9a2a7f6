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


class LogTally:
    """Counts of the FMU log records handed to :meth:`drain`: all, warnings, errors, by kind."""

    def __init__(self):
        self.records = 0
        self.warnings = 0
        self.errors = 0
        self.kinds = {}  # "instance: message without its numbers" -> count

    def drain(self, log: list, clear: bool) -> None:
        """Tally every record of ``log``; empty it when ``clear``."""
        for r in log:
            self.records += 1
            self.warnings += r.status == 1
            self.errors += r.status >= 2
            kind = "".join(ch for ch in r.message.split(":")[-1][:48] if not ch.isdigit())
            key = f"{r.instance}: {kind.strip()}"
            self.kinds[key] = self.kinds.get(key, 0) + 1
        if clear:
            log.clear()

    def top_kinds(self, count: int = 8) -> dict:
        """The ``count`` most frequent kinds of message, most frequent first."""
        return dict(sorted(self.kinds.items(), key=lambda kv: -kv[1])[:count])


class HealthCheck:
    """The per-step checks of the module docstring, on a master's output arrays.

    Parameters
    ----------
    master : Master
        Initialized; its ``values`` arrays are read in place after every step.
    depth_error_bound, heading_error_bound : float
        [ft], [deg] State-estimate errors beyond these count as exceeding.
    """

    def __init__(self, master, depth_error_bound: float, heading_error_bound: float):
        self.real = master.values["Real"]
        self.integer = master.values["Integer"]
        self.names = list(master.index)
        idx = {k: v[1] for k, v in master.index.items() if v[0] == "Real"}
        self.box_index = [(f"estimator_{ch}.{p}", idx[f"estimator_{ch}.{p}"], lo, hi)
                          for ch, box in BOXES.items() for p, (lo, hi) in box.items()]
        self.i_depth, self.i_depth_est = idx["plant.depth"], idx["estimator_depth.state_estimate"]
        self.i_head, self.i_head_est = idx["plant.heading"], idx["estimator_heading.state_estimate"]
        self.depth_error_bound = depth_error_bound
        self.heading_error_bound = heading_error_bound
        self.stats = {"nonfinite_steps": 0, "first_nonfinite": None, "box_violations": 0,
                      "first_box_violation": None, "max_depth_error": 0.0,
                      "max_heading_error": 0.0, "depth_error_exceed_steps": 0,
                      "heading_error_exceed_steps": 0, "max_depth": -math.inf,
                      "min_depth": math.inf}

    def check(self, t: float) -> None:
        """Check the outputs at the communication point ``t`` [s]; update :attr:`stats`."""
        real, stats = self.real, self.stats
        if not (np.isfinite(real).all() and np.isfinite(self.integer).all()):
            stats["nonfinite_steps"] += 1
            if stats["first_nonfinite"] is None:
                bad = [self.names[k] for k in np.flatnonzero(~np.isfinite(real))][:5]
                stats["first_nonfinite"] = {"t": t, "outputs": bad}
        for name, k, lo, hi in self.box_index:
            if not lo - 1e-12 <= real[k] <= hi + 1e-12:
                stats["box_violations"] += 1
                if stats["first_box_violation"] is None:
                    stats["first_box_violation"] = {"t": t, "estimate": name,
                                                    "value": float(real[k])}
        depth_error = abs(real[self.i_depth_est] - real[self.i_depth])
        heading_error = abs((real[self.i_head_est] - real[self.i_head] + 180.0) % 360.0 - 180.0)
        if depth_error > stats["max_depth_error"]:
            stats["max_depth_error"] = float(depth_error)
        if heading_error > stats["max_heading_error"]:
            stats["max_heading_error"] = float(heading_error)
        stats["depth_error_exceed_steps"] += int(depth_error > self.depth_error_bound)
        stats["heading_error_exceed_steps"] += int(heading_error > self.heading_error_bound)
        stats["max_depth"] = max(stats["max_depth"], float(real[self.i_depth]))
        stats["min_depth"] = min(stats["min_depth"], float(real[self.i_depth]))


def rss_measurements(samples: list, warmup: float) -> dict:
    """The RSS figures of the result from ``samples`` [(simulated s, RSS MB)].

    The slope is fitted to the samples at or after ``warmup`` [s] (NaN with
    fewer than three of them), in MB per simulated hour.
    """
    times = np.array([s[0] for s in samples])
    rss = np.array([s[1] for s in samples])
    late = times >= warmup
    slope = float(np.polyfit(times[late] / 3600.0, rss[late], 1)[0]) if late.sum() >= 3 \
        else math.nan
    return {"rss_first_mb": float(rss[0]), "rss_after_warmup_mb": float(rss[late][0]),
            "rss_last_mb": float(rss[-1]), "rss_max_mb": float(rss.max()),
            "rss_slope_mb_per_hour": slope,
            "rss_growth_after_warmup_mb": float(rss[-1] - rss[late][0]),
            "rss_samples": [[float(a), float(b)] for a, b in samples]}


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
        health = HealthCheck(master, depth_error_bound, heading_error_bound)
        tally = LogTally()
        samples = [(0.0, rss_mb())]  # (simulated s, RSS MB)
        total = master.experiment.steps

        def on_step(done, t):  # the master's on_step hook: t = t0 + done h
            health.check(t)
            if done % every == 0 or done == total:
                tally.drain(master.log, clear=drain_log)
                samples.append((t, rss_mb()))

        steps = master.run(on_step=on_step)
    wall = time.perf_counter() - started
    return {
        "hours": hours, "seed": seed, "steps": steps, "wall_time_s": wall,
        "real_time_factor": hours * 3600.0 / wall,
        **health.stats,
        "depth_error_bound_ft": depth_error_bound,
        "heading_error_bound_deg": heading_error_bound,
        **rss_measurements(samples, warmup),
        "fmu_log_records": tally.records, "fmu_warnings": tally.warnings,
        "fmu_errors": tally.errors, "fmu_log_top_messages": tally.top_kinds(),
        "log_drained": drain_log,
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
