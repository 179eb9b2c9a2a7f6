"""The laws' design found by measurement: choose on the first vehicles, report on the others.

``seasquirt law-design [--select N] [--report] [--out DIR]`` flies each pole
pair of :data:`PAIRS` (the depth PP law's parameters over the learning study's
PP row, ``learning-pp``: the same vehicles, estimator and judge) on the first
``N`` vehicles (default 200), chooses the pair with the most late depth steps
in spec among those meeting the study's other targets (heading steps >= 95 %,
delivered thrust std in the holds < 0.3 lbf, no envelope exceedance over 0.5
ft), then flies that pair without the feedforward, without the hold trim and
without both (:func:`additions`) and chooses again among all. With
``--report`` it flies the chosen design, one change at a time back toward the
default, and the fixed PD on the other vehicles (201 to 1000), which the
choice never saw. It writes ``DIR/law-design.md`` and ``DOCS/law-design.md``.
Every campaign resumes.

A design is a set of ``[fixed]`` values over ``learning-pp`` (set after the
draws, so the vehicles stay the same)."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from ..campaign.command import add_run_timeout_argument
from ..campaign.isolation import DEFAULT_RUN_TIMEOUT
from ..campaign.runner import ROWS_FILE, read_rows, run_campaign, start_client
from ..campaign.spec import campaign_from_data, load_campaign
from .learning_report import TARGETS, format_percent, row_summary

__all__ = ["Design", "PAIRS", "additions", "FIXED_PD", "design_spec", "summaries", "choose", "report",
           "register", "SELECT_RUNS"]

TARGETS_THRUST_HOLDS = 0.3  # [lbf] delivered thrust std in the holds, less than
BASE = "learning-pp"  # the vehicles, the mission, the estimator and the judge
DEFAULT_DOCS = Path(__file__).resolve().parents[2] / "docs"  # the source tree's docs/
SELECT_RUNS = 200  # [-] the vehicles the choice sees; the report flies the rest of 1000
DEFAULT_OUT = Path("results") / "law-design"


@dataclass(frozen=True)
class Design:
    """One design: a label and the ``[fixed]`` values it sets over ``learning-pp``."""

    label: str
    name: str  # the campaign's name (its folder)
    fixed: dict = field(default_factory=dict)
    scenario: str | None = None  # another scenario than learning-pp's (the fixed PD)


def _poles(first, second):
    return {"controller_depth.pole_1": first, "controller_depth.pole_2": second}


NO_FEEDFORWARD = {"controller_depth.feedforward": False}
NO_TRIM = {"controller_depth.hold_integral_time": 0.0}
# The pole pair of the depth law: the default, the fast rate pole a first
# measurement pointed at (.86 / .2, as a fixed PD's), and pairs between them.
# The holds' thrust std grows about as 2 - pole_1 - pole_2 (the loop's gain on the
# gauge's noise), so pairs summing to more than about 1.15 may meet its target.
PAIRS = (
    Design("PP as it is: poles .7 / .8, feedforward, hold trim", "design-pp-default"),
    Design("PP, poles .86 / .2", "design-pp-86-20", _poles(0.86, 0.2)),
    Design("PP, poles .8 / .2", "design-pp-80-20", _poles(0.8, 0.2)),
    Design("PP, poles .86 / .3", "design-pp-86-30", _poles(0.86, 0.3)),
    Design("PP, poles .9 / .3", "design-pp-90-30", _poles(0.9, 0.3)),
    Design("PP, poles .8 / .4", "design-pp-80-40", _poles(0.8, 0.4)),
    Design("PP, poles .86 / .4", "design-pp-86-40", _poles(0.86, 0.4)),
    Design("PP, poles .86 / .5", "design-pp-86-50", _poles(0.86, 0.5)),
    Design("PP, poles .9 / .5", "design-pp-90-50", _poles(0.9, 0.5)),
)


def additions(pair: Design) -> tuple:
    """``pair`` without the feedforward, without the hold trim, and without both."""
    base = pair.label.split(":")[0] if pair is PAIRS[0] else pair.label
    return (Design(f"{base}, no feedforward", f"{pair.name}-noff",
                   {**pair.fixed, **NO_FEEDFORWARD}),
            Design(f"{base}, no hold trim", f"{pair.name}-notrim", {**pair.fixed, **NO_TRIM}),
            Design(f"{base}, neither", f"{pair.name}-bare",
                   {**pair.fixed, **NO_FEEDFORWARD, **NO_TRIM}))


FIXED_PD = Design("fixed PD, 8 lbf/ft and 12 lbf s/ft", "design-fixed-pd",
                  scenario="autonomous-fixed-pd")


def design_spec(design: Design):
    """The campaign of ``design``: ``learning-pp`` with its fixed values (and scenario)."""
    base = load_campaign(BASE)
    raw = dict(base.raw, name=design.name, description=design.label,
               fixed={**base.raw.get("fixed", {}), **design.fixed})
    raw.pop("extends", None)
    if design.scenario is not None:
        raw["scenario"] = design.scenario
    return campaign_from_data(raw, base.source, Path(base.source).resolve().parent)


def _rows(out: Path, design: Design, first: int, last: int) -> list:
    rows = [r for r in read_rows(out / design.name / ROWS_FILE)
            if r.get("run", "").isdigit() and first <= int(r["run"]) < last]
    return sorted(rows, key=lambda r: int(r["run"]))


def fly(designs, count: int, out: Path, client, run_timeout: float, stream) -> None:
    """Run (resume) each design's campaign on its first ``count`` vehicles."""
    for design in designs:
        spec = design_spec(design)
        done = len(_rows(out, design, 0, count))
        print(f"law design {design.label}: {done} of {count} run(s) done", file=stream,
              flush=True)
        if done < count:
            run_campaign(spec, out / design.name, client=client, resume=True,
                         limit=count - done, run_timeout=run_timeout, progress=False,
                         plot=False)


