"""The beyond study's report: ``beyond.md`` and one figure per improvement, from its results.

The results are what :func:`seasquirt.studies.beyond.command.run_beyond` measured:
the nominal sections' summaries and the Monte Carlo rows (:data:`SECTIONS`).
They are stored beside the campaigns (:func:`results_path`), so the report can be
written again from them without flying (:func:`render_stored`).
"""

from __future__ import annotations

import json
import math
import os
from importlib import resources
from pathlib import Path

from ..learning import DEFAULT_DOCS, DEFAULT_OUT
from ...results import atomic_write_text
from . import figures
from .claims import claim_rows
from .fast import fast_claims, fast_table
from .gyro import gyro_claims, gyro_tables
from .lag import lag_claims, lag_note, lag_tables
from .pitch import pitch_claims, pitch_table, turn_note
from .settings import (CRUISE_DRAG, HOLD_MARGIN, NOMINAL_SEEDS, SPEED_IMPROVED, TRIM_SETTLE,
                       TURN_WINDOW, gyro_on, gyro_plant, lag_campaign_time_constant)
from .speeds import (speed_campaign_claims, speed_campaign_table, speed_claims, speed_note,
                     speed_table)
from .turns import conditions_note, conditions_table, trim_table

__all__ = ["REPORT_FILE", "TEMPLATE_FILE", "RESULTS_FILE", "SECTIONS", "results_path",
           "save_results", "load_results", "write_report", "render_stored"]

REPORT_FILE = "beyond.md"
TEMPLATE_FILE = "report.md.tmpl"  # package data beside this module
RESULTS_FILE = Path("beyond") / "results.json"  # under the campaigns' directory
# The lists a results mapping holds: the nominal summaries and the Monte Carlo rows.
SECTIONS = ("nominal", "campaigns", "gyro", "gyro_campaigns", "conditions", "trims", "fast",
            "fast_campaigns", "lags", "lag_campaigns", "speeds", "speed_campaigns")


def results_path(out: Path = DEFAULT_OUT) -> Path:
    """Where the results of a study run into the campaign directory ``out`` are stored."""
    return Path(out) / RESULTS_FILE


def _plain(value):
    """numpy's scalars and arrays as the Python numbers and lists JSON writes."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not a result value")


def save_results(results: dict, path: Path) -> Path:
    """Write ``results`` (runs, stop_time, seeds and the :data:`SECTIONS`) as JSON."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(results, default=_plain, indent=1) + "\n")
    return path


def load_results(path: Path) -> dict:
    """The results :func:`save_results` wrote, with a clear error when there are none."""
    path = Path(path)
    try:
        results = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no stored beyond results; `seasquirt beyond` "
                                "writes them") from None
    missing = [key for key in ("runs", "seeds", *SECTIONS) if key not in results]
    if missing:
        raise ValueError(f"{path}: the stored beyond results lack {', '.join(missing)}; run "
                         "`seasquirt beyond` again")
    return results


def _figure_line(name: str, path: Path | None, docs: Path) -> str:
    """The markdown image of section ``name``'s figure and a blank line, or nothing."""
    if path is None:
        return ""
    return f"![{figures.FIGURES[name][1]}]({os.path.relpath(path, docs)})\n\n"


def _figures(results: dict, docs: Path) -> dict:
    folder = docs / "figures"
    drawn = {"pitch": figures.plot_pitch(results["nominal"], folder / figures.FIGURES["pitch"][0]),
             "gyro": figures.plot_gyro(results["gyro"], folder / figures.FIGURES["gyro"][0]),
             "turns": figures.plot_turns(results["conditions"], results["fast"],
                                         folder / figures.FIGURES["turns"][0]),
             "lag": figures.plot_lag(results["lags"], folder / figures.FIGURES["lag"][0]),
             "speeds": figures.plot_speeds(results["speeds"],
                                           folder / figures.FIGURES["speeds"][0])}
    return {f"{name}_figure": _figure_line(name, path, docs) for name, path in drawn.items()}


def _stop_note(stop_time) -> str:
    if stop_time is None or not math.isfinite(stop_time):
        return ""
    return f"; the stop time cut to {stop_time:g} s (a smoke test)"


def write_report(results: dict, docs: Path = DEFAULT_DOCS) -> Path:
    """Write ``docs/beyond.md`` and its figures (``docs/figures/beyond-*.png``) from ``results``."""
    docs = Path(docs)
    r = {key: list(results.get(key, ())) for key in SECTIONS}
    template = resources.files(__package__).joinpath(TEMPLATE_FILE).read_text()
    text = template.format(
        **_figures(r, docs), seeds=", ".join(map(str, results.get("seeds", NOMINAL_SEEDS))),
        runs=results["runs"], smoke=_stop_note(results.get("stop_time")),
        window=TURN_WINDOW, margin=HOLD_MARGIN, cruise_drag=CRUISE_DRAG,
        table=pitch_table(r["nominal"], r["campaigns"]),
        claims=claim_rows(pitch_claims(r["nominal"], r["campaigns"])),
        turn_note=turn_note(r["nominal"]),
        gyro_plant=", ".join(f"`{o}`" for o in gyro_plant()),
        gyro_on=", ".join(f"`{o}`" for o in gyro_on()),
        gyro_table=gyro_tables(r["gyro"], r["gyro_campaigns"]),
        gyro_claims=claim_rows(gyro_claims(r["gyro"], r["gyro_campaigns"])),
        conditions_table=conditions_table(r["conditions"]),
        conditions_note=conditions_note(r["conditions"]),
        speed_improved=SPEED_IMPROVED, trim_settle=TRIM_SETTLE, trim_table=trim_table(r["trims"]),
        fast_table=fast_table(r["fast"], r["fast_campaigns"]),
        fast_claims=claim_rows(fast_claims(r["fast"], r["fast_campaigns"])),
        lag_tau=lag_campaign_time_constant(), lag_table=lag_tables(r["lags"], r["lag_campaigns"]),
        lag_claims=claim_rows(lag_claims(r["lags"], r["lag_campaigns"])),
        lag_note=lag_note(r["lags"]),
        speed_table=speed_table(r["speeds"]), speed_note=speed_note(r["speeds"], r["conditions"]),
        speed_claims=claim_rows(speed_claims(r["speeds"])),
        speed_campaign_table=speed_campaign_table(r["speed_campaigns"]),
        speed_campaign_claims=claim_rows(speed_campaign_claims(r["speed_campaigns"])))
    path = docs / REPORT_FILE
    atomic_write_text(path, text)
    return path


def render_stored(out: Path = DEFAULT_OUT, docs: Path = DEFAULT_DOCS) -> Path:
    """Write the report again from the results a study run stored in ``out``, without flying.

    >>> render_stored("results/learning")  # doctest: +SKIP
    """
    return write_report(load_results(results_path(out)), docs)
