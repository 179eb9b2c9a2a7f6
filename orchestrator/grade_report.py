"""What a grade writes: ``grade.json``, ``grade.md`` and the nominal mission's figure.

Every number comes from :func:`seasquirt.studies.learning_report.row_summary` of a row's
campaign table, the aggregation docs/learning.md is written from, and the
learning table is that report's own (:func:`~seasquirt.studies.learning_report.results_table`),
so a grade judges the user's controller exactly as the learning study judges
the built-in laws.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from .studies.learning_report import results_table, step_size_table, targets_paragraph
from .metrics import LATE_START
from .results import atomic_write_text

__all__ = ["GradeRow", "JSON_FILE", "REPORT_FILE", "FIGURE_FILE", "COUNT_KEYS", "TRACE_COLUMNS",
           "counts", "json_row", "write_grade_json", "scenario_label", "nominal_table",
           "plot_nominal", "write_grade_md"]

JSON_FILE = "grade.json"
REPORT_FILE = "grade.md"
FIGURE_FILE = "nominal-seed1.png"
# The counts of grade.json, per row for the vehicles and again under "nominal".
COUNT_KEYS = ("runs", "failed_runs", "non_finite_runs", "depth_steps", "depth_steps_in_spec",
              "vehicles_every_depth_step", "heading_steps", "heading_steps_in_spec",
              "depth_envelope_max")


@dataclass
class GradeRow:
    """One row of a grade: a controller on the learning vehicles and on the nominal one.

    ``vehicles`` and ``nominal`` are :func:`row_summary` results; ``errors``
    counts the failed runs of both by the first line of their error.
    """

    label: str
    spec: str
    scenario: str
    fmu_sha256: str
    vehicles: dict
    nominal: dict
    errors: Counter = field(default_factory=Counter)
    yours: bool = False


def _finite(value):
    """A JSON number, or null for NaN (JSON has no NaN)."""
    return float(value) if value is not None and math.isfinite(value) else None


def counts(summary: dict) -> dict:
    """The :data:`COUNT_KEYS` of one :func:`row_summary`.

    ``vehicles_every_depth_step`` counts the runs meeting the spec on every late
    depth step (null when no run had one: the learning table's "-").
    """
    runs = summary["runs"]
    every = summary["depth"]["vehicle_share"]
    return {"runs": runs, "failed_runs": summary["failed"],
            "non_finite_runs": summary["non_finite_runs"],
            "depth_steps": summary["depth"]["steps"],
            "depth_steps_in_spec": summary["depth"]["steps_in_spec"],
            "vehicles_every_depth_step": (int(round(every * runs)) if math.isfinite(every)
                                          else None),
            "heading_steps": summary["heading"]["steps"],
            "heading_steps_in_spec": summary["heading"]["steps_in_spec"],
            "depth_envelope_max": _finite(summary["depth"]["envelope_max"])}


def json_row(row: GradeRow) -> dict:
    """A row of grade.json: its label, FMU hash, the counts, and ``nominal``'s counts."""
    return {"label": row.label, "spec": row.spec, "scenario": row.scenario,
            "fmu_sha256": row.fmu_sha256, **counts(row.vehicles),
            "heading_envelope_max": _finite(row.vehicles["heading"]["envelope_max"]),
            "non_finite_values": row.vehicles["non_finite"],
            "nominal": counts(row.nominal)}


def write_grade_json(path: Path, header: dict, rows: list) -> Path:
    """Write ``grade.json``: ``header`` (what was graded, how) and ``rows``."""
    text = json.dumps({**header, "rows": [json_row(row) for row in rows]}, indent=2)
    atomic_write_text(Path(path), text + "\n")
    return Path(path)


def scenario_label(reference: str) -> str:
    """A scenario as a table shows it: a built-in's name, a file's name."""
    return Path(reference).name if str(reference).endswith(".toml") else str(reference)


def _percent(met: int, total: int) -> str:
    return f"{100.0 * met / total:.1f} % ({met}/{total})" if total else "- (0/0)"


def nominal_table(rows: list) -> str:
    """The nominal missions' late steps, one line per row (Markdown)."""
    lines = ["| row | scenario | seeds (failed) | late depth steps in spec | late heading steps "
             "in spec | seeds: every depth step | depth envelope max [ft] | non-finite (runs) |",
             "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        count = counts(row.nominal)
        runs, every = count["runs"], count["vehicles_every_depth_step"]
        envelope = count["depth_envelope_max"]
        lines.append(
            f"| {row.label} | `{scenario_label(row.scenario)}` | {runs} "
            f"({count['failed_runs']}) | "
            f"{_percent(count['depth_steps_in_spec'], count['depth_steps'])} | "
            f"{_percent(count['heading_steps_in_spec'], count['heading_steps'])} | "
            f"{'-' if every is None else f'{every} of {runs}'} | "
            f"{'-' if envelope is None else f'{envelope:.3g}'} | "
            f"{row.nominal['non_finite']} ({count['non_finite_runs']}) |")
    return "\n".join(lines)


# channel -> (true output, command, delivered thrust, labels and units)
_TRACES = {"depth": ("plant.depth", "mission.depth_command", "plant.thrust_vertical_actual",
                     "depth [ft]", "vertical thrust delivered [lbf]"),
           "heading": ("plant.heading", "mission.heading_command",
                       "plant.thrust_differential_held", "heading [deg]",
                       "thrust difference T_p - T_s held [lbf]")}
TRACE_COLUMNS = tuple(sorted({name for entry in _TRACES.values() for name in entry[:3]}))


def plot_nominal(traces: dict, path: Path, channel: str, seed: int = 1) -> Path:
    """The nominal mission of ``seed`` flown by each controller: output, command and thrust.

    ``traces`` maps a row label to {column: array} (with ``time``) or to the
    error that stopped its run.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import save_png

    output, command, thrust, output_label, thrust_label = _TRACES[channel]
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    commanded = False
    for (label, trace), style in zip(traces.items(), ("-", "--", "-.", ":")):
        if isinstance(trace, str):
            top.plot([], [], style, label=f"{label}: {trace[:60]}")
            continue
        if not commanded and command in trace:
            top.step(trace["time"], trace[command], where="post", color="0.6", linewidth=1.0,
                     label="command")
            commanded = True
        for ax, column in ((top, output), (bottom, thrust)):
            if column in trace:
                ax.plot(trace["time"], trace[column], style, linewidth=1.2, label=label)
    for ax in (top, bottom):
        ax.axvline(LATE_START, color="0.8", linewidth=0.8)
        ax.grid(alpha=0.3)
    top.set_ylabel(output_label + (" (positive down)" if channel == "depth" else ""))
    if channel == "depth":
        top.invert_yaxis()
    top.legend(fontsize=8, loc="best")
    bottom.set_ylabel(thrust_label)
    bottom.set_xlabel(f"time [s] (nominal vehicle, seed {seed}; steps after the line at "
                      f"{LATE_START:g} s are judged)")
    figure.suptitle(f"Nominal mission, seed {seed}: the {channel} channel", fontsize=11)
    figure.tight_layout()
    return save_png(figure, path, dpi=90, metadata={"Software": None})


def _failures(rows: list) -> str:
    lines = []
    for row in rows:
        for error, count in row.errors.most_common(5):
            lines.append(f"- {row.label}: {count} run(s): {' '.join(error.split())[:300]}")
    if not lines:
        return "No run failed.\n"
    return "Runs that failed, by their error:\n\n" + "\n".join(lines) + "\n"


def _hashes(rows: list) -> str:
    lines = [f"- {row.label}: `{row.fmu_sha256 or 'not recorded'}`" for row in rows]
    mixed = [row.label for row in rows if "," in row.fmu_sha256]
    note = ("\n\nMore than one build flew the runs of " + ", ".join(mixed) + ": its table "
            "holds runs of each (hashes above).") if mixed else ""
    return "\n".join(lines) + note


def write_grade_md(path: Path, rows: list, *, header: dict, figure: Path | None) -> Path:
    """Write ``grade.md``: the learning table, the targets, the nominal missions, the figure."""
    yours = next(row for row in rows if row.yours)
    summaries = [row.vehicles for row in rows]
    smoke = (f" The stop time is cut to {header['stop_time']:g} s (a smoke test: few or no "
             "steps after 200 s)." if header.get("stop_time") is not None else "")
    unset = header.get("unset") or []
    text = _REPORT.format(
        name=yours.label, channel=header["channel"], fmu=header["fmu"],
        sha=header["fmu_sha256"], component=header["component"], profile=header["profile"],
        unset=(f", with `unset = {json.dumps(unset)}`" if unset else ""),
        vehicles=header["vehicles"], smoke=smoke, table=results_table(summaries),
        step_sizes=step_size_table(summaries), targets=targets_paragraph(summaries),
        nominal=nominal_table(rows),
        seeds=", ".join(str(s) for s in header["nominal_seeds"]),
        figure=(f"![nominal seed 1]({Path(figure).name})" if figure is not None else
                "(no figure: neither run of seed 1 finished)"),
        failures=_failures(rows), hashes=_hashes(rows), command=header["command"])
    atomic_write_text(Path(path), text)
    return Path(path)


_REPORT = """# Grade: {name} as the {channel} controller

<!-- written by `seasquirt grade`; rerun the command to resume or refresh it -->

`{fmu}` (SHA-256 `{sha}`) flies in place of `{component}` of `{profile}`{unset}, everything
else as there (`scenario.toml`). The rows beside it are the learning study's (docs/learning.md):
PP (adaptive pole placement, `autonomous` as it is), LQG, SM, and baseline (the thesis's loop),
each with its own scenario. Every row flies the same **{vehicles} vehicle(s)**: the first
{vehicles} draws of the `learning-pp` campaign (every hydrodynamic coefficient within +-50 %,
thruster set-point errors, net buoyancy, depth and heading noise), then the nominal vehicle of
its scenario at seeds {seeds}.{smoke}

Judged as docs/learning.md judges: a step counts if it starts after 200 s, and meets the spec
if, on the true output, it stays within 5 % of the step size of the command after at most 5 s
per ft (depth) or per 18 deg (heading), never less than 5 s, with overshoot <= 5 %. The
envelope exceedance is how far the true output left the safety net's envelope around the
reference model (1 ft, 18 deg). A failed run (an FMU error, a non-finite value, a run past the
time limit) stays in the runs; its steps count as far as it flew (a run ended at the time limit,
or one that never started, has none).

## The learning study's vehicles

{table}

By the step's size (the band is 5 % of the step: 0.05 ft for a 1 ft step):

{step_sizes}

Against the learning study's targets (>= 90 % of the depth steps and >= 95 % of the heading
steps in spec, >= 70 % of the vehicles on every depth step, no non-finite value, the depth
envelope never exceeded by more than 0.5 ft):

{targets}

## The nominal vehicle, seeds {seeds}

{nominal}

{figure}

{failures}
The controller FMU of each row's channel (SHA-256, from its campaign table):

{hashes}

Regenerate: `{command}` (resumes: only the runs not yet in its tables are flown).
"""
