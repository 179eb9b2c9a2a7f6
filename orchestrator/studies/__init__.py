"""Thesis replication studies: `seasquirt study NAME|all [--out DIR] [--workers N]`.

Each study regenerates one experiment of Chapters 3 to 6 of Clauberg (1991): CSV data
(``OUT/<study>/``), PNG figures (``DOCS/figures/``) and a table of claims, measured
results and whether they hold; ``docs/replication.md`` gathers them all. Studies run in
separate processes (spawn), each loading its own FMUs.
"""

from __future__ import annotations

import concurrent.futures
import csv
import importlib
import multiprocessing
import os
import sys
import time as wallclock
from pathlib import Path

__all__ = ["STUDIES", "register", "run_studies", "run_study", "write_replication"]

# name -> (module, function); the order of docs/replication.md
STUDIES = {
    "response-bound": ("chapter3", "response_bound"),
    "pole-placement-step": ("chapter3", "pole_placement_step"),
    "identification-linear": ("identification", "identification_linear"),
    "identification-seasquirt": ("identification", "identification_seasquirt"),
    "fast-buoyancy-id": ("chapter4", "fast_buoyancy_id"),
    "controllers-converged": ("chapter4", "controllers_converged"),
    "controllers-noise": ("chapter4", "controllers_noise"),
    "disturbance-rejection": ("chapter4", "disturbance_rejection"),
    "initial-convergence": ("chapter4", "initial_convergence"),
    "tethered-comparison": ("tethered_comparison", "tethered_comparison"),
    "autonomous": ("autonomous", "autonomous"),
    "excitation-readapt": ("excitation_readapt", "excitation_readapt"),
    "safety-net-limits": ("safety_net_limits", "safety_net_limits"),
}
# Longest first, so two workers finish together.
_SCHEDULE = ("identification-seasquirt", "identification-linear", "controllers-noise",
             "safety-net-limits", "disturbance-rejection", "controllers-converged",
             "initial-convergence", "tethered-comparison", "fast-buoyancy-id",
             "excitation-readapt", "autonomous", "pole-placement-step", "response-bound")

SOURCE_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_DOCS = SOURCE_ROOT / "docs"
DEFAULT_OUT = Path("results") / "studies"


def _section_path(out: Path, name: str) -> Path:
    return out / name / f"{name}-section.md"


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _display(path: Path) -> str:
    """A path relative to the source tree when it lies inside it (stable in the docs)."""
    try:
        return str(Path(path).resolve().relative_to(SOURCE_ROOT))
    except ValueError:
        return str(path)


def _section_markdown(report, docs: Path, out: Path, number: int) -> str:
    lines = [f'<a id="{report.name}"></a>', "", f"## {number}. {report.name}: {report.title}",
             "", report.summary, "",
             "| claim (thesis) | where | measured here | holds | explanation |",
             "|---|---|---|---|---|"]
    for claim in report.claims:
        lines.append(f"| {_cell(claim.claim)} | {_cell(claim.where)} | "
                     f"{_cell(claim.measured_text())} | **{claim.holds}** | "
                     f"{_cell(claim.explanation)} |")
    lines.append("")
    numbers = {}
    for claim in report.claims:
        numbers.update(claim.values)
    if numbers:
        listing = ", ".join(f"{key} = {float(value):.6g}" for key, value in numbers.items())
        lines += [f"<details><summary>Numbers behind the table (<code>{report.name}-claims.csv"
                  f"</code>)</summary>", "", listing, "", "</details>", ""]
    for figure in report.figures:
        relative = os.path.relpath(figure, docs)
        lines.append(f"![{Path(figure).stem}]({relative})")
        lines.append("")
    data = ", ".join(f"`{Path(p).name}`" for p in report.data)
    lines.append(f"Data (in `{_display(out)}/{report.name}/`): {data}. Wall time "
                 f"{report.wall_time_s:.1f} s.")
    lines.append("")
    return "\n".join(lines)


def _write_claims_csv(report, path: Path) -> None:
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(["claim", "where", "holds", "measured", "key", "value"])
        for index, claim in enumerate(report.claims):
            for key, value in claim.values.items():
                writer.writerow([index, claim.where, claim.holds, claim.measured_text(), key,
                                 repr(float(value))])


def run_study(name: str, out: Path, docs: Path, fmu_dir=None, quick: bool = False):
    """Run one study in this process; write its data, figures, claims CSV and section."""
    from .common import StudyContext

    module_name, function_name = STUDIES[name]
    module = importlib.import_module(f"{__name__}.{module_name}")
    out, docs = Path(out), Path(docs)
    context = StudyContext(name, out / name, docs / "figures",
                           Path(fmu_dir) if fmu_dir else None, quick)
    context.data_dir.mkdir(parents=True, exist_ok=True)
    context.figure_dir.mkdir(parents=True, exist_ok=True)
    started = wallclock.perf_counter()
    report = getattr(module, function_name)(context)
    report.wall_time_s = wallclock.perf_counter() - started
    claims_path = context.data_dir / f"{name}-claims.csv"
    _write_claims_csv(report, claims_path)
    report.data = list(report.data) + [claims_path]
    number = list(STUDIES).index(name) + 1
    _section_path(out, name).write_text(_section_markdown(report, docs, out, number))
    return name, report.wall_time_s, [c.holds for c in report.claims]


