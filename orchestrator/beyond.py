"""Beyond the thesis (issue 16): Chapter 7.2's improvements measured against the thesis's loop.

    seasquirt beyond [--runs N] [--seeds N] [--workers 2] [--out results/learning]
                     [--docs DIR] [--scheduler ADDRESS] [--stop-time S]

Writes ``DOCS/beyond.md`` and ``DOCS/figures/beyond-turn.png``. Every improvement is
measured the same way, against the thesis's loop (``autonomous-baseline``) and the
loop issue 13 left (``autonomous`` without the improvement):

* on the nominal vehicle, ``autonomous`` seeds 1-5: the late depth steps meeting
  5 s / 5 %, the depth excursion the turns inside depth holds cause, the thrust std;
* on the learning study's Monte Carlo vehicles (the first ``--runs`` of
  ``orchestrator/campaigns/learning-*.toml``, default 200; the campaigns are the
  learning study's, resumed in the same directories, so a run is never made twice).

Built so far: item 1, the pitch term of the depth model (estimator readme, "Pitch
in the depth model"). The report lists the other items as not built.
"""

from __future__ import annotations

import math
import os
import sys
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .learning import DEFAULT_DOCS, DEFAULT_OUT, add_study_arguments, run_rows, run_with_client
from .learning_report import _number, _percent
from .metrics import LATE_START, channel_metrics, spec_compliance, turn_coupling
from .scenario import apply_overrides, load_scenario

__all__ = ["LOOPS", "ROWS", "turn_excursions", "nominal_summary", "run_beyond", "register"]

REPORT_FILE = "beyond.md"
FIGURE_FILE = "beyond-turn.png"
NOMINAL_SEEDS = (1, 2, 3, 4, 5)
DEFAULT_RUNS = 200  # [vehicles] issue 16: at least 200
TURN_WINDOW = 15.0  # [s] after a heading command change, inside a depth hold
HOLD_MARGIN = 10.0  # [s] the depth command constant this long before the turn


@dataclass(frozen=True)
class Loop:
    """One compared loop: its label, scenario and overrides, and its learning campaign."""

    label: str
    scenario: str
    overrides: tuple
    campaign: str


LOOPS = (Loop("thesis's loop", "autonomous-baseline", (), "learning-baseline"),
         Loop("issue 13's loop", "autonomous", ("estimator_depth.pitch_speed=0",),
              "learning-no-pitch"),
         Loop("+ pitch term (item 1)", "autonomous", (), "learning-pp"))
ROWS = tuple((loop.label, loop.campaign) for loop in LOOPS)


def turn_excursions(result, start: float = LATE_START) -> list:
    """(excursion, baseline) [ft] of each late turn inside a depth hold.

    The turns of :func:`seasquirt.metrics.turn_coupling` (heading steps whose
    window and baseline hold no depth step or excitation) starting at or after
    ``start``: the largest |true depth - command| in the :data:`TURN_WINDOW`
    after the step, and in the :data:`HOLD_MARGIN` before it (what the hold
    does without a turn: noise, waves).
    """
    return [(abs(turn["depth_excursion"]), turn["baseline"])
            for turn in turn_coupling(result, window=TURN_WINDOW, baseline=HOLD_MARGIN)
            if turn["time"] >= start]


def nominal_summary(loop: Loop, seeds=NOMINAL_SEEDS, stop_time: float | None = None,
                    fmu_dir: Path | None = None) -> dict:
    """The nominal vehicle flown by ``loop``: late depth steps, turn excursions, thrust std."""
    from .run import run_scenario
    steps = in_spec = 0
    excursions, held, delivered, iae, tracking, settling = [], [], [], [], [], []
    trace = None
    for seed in seeds:
        scenario = apply_overrides(load_scenario(loop.scenario), list(loop.overrides))
        scenario = scenario.with_experiment(
            seed=seed, **({} if stop_time is None else {"stop_time": stop_time}))
        result = run_scenario(scenario, out_dir=None, fmu_dir=fmu_dir, plot=False).result
        compliance = spec_compliance(result.time, result["plant.depth"],
                                     result["mission.depth_command"])
        steps, in_spec = steps + compliance.steps, in_spec + compliance.steps_met
        late_starts = set(compliance.starts)  # the steps spec_compliance counts as late
        for step in channel_metrics(result, "depth"):
            if step.start in late_starts:
                iae.append(step.iae / abs(step.size))
                tracking.append(step.tracking_iae / abs(step.size))
                settling.append(step.settling_time if step.settling_time is not None
                                else math.nan)
        excursions += turn_excursions(result)
        late = result.time >= LATE_START
        held.append(float(np.std(result["plant.thrust_vertical_held"][late])))
        delivered.append(float(np.std(result["plant.thrust_vertical_actual"][late])))
        trace = result if trace is None else trace  # the first seed's, for the figure
    return dict(label=loop.label, steps=steps, in_spec=in_spec, excursions=excursions,
                iae=_mean(iae), tracking=_mean(tracking), settling=_mean(settling),
                held=float(np.median(held)) if held else math.nan,
                delivered=float(np.median(delivered)) if delivered else math.nan,
                trace=trace)


