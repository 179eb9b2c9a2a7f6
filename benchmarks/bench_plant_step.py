"""Accuracy and cost of the six-dof plant's RK4 internal step: the measurement behind its default.

For each candidate ``internal_step`` the vehicle flies the aggressive manoeuvres
below for 120 s, sampled every T = 0.2 s as the plant's outputs are; the error is
the worst |depth - depth_ref| [ft] (and |heading - heading_ref| [deg]) over the
samples against the same run at the 0.005 s reference step. The criterion of
fmus/plant/readme.md: the default step is the largest T/n whose worst depth
error stays under 1/1000 of one depth A/D count (60/1023 ft / 1000 = 5.9e-5 ft)
and whose worst heading error stays under 1/1000 of a compass count
(360/1024 deg / 1000 = 3.5e-4 deg), with a factor 1.5 to spare, on every
manoeuvre and both coefficient sets. Cost: CPU microseconds per 0.2 s step of
SixDofVehicle.advance, best of interleaved rounds (noisy on a shared machine;
the evaluation count 4 T / h is exact).

Usage: ``python benchmarks/bench_plant_step.py [--rounds N]``; writes
results/bench_plant_step.json and prints a markdown table. Measurements only:
tests/unit/test_plant_sixdof.py asserts that the default meets the criterion.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from seasquirt_fmus.plant.sixdof import COEFFICIENT_SETS, SixDofVehicle  # noqa: E402

T = 0.2  # [s] sample period: the outputs are compared at k T
DURATION = 120.0  # [s] of each manoeuvre
REFERENCE_STEP = 0.005  # [s] RK4 reference (its own error is ~ (0.005/0.02)^4 = 1/256 of 0.02 s's)
CANDIDATES = tuple(T / n for n in (20, 10, 8, 7, 6, 5, 4, 3, 2, 1))  # [s] each divides T
DEPTH_COUNT = 60.0 / 1023.0  # [ft] one depth A/D count (10 bits over the 60 ft gauge)
HEADING_COUNT = 360.0 / 1024.0  # [deg] one compass count
FRACTION = 1e-3  # [-] of one count: the criterion
MARGIN = 1.5  # [-] the default must meet the criterion with this factor to spare
FULL = 6.5  # [lbf] thruster saturation


def _square(t: float, half_period: float, shift: float = 0.0) -> float:
    """+1 on [0, half_period), -1 on [half_period, 2 half_period), ... after ``shift`` [s]."""
    return 1.0 if int(math.floor((t - shift) / half_period)) % 2 == 0 else -1.0


def aggressive_hover(t: float) -> tuple:
    """[lbf] T_v +-6.5 reversing every 5 s, full differential turns (+-6.5 / -+6.5)
    reversing every 5 s, 2.5 s out of phase with the vertical reversals."""
    turn = _square(t, 5.0, 2.5)
    return FULL * _square(t, 5.0), FULL * turn, -FULL * turn


def aggressive_at_speed(t: float) -> tuple:
    """[lbf] the same vertical reversals with one horizontal thruster at full thrust and the
    other off, swapped every 5 s: 6.5 lbf differential at u ~ 2.8 ft/s (the Munk terms act)."""
    turn = _square(t, 5.0, 2.5)
    return FULL * _square(t, 5.0), FULL if turn > 0 else 0.0, 0.0 if turn > 0 else FULL


MANOEUVRES = {"aggressive, hover": aggressive_hover, "aggressive, at speed": aggressive_at_speed}


def trajectory(step: float, command, coefficients, duration: float = DURATION) -> tuple:
    """Depth [ft] and heading [deg] at every k T, and the CPU us per 0.2 s step."""
    vehicle = SixDofVehicle(coefficients, step, initial_depth=20.0)
    depths, headings = [], []
    start = time.process_time()
    for k in range(round(duration / T)):
        vehicle.advance(k * T, T, *command(k * T))
        depths.append(vehicle.depth)
        headings.append(vehicle.heading)
    us = (time.process_time() - start) / round(duration / T) * 1e6
    return depths, headings, us


def worst_errors(step: float, command, coefficients, reference: tuple) -> tuple:
    """Worst depth [ft] and heading [deg] error at the samples against ``reference``."""
    depths, headings, us = trajectory(step, command, coefficients)
    depth_error = max(abs(a - b) for a, b in zip(depths, reference[0]))
    heading_error = max(abs(math.remainder(a - b, 360.0)) for a, b in zip(headings, reference[1]))
    return depth_error, heading_error, us


def meets_criterion(depth_error: float, heading_error: float, margin: float = 1.0) -> bool:
    return (depth_error * margin < FRACTION * DEPTH_COUNT
            and heading_error * margin < FRACTION * HEADING_COUNT)


def sweep(coefficient_set: str = "calibrated", candidates=CANDIDATES, rounds: int = 3) -> dict:
    """{step: {manoeuvre: errors}, cost}: the table behind the default internal step."""
    coefficients = COEFFICIENT_SETS[coefficient_set]
    references = {name: trajectory(REFERENCE_STEP, command, coefficients)
                  for name, command in MANOEUVRES.items()}
    rows = {}
    costs = {step: [] for step in candidates}
    for round_ in range(rounds):  # interleaved: every candidate once per round
        for step in candidates:
            for name, command in MANOEUVRES.items():
                depth_error, heading_error, us = worst_errors(step, command, coefficients,
                                                              references[name])
                costs[step].append(us)
                if round_ == 0:
                    rows.setdefault(step, {})[name] = {"depth_error_ft": depth_error,
                                                       "heading_error_deg": heading_error}
    table = []
    for step in candidates:
        worst_depth = max(r["depth_error_ft"] for r in rows[step].values())
        worst_heading = max(r["heading_error_deg"] for r in rows[step].values())
        table.append({"internal_step_s": step, "rk4_steps_per_T": round(T / step),
                      "rhs_evaluations_per_T": 4 * round(T / step),
                      "us_per_0.2s_step": min(costs[step]),
                      "worst_depth_error_ft": worst_depth,
                      "worst_depth_error_counts": worst_depth / DEPTH_COUNT,
                      "worst_heading_error_deg": worst_heading,
                      "worst_heading_error_counts": worst_heading / HEADING_COUNT,
                      "meets_criterion": meets_criterion(worst_depth, worst_heading),
                      "meets_with_margin": meets_criterion(worst_depth, worst_heading, MARGIN),
                      "per_manoeuvre": rows[step]})
    passing = [row["internal_step_s"] for row in table if row["meets_criterion"]]
    with_margin = [row["internal_step_s"] for row in table if row["meets_with_margin"]]
    return {"coefficient_set": coefficient_set, "rows": table,
            "largest_step_meeting_criterion_s": max(passing) if passing else None,
            "largest_step_meeting_with_margin_s": max(with_margin) if with_margin else None}


def render_markdown(document: dict) -> str:
    lines = [f"# bench_plant_step: RK4 internal step of the six-dof plant", "",
             f"Python {document['python']}, load average {document['load_average'][0]:.2f} "
             f"(2 cores shared); {DURATION:g} s of each manoeuvre against the "
             f"{REFERENCE_STEP} s reference; criterion: worst depth error < "
             f"{FRACTION * DEPTH_COUNT:.2g} ft (1/1000 A/D count) and heading < "
             f"{FRACTION * HEADING_COUNT:.2g} deg, with a factor {MARGIN:g} to spare on every "
             f"manoeuvre and set: {document['step_by_the_rule_s']:.4g} s (default "
             f"{document['default_internal_step_s']:.4g} s).", ""]
    for result in document["sweeps"]:
        lines += [f"Coefficient set `{result['coefficient_set']}`: largest step meeting the "
                  f"criterion {result['largest_step_meeting_criterion_s']:.4g} s, with the "
                  f"factor {MARGIN:g} to spare {result['largest_step_meeting_with_margin_s']:.4g} s "
                  f"(default {document['default_internal_step_s']:.4g} s).", "",
                  "| internal step [s] | RHS per 0.2 s | CPU us per 0.2 s | worst depth error [ft] "
                  "| [counts] | worst heading error [deg] | [counts] | meets (with margin) |",
                  "|---:|---:|---:|---:|---:|---:|---:|---|"]
        for row in result["rows"]:
            lines.append(f"| {row['internal_step_s']:.4g} | {row['rhs_evaluations_per_T']} | "
                         f"{row['us_per_0.2s_step']:.0f} | {row['worst_depth_error_ft']:.2e} | "
                         f"{row['worst_depth_error_counts']:.1e} | "
                         f"{row['worst_heading_error_deg']:.2e} | "
                         f"{row['worst_heading_error_counts']:.1e} | "
                         f"{'yes' if row['meets_criterion'] else 'no'} "
                         f"({'yes' if row['meets_with_margin'] else 'no'}) |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3, help="interleaved cost rounds")
    args = parser.parse_args(argv)
    document = {"python": platform.python_version(), "cpus": os.cpu_count(),
                "reference_step_s": REFERENCE_STEP, "duration_s": DURATION,
                "criterion": {"depth_ft": FRACTION * DEPTH_COUNT,
                              "heading_deg": FRACTION * HEADING_COUNT},
                "default_internal_step_s": SixDofVehicle().internal_step,
                "sweeps": [sweep(name, rounds=args.rounds) for name in COEFFICIENT_SETS]}
    # the rule of the readme: the largest T/n meeting the criterion with the margin on
    # every manoeuvre of every coefficient set
    choices = [result["largest_step_meeting_with_margin_s"] for result in document["sweeps"]]
    document["step_by_the_rule_s"] = None if None in choices else min(choices)
    document["load_average"] = os.getloadavg()
    results = ROOT / "results"
    results.mkdir(exist_ok=True)
    (results / "bench_plant_step.json").write_text(json.dumps(document, indent=2) + "\n")
    markdown = render_markdown(document)
    (results / "bench_plant_step.md").write_text(markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
