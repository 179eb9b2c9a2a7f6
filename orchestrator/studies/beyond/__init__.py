"""Beyond the thesis: Chapter 7.2's improvements measured against the thesis's loop.

    seasquirt beyond [--runs N] [--seeds N] [--workers 2] [--out results/learning]
                     [--docs DIR] [--scheduler ADDRESS] [--stop-time S]

Writes ``DOCS/beyond.md`` with one figure per improvement in ``DOCS/figures/beyond-*.png``,
and stores what it measured in ``OUT/beyond/results.json`` (:func:`render_stored` writes
the report again from it). Every improvement is measured against the thesis's loop
(``autonomous-baseline``) and ``autonomous`` without the improvement:

* on the nominal vehicle, ``autonomous`` seeds 1-5: the late depth steps meeting
  5 s / 5 %, the depth excursion the turns inside depth holds cause, the thrust std;
* on the learning study's Monte Carlo vehicles (the first ``--runs`` of
  ``orchestrator/campaigns/learning-*.toml``, default 200; the campaigns are the
  learning study's, resumed in the same directories, so a run is never made twice).

One module per improvement, each with its nominal flights, table and claims:
:mod:`.pitch` (pitch in the depth model), :mod:`.gyro` (the gyro-aided heading),
:mod:`.turns` and :mod:`.fast` (where turns move the depth, and what removes it at
3 ft/s), :mod:`.lag` (the thruster lag ignored, known or fitted) and :mod:`.speeds`
(speed as a scheduled variable). :mod:`.settings` holds what they fly, read from the
campaign TOMLs where a nominal row and a Monte Carlo row share it; :mod:`.figures`,
:mod:`.report` (with its template ``report.md.tmpl``) and :mod:`.command` (the CLI and
the worker pool of :mod:`.pool`) put them together.
"""

from .command import monte_carlo_rows, nominal_jobs, register, run_beyond
from .fast import fast_case_summary, fast_cases
from .flights import turn_excursions
from .gyro import gyro_summary
from .lag import lag_cases, lag_overrides, lag_summary
from .pitch import nominal_summary
from .report import load_results, render_stored, results_path, save_results, write_report
from .settings import (FAST_ROWS, GYRO_MISSIONS, GYRO_ROWS, LAG_MODES, LAG_ROWS, SPEED_MODES,
                       SPEED_ROWS, TURN_CONDITIONS, Loop, gyro_on, gyro_plant, loop_rows, loops)
from .speeds import segment_speeds, speed_summary
from .turns import at_speed, trim_at_speed, turn_condition_summary

__all__ = ["Loop", "loops", "loop_rows", "FAST_ROWS", "GYRO_MISSIONS", "GYRO_ROWS", "LAG_MODES",
           "LAG_ROWS", "SPEED_MODES", "SPEED_ROWS", "TURN_CONDITIONS", "gyro_on", "gyro_plant",
           "at_speed", "turn_condition_summary", "turn_excursions", "trim_at_speed",
           "nominal_summary", "gyro_summary", "lag_overrides", "lag_cases", "lag_summary",
           "fast_cases", "fast_case_summary", "segment_speeds", "speed_summary",
           "nominal_jobs", "monte_carlo_rows", "run_beyond", "write_report", "save_results",
           "load_results", "results_path", "render_stored", "register"]