def _mean(values) -> float:
    return float(np.mean(values)) if values else math.nan


def plot_turns(nominal: list, path: Path) -> Path:
    """Depth error and pitch of seed 1 around the late turns, one line per loop."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .plot import save_png
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for summary in nominal:
        result = summary["trace"]
        if result is None:
            continue
        late = result.time >= LATE_START
        t = result.time[late]
        top.plot(t, (result["plant.depth"] - result["mission.depth_command"])[late],
                 lw=0.8, label=summary["label"])
        bottom.plot(t, result["plant.pitch"][late], lw=0.8, label=summary["label"])
    for axis in (top, bottom):
        axis.grid(True, alpha=0.3)
    top.axhline(0.05, color="k", lw=0.5, ls="--")
    top.axhline(-0.05, color="k", lw=0.5, ls="--")
    top.set_ylim(-0.15, 0.15)
    top.set_ylabel("true depth - command [ft]")
    bottom.set_ylabel("pitch [deg]")
    bottom.set_xlabel("time [s] (autonomous, seed 1; heading steps at 230, 290, 350, 410 s)")
    top.legend(loc="upper right", fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_png(figure, path, dpi=110)


def _mean_excursion(summary: dict, part: int = 0) -> float:
    values = [turn[part] for turn in summary["excursions"]]
    return float(np.mean(values)) if values else math.nan


def _share_error(share: float, count: int) -> str:
    """The binomial sampling error of a share, in percentage points."""
    if not count or not math.isfinite(share):
        return ""
    return f" (+-{100.0 * math.sqrt(share * (1.0 - share) / count):.1f})"


def _verdict(better: bool, worse: bool) -> str:
    return "yes" if better else ("no: worse" if worse else "no change")


def _claims(nominal: list, campaigns: list) -> list:
    """(claim, measured, verdict) rows comparing the improvement with issue 13's loop."""
    thesis, before, after = nominal
    mc_before, mc_after = campaigns[1]["depth"], campaigns[2]["depth"]
    mean_before, mean_after = _mean_excursion(before), _mean_excursion(after)
    rows = [("Turns move the depth less (Chapter 7.2: 'the depth transients caused by heading "
             "changes could also be reduced' by the pitch measurement), nominal vehicle",
             f"mean turn excursion {_number(mean_before)} -> {_number(mean_after)} ft "
             f"(thesis's loop {_number(_mean_excursion(thesis))})",
             _verdict(mean_after < 0.8 * mean_before, mean_after > 1.2 * mean_before)),
            ("The nominal late depth steps are no slower (IAE of the true depth against the "
             "command, per ft of step)",
             f"{_number(before['iae'])} -> {_number(after['iae'])} ft s (tracking the reference "
             f"model {_number(before['tracking'])} -> {_number(after['tracking'])}; settling "
             f"{_number(before['settling'])} -> {_number(after['settling'])} s)",
             _verdict(after["iae"] < 0.95 * before["iae"], after["iae"] > 1.05 * before["iae"])),
            ("More late depth steps meet 5 s / 5 % (Monte Carlo)",
             f"{_percent(mc_before['step_share'])} -> {_percent(mc_after['step_share'])}"
             f"{_share_error(mc_after['step_share'], mc_after['steps'])}",
             _verdict(mc_after["step_share"] > mc_before["step_share"] + 0.02,
                      mc_after["step_share"] < mc_before["step_share"] - 0.02)),
            ("More vehicles meet it on every depth step (Monte Carlo)",
             f"{_percent(mc_before['vehicle_share'])} -> {_percent(mc_after['vehicle_share'])}"
             f"{_share_error(mc_after['vehicle_share'], campaigns[2]['runs'])}",
             _verdict(mc_after["vehicle_share"] > mc_before["vehicle_share"] + 0.02,
                      mc_after["vehicle_share"] < mc_before["vehicle_share"] - 0.02)),
            ("The vertical thrust is no busier (delivered std after 200 s, Monte Carlo median)",
             f"{_number(campaigns[1]['thrust_actual_std_median'])} -> "
             f"{_number(campaigns[2]['thrust_actual_std_median'])} lbf",
             _verdict(campaigns[2]["thrust_actual_std_median"]
                      <= campaigns[1]["thrust_actual_std_median"],
                      campaigns[2]["thrust_actual_std_median"]
                      > 1.1 * campaigns[1]["thrust_actual_std_median"]))]
    return rows


