"""The laws' design found by measurement: choose on the first vehicles, report on the others.

``seasquirt law-design [--law LAW ...] [--select N] [--report] [--out DIR]``
flies each design of a law (:data:`law_designs.LAWS`: pole placement's pole
pairs, LQG's weights, sliding mode's surface and boundary-layer poles; the
depth law's parameters over the law's learning-study row, ``learning-pp``,
``-lqg``, ``-sm``: the same vehicles, estimator and judge) on the first ``N``
vehicles (default 200). It chooses the design with the most late depth steps in
spec among those meeting the study's other targets (heading steps >= 95 %,
delivered thrust std in the holds < 0.3 lbf, no envelope exceedance over 0.5
ft) whose nominal missions (:func:`nominal`: seeds 1 to 5 of the default and
the accelerometer vehicle and of the buoyancy jump, flown with the law) meet
every late step with that thrust on every seed; if none does, the one that does
best there. For pole placement it then flies the pair chosen without the feedforward,
without the hold trim and without both (:func:`law_designs.additions`) and
chooses again among all. With ``--report`` it flies the chosen design (for
pole placement, one change at a time back toward the thesis's) and the fixed
PD on the other vehicles (201 to 1000), which the choice never saw. It writes
``DIR/law-design.md`` and ``DOCS/law-design.md``. Every campaign resumes.

A design is a set of ``[fixed]`` values over its base campaign (set after the
draws, so the vehicles stay the same)."""

from __future__ import annotations

import dataclasses
import json
import sys
import tempfile
from pathlib import Path

from ..campaign.command import add_run_timeout_argument
from ..campaign.isolation import DEFAULT_RUN_TIMEOUT
from ..campaign.report import safety_net_limits
from ..campaign.runner import ROWS_FILE, read_rows, run_campaign, start_client
from ..campaign.spec import campaign_from_data, load_campaign
from ..metrics import learning_metrics
from ..scenario import apply_overrides, load_scenario
from .law_designs import AS_FLOWN, FIXED_PD, LAWS, Design, additions
from .learning_report import TARGETS, format_percent, row_summary

__all__ = ["design_fixed", "design_spec", "summaries", "choose", "nominal", "report", "register",
           "SELECT_RUNS", "run_law_design"]

TARGETS_THRUST_HOLDS = 0.3  # [lbf] delivered thrust std in the holds, less than
NOMINAL_SEEDS = (1, 2, 3, 4, 5)  # [-] the nominal mission's seeds a choice must fly
DEFAULT_DOCS = Path(__file__).resolve().parents[2] / "docs"  # the source tree's docs/
SELECT_RUNS = 200  # [-] the vehicles the choice sees; the report flies the rest of 1000
DEFAULT_OUT = Path("results") / "law-design"


def design_fixed(design: Design) -> dict:
    """The values ``design`` sets over its base campaign: the heading law and the
    gate as flown (:data:`law_designs.AS_FLOWN`) and the design's own."""
    return {**AS_FLOWN[design.base], **design.fixed}


def design_spec(design: Design):
    """The campaign of ``design``: its base campaign with its fixed values (and scenario)."""
    base = load_campaign(design.base)
    raw = dict(base.raw, name=design.name, description=design.label,
               fixed={**base.raw.get("fixed", {}), **design_fixed(design)})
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


def nominal(design: Design, scenarios, fmu_dir=None, seeds=NOMINAL_SEEDS) -> dict:
    """Fly ``design`` on the nominal missions: each of ``scenarios`` (the law's default
    and accelerometer vehicles and the buoyancy jump) on ``seeds``, its fixed values set.

    Returns
    -------
    dict
        ``depth_steps`` / ``depth_in_spec`` and ``heading_steps`` / ``heading_in_spec``
        (late steps, all runs), ``thrust_holds_max`` [lbf] (the delivered thrust's
        std in the holds, the largest of any run) and ``passes``: every late step in
        spec and that std under the target on every run.
    """
    from ..run import run_scenario

    assignments = [f"{key}={json.dumps(value)}"
                   for key, value in sorted(design_fixed(design).items())]
    found = {"depth_steps": 0, "depth_in_spec": 0, "heading_steps": 0, "heading_in_spec": 0,
             "thrust_holds_max": 0.0}
    for name in scenarios:
        scenario = apply_overrides(_layered(name), assignments)
        for seed in seeds:
            seeded = dataclasses.replace(scenario, experiment=dataclasses.replace(
                scenario.experiment, seed=seed))
            output = run_scenario(seeded, out_dir=None, fmu_dir=fmu_dir, plot=False)
            if output.error:
                raise RuntimeError(f"{design.label}, {name} seed {seed}: {output.error}")
            metrics = learning_metrics(output.result, safety_net_limits(scenario))
            for channel in ("depth", "heading"):
                found[f"{channel}_steps"] += int(metrics[f"{channel}.late_steps"])
                found[f"{channel}_in_spec"] += int(metrics[f"{channel}.late_steps_in_spec"])
            found["thrust_holds_max"] = max(found["thrust_holds_max"],
                                            float(metrics["depth.thrust_actual_std_holds"]))
    found["passes"] = (found["depth_in_spec"] == found["depth_steps"]
                       and found["heading_in_spec"] == found["heading_steps"]
                       and found["thrust_holds_max"] < TARGETS_THRUST_HOLDS)
    return found