def summaries(designs, out: Path, first: int, last: int) -> list:
    """One :func:`learning_report.row_summary` per design, over vehicles [first, last)."""
    return [row_summary(d.label, d.name, _rows(out, d, first, last)) for d in designs]


def _meets_the_other_targets(summary) -> bool:
    return (summary["heading"]["step_share"] >= TARGETS["heading_step_share"]
            and summary["thrust_holds_std_median"] < TARGETS_THRUST_HOLDS
            and not summary["depth"]["envelope_max"] > TARGETS["envelope_limit"]
            and summary["non_finite"] == 0)


def choose(found: list) -> dict:
    """The summary with the most late depth steps in spec among those meeting the rest.

    Ties go to more vehicles on every step. With none meeting the other targets,
    the best by depth steps alone (the report says so).
    """
    eligible = [s for s in found if _meets_the_other_targets(s)] or found
    return max(eligible, key=lambda s: (s["depth"]["step_share"], s["depth"]["vehicle_share"]))


def _table(found: list) -> list:
    lines = ["| design | vehicles | late depth steps in spec | vehicles, every step | "
             "heading steps | thrust std in the holds / after 200 s [lbf] | "
             "envelope max [ft] |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for s in found:
        depth = s["depth"]
        lines.append(f"| {s['label']} | {s['runs']} | {format_percent(depth['step_share'])} "
                     f"({depth['steps_in_spec']}/{depth['steps']}) | "
                     f"{format_percent(depth['vehicle_share'])} | "
                     f"{format_percent(s['heading']['step_share'])} | "
                     f"{s['thrust_holds_std_median']:.3f} / "
                     f"{s['thrust_actual_std_median']:.3f} | {depth['envelope_max']:.3g} |")
    return lines


def report(selection: list, chosen: dict, reported: list | None, select_runs: int) -> str:
    """The Markdown of the selection table, the choice and (if flown) the report table."""
    lines = ["# The depth law's design, chosen by measurement", "",
             "GENERATED by `seasquirt law-design --report`; do not edit by hand.", "",
             f"Chosen on the first {select_runs} vehicles of `{BASE}` (late depth steps in spec, "
             "among the designs meeting the other targets: heading steps >= 95 %, the "
             "delivered thrust's std in the holds < 0.3 lbf (10 s after each depth command "
             "change left out), no envelope exceedance over 0.5 ft). First the pole pairs, "
             "then the feedforward and the hold trim taken out on the pair chosen:", ""]
    lines += _table(selection)
    meeting = [s["label"] for s in selection[:-1] if _meets_the_other_targets(s)]
    why = (f"{len(meeting)} of {len(selection) - 1} designs meet the other targets"
           if meeting else
           "no design meets the other targets, so the choice is by depth steps alone")
    lines += ["", f"Chosen: **{chosen['label']}**: {why}.", ""]
    if reported:
        lines += [f"On the other vehicles ({select_runs + 1} to 1000), which the choice never "
                  "saw: the chosen design, then one change at a time back toward the default, "
                  "and the fixed PD.", ""]
        lines += _table(reported)
    return "\n".join(lines) + "\n"


def _ablation(chosen_label: str, designs=None) -> list:
    """The chosen design, then its changes undone one at a time, toward the default.

    ``designs`` are those flown (default: the pairs and every pair's additions).
    """
    designs = designs or [d for pair in PAIRS for d in (pair, *additions(pair))]
    chosen = next(d for d in designs if d.label == chosen_label)
    default = PAIRS[0]
    steps = [chosen]
    for key in sorted(chosen.fixed):
        fixed = {k: v for k, v in steps[-1].fixed.items() if k != key}
        match = next((d for d in designs if d.fixed == fixed), None)
        if match is not None and match not in steps:
            steps.append(match)
    if default not in steps:
        steps.append(default)
    return steps + [FIXED_PD]


def run_law_design(select_runs: int = SELECT_RUNS, with_report: bool = False,
                   out: Path = DEFAULT_OUT, workers: int = 2,
                   run_timeout: float = DEFAULT_RUN_TIMEOUT, stream=None,
                   docs: Path | None = DEFAULT_DOCS) -> Path:
    """Fly the selection (and the report), write ``law-design.md`` to ``out`` and ``docs``.

    Returns the path written in ``out``.
    """
    stream = stream or sys.stderr
    out = Path(out)
    client, cluster = start_client(None, workers)
    try:
        fly(PAIRS + (FIXED_PD,), select_runs, out, client, run_timeout, stream)
        pair_label = choose(summaries(PAIRS, out, 0, select_runs))["label"]
        pair = next(d for d in PAIRS if d.label == pair_label)
        flown = PAIRS + additions(pair)
        fly(additions(pair), select_runs, out, client, run_timeout, stream)
        selection = summaries(flown + (FIXED_PD,), out, 0, select_runs)
        chosen = choose(selection[:-1])
        reported = None
        if with_report:
            steps = _ablation(chosen["label"], flown)
            fly(steps, 1000, out, client, run_timeout, stream)
            reported = summaries(steps, out, select_runs, 1000)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    text = report(selection, chosen, reported, select_runs)
    path = out / "law-design.md"
    for folder in (out, docs):
        if folder is not None:
            Path(folder).mkdir(parents=True, exist_ok=True)
            (Path(folder) / "law-design.md").write_text(text)
            print(f"wrote {Path(folder) / 'law-design.md'}", file=stream)
    return path


def register(subparsers) -> None:
    """``seasquirt law-design``."""
    parser = subparsers.add_parser(
        "law-design", help="choose the depth law's design on the first vehicles of the "
                           "learning study, report it on the others")
    parser.add_argument("--select", type=int, default=SELECT_RUNS, metavar="N",
                        help=f"vehicles the choice sees (default {SELECT_RUNS})")
    parser.add_argument("--report", action="store_true",
                        help="also fly the chosen design, its ablation and the fixed PD on "
                             "the other vehicles up to 1000")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"campaign folders and law-design.md (default {DEFAULT_OUT})")
    parser.add_argument("--docs", type=Path, default=DEFAULT_DOCS,
                        help="where law-design.md also goes (default: the source tree's docs/)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    add_run_timeout_argument(parser)
    parser.set_defaults(func=lambda args: 0 if run_law_design(
        args.select, args.report, args.out, args.workers, args.run_timeout,
        docs=args.docs) else 1)