def _turn_note(nominal: list) -> str:
    """What the turns add to the hold's own wander, per loop, in a sentence."""
    added = [_mean_excursion(s) - _mean_excursion(s, part=1) for s in nominal]
    if not all(math.isfinite(a) for a in added):
        return ""
    parts = ", ".join(f"{s['label']} {_number(a)} ft" for s, a in zip(nominal, added))
    text = ("What a turn adds to the hold's own wander on the nominal vehicle (the mean turn "
            f"excursion less the mean before the turn): {parts}. ")
    if added[2] < 0.8 * added[1]:
        text += "The pitch term reduces it. "
    else:
        text += ("The pitch term does not reduce it: its gain is in the depth steps themselves, "
                 "whose thrust pitches the vehicle by 0.6-0.9 deg per lbf, which the term now "
                 "measures. ")
    text += "What the turns leave is item 2's (a feedforward from the heading loop)."
    if nominal[2]["iae"] > 1.05 * nominal[1]["iae"]:
        text += ("\n\nThe nominal steps are slower with the term (IAE and settling above). Told "
                 "the pitch, the filter identifies the heave alone, whose b2 (depth rate per lbf) "
                 "is larger (seed 1: 0.062 against 0.029-0.05), so pole placement designs "
                 "smaller gains, while the nose-up pitch a downward thrust causes still works "
                 "against the heave: the laws do not yet include the pitch path, the second "
                 "half of item 1.")
    return text