def _layered(name):
    """The scenario ``name``, or the layers of a tuple of names, the last applied last
    (a fault scenario of the ``autonomous`` loop flown with another law's loop)."""
    if isinstance(name, str):
        return load_scenario(name)
    with tempfile.TemporaryDirectory(prefix="seasquirt-law-design-") as folder:
        path = Path(folder) / "layers.toml"
        path.write_text(f"name = {json.dumps('+'.join(name))}\n"
                        f"description = {json.dumps('the layers of ' + ', '.join(name))}\n"
                        f"extends = {json.dumps(list(name))}\n")
        return load_scenario(str(path))


def choose(found: list, nominal_of=None) -> dict:
    """The summary with the most late depth steps in spec among those meeting the rest.

    Ties go to more vehicles on every step. ``nominal_of(summary)`` (optional) flies
    a candidate's nominal missions (:func:`nominal`), tried best first; the first that
    passes is chosen and every candidate tried keeps its result under ``nominal``.
    If none passes, the one that does best there: the most late depth steps in spec,
    then the smallest largest thrust std in the holds (a design that meets the
    vehicles' steps but not a fault is not chosen over one that flies both). With
    none meeting the other targets, the best by depth steps alone (the report says
    so).
    """
    eligible = [s for s in found if _meets_the_other_targets(s)] or found
    ranked = sorted(eligible, key=lambda s: (s["depth"]["step_share"],
                                             s["depth"]["vehicle_share"]), reverse=True)
    if nominal_of is None:
        return ranked[0]
    for summary in ranked:
        summary["nominal"] = nominal_of(summary)
        if summary["nominal"]["passes"]:
            return summary
    return max(ranked, key=lambda s: (s["nominal"]["depth_in_spec"],
                                      -s["nominal"]["thrust_holds_max"]))


def _nominal_cell(summary) -> str:
    check = summary.get("nominal")
    if check is None:
        return "-"
    return (f"{check['depth_in_spec']}/{check['depth_steps']}, "
            f"{check['heading_in_spec']}/{check['heading_steps']}, "
            f"{check['thrust_holds_max']:.3f}")