def write_replication(out: Path, docs: Path, total_wall: float | None = None) -> Path:
    """Assemble docs/replication.md from every study section present in ``out``."""
    sections, counts = [], {}
    for name in STUDIES:
        path = _section_path(out, name)
        if path.exists():
            text = path.read_text()
            sections.append(text)
            for line in text.splitlines():
                for holds in ("yes", "no", "partly", "not run"):
                    if line.startswith("| ") and f"| **{holds}** |" in line:
                        counts[holds] = counts.get(holds, 0) + 1
        else:
            sections.append(f"## {name}\n\nNot run yet: `seasquirt study {name}`.\n")
    tally = ", ".join(f"{counts.get(k, 0)} {k}" for k in ("yes", "partly", "no", "not run"))
    header = [
        "# Thesis replication: Chapters 3 to 6 of Clauberg (1991)", "",
        "GENERATED by `seasquirt study all` (`make studies`); do not edit by hand. Each study "
        "writes its CSV data, its figures (`docs/figures/`) and the table below. A claim is "
        "worded as the thesis words it; *measured here* is formatted from the numbers in the "
        "study's `<study>-claims.csv`; *holds* is yes, partly or no, with the reason where the "
        "replication differs.", "",
        "Plant: the Chapter 3-4.1 studies run eq. 2.2.2 in-process (as the thesis's Matlab "
        "runs did); the Section 4.2 and Chapter 6 studies run the FMUs (six-dof plant with "
        "the autonomous scenario's calibration M_uw = 0.29, N_uv = -0.05, see "
        "fmus/plant/readme.md) through `run_scenario`.", "",
        f"Claims: {tally}." + (f" Wall time of the last `study all`: {total_wall:.0f} s."
                              if total_wall is not None else ""), "",
        "| # | study | thesis |", "|---|---|---|"]
    for number, name in enumerate(STUDIES, start=1):
        header.append(f"| {number} | [{name}](#{name}) | {STUDY_WHERE[name]} |")
    header.append("")
    path = Path(docs) / "replication.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(header) + "\n" + "\n".join(sections))
    return path


STUDY_WHERE = {
    "response-bound": "Section 3.2", "pole-placement-step": "Fig. 3.2",
    "identification-linear": "Fig. 4.1", "identification-seasquirt": "Fig. 4.2",
    "fast-buoyancy-id": "Figs. 4.3a, 4.3b", "controllers-converged": "Figs. 4.4, 4.5",
    "controllers-noise": "Figs. 4.6, 4.7", "disturbance-rejection": "Fig. 4.8",
    "initial-convergence": "Figs. 4.9, 4.10", "tethered-comparison": "Figs. 6.1-6.4",
    "autonomous": "Figs. 6.5-6.10", "excitation-readapt": "Figs. 6.11, 6.12",
    "safety-net-limits": "Fig. 6.13, Table 6.1",
}


def run_studies(names, out=DEFAULT_OUT, docs=DEFAULT_DOCS, workers=2, fmu_dir=None,
                quick=False, stream=sys.stderr):
    """Run studies in ``workers`` spawned processes with a progress line; write replication.md."""
    out, docs = Path(out).resolve(), Path(docs).resolve()
    names = [n for n in _SCHEDULE if n in names] + [n for n in names if n not in _SCHEDULE]
    started = wallclock.perf_counter()
    done, failures = 0, []
    print(f"running {len(names)} stud{'y' if len(names) == 1 else 'ies'} on "
          f"{max(1, min(workers, len(names)))} process(es); data in {out}", file=stream,
          flush=True)

    def report(name, seconds, holds):
        nonlocal done
        done += 1
        tally = " ".join(f"{h}:{holds.count(h)}" for h in ("yes", "partly", "no") if h in holds)
        print(f"[{done}/{len(names)}] {name} {seconds:.1f} s ({tally}); "
              f"{wallclock.perf_counter() - started:.0f} s elapsed", file=stream, flush=True)

    if workers <= 1 or len(names) == 1:
        for name in names:
            try:
                report(*run_study(name, out, docs, fmu_dir, quick))
            except Exception as error:  # reported and recorded below, like the pool's
                failures.append((name, error))
                print(f"study {name} FAILED: {error!r}", file=stream, flush=True)
    else:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = {pool.submit(run_study, name, out, docs, fmu_dir, quick): name
                       for name in names}
            for future in concurrent.futures.as_completed(futures):
                try:
                    report(*future.result())
                except Exception as error:  # a failed study must not lose the others
                    failures.append((futures[future], error))
                    print(f"study {futures[future]} FAILED: {error!r}", file=stream, flush=True)
    for name, error in failures:
        # never leave an earlier run's table standing for a study that failed now
        section = _section_path(out, name)
        section.parent.mkdir(parents=True, exist_ok=True)
        section.write_text(f'<a id="{name}"></a>\n\n## {name}\n\nFAILED in the last run: '
                           f"`{error!r}`\n")
    total = wallclock.perf_counter() - started
    path = write_replication(out, docs, total if set(names) == set(STUDIES) else None)
    print(f"wrote {path} ({total:.0f} s)", file=stream)
    return total, failures


def _cmd_study(args) -> int:
    names = list(STUDIES) if args.name == "all" else [args.name]
    _, failures = run_studies(names, out=args.out, docs=args.docs, workers=args.workers,
                              fmu_dir=args.fmu_dir, quick=args.quick)
    return 1 if failures else 0


def register(subparsers) -> None:
    """Add `seasquirt study NAME|all [--out DIR] [--workers N]`."""
    parser = subparsers.add_parser("study", help="regenerate a thesis experiment (or all)")
    parser.add_argument("name", choices=list(STUDIES) + ["all"], help="study name or 'all'")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"directory for the CSV data (default: {DEFAULT_OUT})")
    parser.add_argument("--docs", type=Path, default=DEFAULT_DOCS,
                        help="directory of replication.md and figures/ (default: the "
                             "source tree's docs/)")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                        help="processes (default 2)")
    parser.add_argument("--quick", action="store_true",
                        help="each study's short mode: a few tens of simulated seconds that "
                             "show it completes (a smoke test; the numbers mean nothing)")
    parser.set_defaults(func=_cmd_study)