def _tables(nominal: list, campaigns: list) -> str:
    lines = ["| loop | nominal late depth steps in spec | IAE / tracking IAE per ft, mean "
             "settling [s] | turn excursion mean / max [ft] "
             "(turns) | before the turn, mean [ft] | thrust std held / delivered [lbf] | "
             "Monte Carlo depth steps in spec | vehicles: every depth step | Monte Carlo "
             "thrust std held / delivered [lbf] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for summary, row in zip(nominal, campaigns):
        excursions = [turn[0] for turn in summary["excursions"]]
        excursion = (f"{_number(_mean_excursion(summary))} / {_number(max(excursions))} "
                     f"({len(excursions)}) | {_number(_mean_excursion(summary, part=1))}"
                     if excursions else "- (0) | -")
        depth = row["depth"]
        lines.append(f"| {summary['label']} | {summary['in_spec']}/{summary['steps']} | "
                     f"{_number(summary['iae'])} / {_number(summary['tracking'])}, "
                     f"{_number(summary['settling'])} | "
                     f"{excursion} | {_number(summary['held'])} / "
                     f"{_number(summary['delivered'])} | "
                     f"{depth['steps_in_spec']}/{depth['steps']} "
                     f"({_percent(depth['step_share'])}) | "
                     f"{_percent(depth['vehicle_share'])} of {row['runs']} | "
                     f"{_number(row['thrust_held_std_median'])} / "
                     f"{_number(row['thrust_actual_std_median'])} |")
    return "\n".join(lines)


_REPORT = """# Beyond the thesis: Chapter 7.2's improvements, measured

<!-- generated by `seasquirt beyond`; do not edit by hand -->

Each improvement is an option of the FMUs, off by default in the FMUs (their defaults are the
loop issue 13 left); a scenario turns it on. Every row flies the `autonomous` mission (Section
6.2.2, six-dof plant, 2 ft/s, depth steps at 260, 320, 380, 440 s and a heading step inside
each of the first three depth holds): on the nominal vehicle (seeds {seeds}) and on the
learning study's Monte Carlo vehicles (the first {runs} of `orchestrator/campaigns/learning-*.toml`:
coefficients +-50 %, the thrusters' set-point errors, buoyancy, gauge noise 0-0.05 ft){smoke}.
A depth step counts if it starts after 200 s and meets the spec if the true depth stays within
5 % of the step after at most 5 s per ft, with overshoot <= 5 %. The turn excursion is the
largest |true depth - command| in the {window:g} s after a heading step inside a depth hold
(no depth step or excitation from {margin:g} s before it to the window's end), after 200 s. IAE
per ft: the integral of |true depth - command| over a late step, divided by the step's size;
tracking IAE the same against the reference model the laws follow.

## 1. Pitch in the depth loop (built: `pitch_speed`)

The depth EKF reads the pitch sensor: the kinematic term -u (sin theta - trim) moves the
predicted depth (SeaSquirtEstimator readme, "Pitch in the depth model"). `autonomous` turns it
on with u = 2 ft/s.

{table}

![depth error and pitch around the late turns]({figure})

| claim | measured | verdict |
|---|---|---|
{claims}

{turn_note}

## 2.-5. Not built yet

2. A feedforward from the heading loop to the depth loop (or a MIMO design from the identified
   models); 3. thruster dynamics identified on line; 4. the yaw-rate gyro with its bias in the
   heading estimator; 5. speed as a scheduled variable. Each will be an option measured here the
   same way.

Regenerate: `seasquirt beyond --runs N --workers 2` (the Monte Carlo rows resume the learning
study's campaigns in `results/learning/`).
"""


def write_report(nominal: list, campaigns: list, docs: Path, runs: int,
                 stop_time: float | None = None, seeds=NOMINAL_SEEDS) -> Path:
    """Write ``docs/beyond.md`` and its figure from :func:`nominal_summary` and campaign rows."""
    from .results import atomic_write_text
    docs = Path(docs)
    figure = plot_turns(nominal, docs / "figures" / FIGURE_FILE)
    claims = "\n".join(f"| {claim} | {measured} | {verdict} |"
                       for claim, measured, verdict in _claims(nominal, campaigns))
    smoke = (f"; the stop time cut to {stop_time:g} s (a smoke test)"
             if stop_time is not None else "")
    text = _REPORT.format(turn_note=_turn_note(nominal), seeds=", ".join(map(str, seeds)),
                          runs=runs, smoke=smoke,
                          window=TURN_WINDOW, margin=HOLD_MARGIN,
                          table=_tables(nominal, campaigns),
                          figure=os.path.relpath(figure, docs), claims=claims)
    path = docs / REPORT_FILE
    atomic_write_text(path, text)
    return path


def run_beyond(runs: int = DEFAULT_RUNS, out: Path = DEFAULT_OUT, docs: Path = DEFAULT_DOCS,
               workers: int = 2, client=None, fmu_dir: Path | None = None,
               stop_time: float | None = None, progress: bool = True, stream=None,
               seeds=NOMINAL_SEEDS) -> Path:
    """Fly :data:`LOOPS` on the nominal vehicle and the Monte Carlo vehicles; write the report.

    The arguments are :func:`seasquirt.learning.run_learning`'s (``runs``: the
    Monte Carlo vehicles per loop), and ``seeds``, the nominal missions' seeds.
    """
    stream = stream or sys.stderr
    started = wallclock.perf_counter()
    nominal = [nominal_summary(loop, seeds=tuple(seeds), stop_time=stop_time, fmu_dir=fmu_dir)
               for loop in LOOPS]
    print(f"beyond: nominal vehicle flown ({wallclock.perf_counter() - started:.0f} s)",
          file=stream, flush=True)
    campaigns = run_rows(ROWS, runs=runs, out=out, workers=workers, client=client,
                         fmu_dir=fmu_dir, stop_time=stop_time, progress=progress, stream=stream)
    path = write_report(nominal, campaigns, docs, runs=runs, stop_time=stop_time,
                        seeds=tuple(seeds))
    print(f"wrote {path} ({wallclock.perf_counter() - started:.0f} s)", file=stream)
    return path


def _cmd_beyond(args) -> int:
    if args.seeds < 1:
        print(f"seasquirt: error: --seeds {args.seeds} must be >= 1", file=sys.stderr)
        return 2
    return run_with_client(args, run_beyond, seeds=range(1, args.seeds + 1))


def register(subparsers) -> None:
    """Add ``seasquirt beyond`` to the CLI."""
    parser = subparsers.add_parser(
        "beyond", help="Chapter 7.2's improvements against the thesis's loop: docs/beyond.md")
    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS,
                        help=f"Monte Carlo vehicles per loop (default {DEFAULT_RUNS}); the "
                             "campaigns are the learning study's, shared")
    parser.add_argument("--seeds", type=int, default=len(NOMINAL_SEEDS),
                        help=f"nominal missions, seeds 1..N (default {len(NOMINAL_SEEDS)})")
    add_study_arguments(parser, REPORT_FILE)
    parser.set_defaults(func=_cmd_beyond)