def _table(found: list) -> list:
    lines = ["| design | vehicles | late depth steps in spec | vehicles, every step | "
             "heading steps | thrust std in the holds / after 200 s [lbf] | "
             "envelope max [ft] | nominal: depth, heading steps, thrust in the holds max |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for s in found:
        depth = s["depth"]
        lines.append(f"| {s['label']} | {s['runs']} | {format_percent(depth['step_share'])} "
                     f"({depth['steps_in_spec']}/{depth['steps']}) | "
                     f"{format_percent(depth['vehicle_share'])} | "
                     f"{format_percent(s['heading']['step_share'])} | "
                     f"{s['thrust_holds_std_median']:.3f} / "
                     f"{s['thrust_actual_std_median']:.3f} | {depth['envelope_max']:.3g} | "
                     f"{_nominal_cell(s)} |")
    return lines


def report(title: str, selection: list, chosen: dict, reported: list | None,
           select_runs: int) -> list:
    """The Markdown lines of one law: its selection table, the choice and (if flown)
    the report table. ``selection``'s last row is the fixed PD."""
    lines = [f"## {title}", ""]
    lines += _table(selection)
    meeting = [s["label"] for s in selection[:-1] if _meets_the_other_targets(s)]
    why = (f"{len(meeting)} of {len(selection) - 1} designs meet the other targets"
           if meeting else
           "no design meets the other targets, so the choice is by depth steps alone")
    if chosen.get("nominal") is not None and not chosen["nominal"]["passes"]:
        why += ("; none passes the nominal missions, so the one that does best there (most "
                "late depth steps in spec, then the smallest thrust std in the holds)")
    lines += ["", f"Chosen: **{chosen['label']}**: {why}.", ""]
    if reported:
        lines += [f"On the other vehicles ({select_runs + 1} to 1000), which the choice never "
                  "saw:", ""]
        lines += _table(reported) + [""]
    return lines


def _ablation(chosen_label: str, designs) -> list:
    """The chosen design, then its changes undone one at a time, toward the thesis's
    design (``designs[0]``), and the fixed PD."""
    chosen = next(d for d in designs if d.label == chosen_label)
    thesis = designs[0]
    steps = [chosen]
    for key in sorted(set(chosen.fixed) - set(thesis.fixed)):
        fixed = {k: v for k, v in steps[-1].fixed.items() if k != key}
        match = next((d for d in designs if d.fixed == fixed), None)
        if match is not None and match not in steps:
            steps.append(match)
    if thesis not in steps:
        steps.append(thesis)
    return steps + [FIXED_PD]


def _study_law(law, select_runs, with_report, out, client, run_timeout, stream, fmu_dir):
    """Fly, choose and (optionally) report one law; return its Markdown lines."""
    fly(law.designs + (FIXED_PD,), select_runs, out, client, run_timeout, stream)
    flown = law.designs
    by_label = {d.label: d for d in flown}
    checked = {}

    def nominal_of(summary):
        label = summary["label"]
        if label not in checked:
            checked[label] = nominal(by_label[label], law.nominal_scenarios, fmu_dir)
        return checked[label]

    if law.with_additions:
        pair = by_label[choose(summaries(flown, out, 0, select_runs), nominal_of)["label"]]
        fly(additions(pair), select_runs, out, client, run_timeout, stream)
        flown = law.designs + additions(pair)
        by_label.update((d.label, d) for d in additions(pair))
    selection = summaries(flown + (FIXED_PD,), out, 0, select_runs)
    chosen = choose(selection[:-1], nominal_of)
    for summary in selection[:-1]:
        summary.setdefault("nominal", checked.get(summary["label"]))
    print(f"law design {law.title}: chose {chosen['label']}", file=stream, flush=True)
    reported = None
    if with_report:
        steps = (_ablation(chosen["label"], flown) if law.with_additions
                 else [by_label[chosen["label"]], FIXED_PD])
        fly(steps, 1000, out, client, run_timeout, stream)
        reported = summaries(steps, out, select_runs, 1000)
    return report(law.title, selection, chosen, reported, select_runs)


def run_law_design(laws=tuple(LAWS), select_runs: int = SELECT_RUNS, with_report: bool = False,
                   out: Path = DEFAULT_OUT, workers: int = 2,
                   run_timeout: float = DEFAULT_RUN_TIMEOUT, stream=None,
                   docs: Path | None = DEFAULT_DOCS, fmu_dir=None) -> Path:
    """Fly each law's selection (and report), write ``law-design.md`` to ``out`` and ``docs``.

    Returns the path written in ``out``.
    """
    stream = stream or sys.stderr
    out = Path(out)
    lines = ["# The depth law's design, chosen by measurement", "",
             "GENERATED by `seasquirt law-design --report`; do not edit by hand.", "",
             f"Each law's designs fly the first {select_runs} vehicles of its learning-study row "
             "(`learning-pp`, `-lqg`, `-sm`: the same vehicles, estimator and judge). The "
             "choice: the most late depth steps in spec among the designs meeting the other "
             "targets (heading steps >= 95 %, the delivered thrust's std in the holds < 0.3 lbf "
             "(10 s after each depth command change left out), no envelope exceedance over "
             "0.5 ft) whose nominal missions, tried best first, meet every late step with that "
             "thrust on seeds 1 to 5 of the default and the accelerometer vehicle and of "
             "`fault-buoyancy-jump` (2 lbf of buoyancy lost at 100 s) flown with the law (the "
             "nominal column: depth steps, heading steps, the largest thrust std in the holds "
             "[lbf]). "
             "Pole placement's pairs, then the feedforward and the hold trim taken out on the "
             "pair chosen; the fixed PD is the row every adaptive law must beat. Every design "
             "flies the depth EKF's R fixed (`r_noise_reference` 0), as the sweep was first "
             "flown; the defaults' R follows the gauge's noise in the holds (SeaSquirtEstimator "
             "readme, \"R from the gauge's noise\"), as the learning study's rows fly it.", ""]
    client, cluster = start_client(None, workers)
    try:
        for key in laws:
            lines += _study_law(LAWS[key], select_runs, with_report, out, client, run_timeout,
                                stream, fmu_dir)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    text = "\n".join(lines).rstrip() + "\n"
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
        "law-design", help="choose each depth law's design on the first vehicles of the "
                           "learning study, report it on the others")
    parser.add_argument("--law", nargs="+", choices=tuple(LAWS), default=list(LAWS),
                        help="the laws to study (default: all)")
    parser.add_argument("--select", type=int, default=SELECT_RUNS, metavar="N",
                        help=f"vehicles the choice sees (default {SELECT_RUNS})")
    parser.add_argument("--report", action="store_true",
                        help="also fly the chosen designs (pole placement's with its "
                             "ablation) and the fixed PD on the other vehicles up to 1000")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"campaign folders and law-design.md (default {DEFAULT_OUT})")
    parser.add_argument("--docs", type=Path, default=DEFAULT_DOCS,
                        help="where law-design.md also goes (default: the source tree's docs/)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    add_run_timeout_argument(parser)
    parser.set_defaults(func=lambda args: 0 if run_law_design(
        tuple(args.law), args.select, args.report, args.out, args.workers, args.run_timeout,
        docs=args.docs) else 1)
