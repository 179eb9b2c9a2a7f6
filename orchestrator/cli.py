"""``seasquirt``: a thin command line over the importable orchestrator.

    seasquirt run [SCENARIO] [--out DIR] [--seed N] [--set comp.param=value ...]
    seasquirt scenarios
    seasquirt fmus
    seasquirt plot RESULT.csv [--out PNG]
    seasquirt build [--check] [--force] [--only MODEL] [--dest DIR]
    seasquirt study | export | campaign | learning | beyond ...
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import build, campaign, check, export, grade, studies, template
from .studies import beyond, law_design, learning
from .master import SimulationError, default_fmu_dir
from .scenario import ScenarioError, apply_overrides, format_builtin_scenarios, load_scenario

__all__ = ["main", "build_parser", "COMMANDS", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = "autonomous"
# Every sub-command, in the order of `seasquirt --help`.
COMMANDS = ("run", "scenarios", "fmus", "plot", "check", "new", "build", "study", "export",
            "campaign", "learning", "beyond", "grade", "law-design")


def cmd_run(args) -> int:
    from .run import format_summary, progress_printer, run_scenario

    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = apply_overrides(scenario, args.set)
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.stop_time is not None:
        changes["stop_time"] = args.stop_time
    if args.mode is not None:
        changes["mode"] = args.mode
    if changes:
        scenario = scenario.with_experiment(**changes)
    out_dir = Path(args.out) if args.out else Path("results") / scenario.name
    fmu_dir = args.fmu_dir
    if args.fmi == "3":  # the twins beside the FMI 2.0 folder, built when missing
        fmu_dir = build.ensure_built(fmu_dir, fmi3=True)
    print(f"running {scenario.name} ({scenario.source})", file=sys.stderr)
    from .checkpoint import CheckpointError

    try:
        output = run_scenario(scenario, out_dir=out_dir, fmu_dir=fmu_dir,
                              progress=None if args.quiet else progress_printer(),
                              echo_log=args.verbose, plot=not args.no_plot,
                              checkpoint_every=args.checkpoint_every,
                              checkpoint_path=args.checkpoint, resume_from=args.resume,
                              strict=args.strict)
    except CheckpointError as error:
        print(f"seasquirt: error: {error}", file=sys.stderr)
        return 2
    print(format_summary(output.summary))
    for kind, path in output.files.items():
        print(f"wrote {kind}: {path}")
    for warning in output.summary["warnings"]:
        print(f"seasquirt: warning: {warning}", file=sys.stderr)
    if output.error:
        reason = output.failure.brief if output.failure is not None else output.error
        print(f"seasquirt: run stopped after {output.summary['steps_completed']} of "
              f"{output.summary['steps_planned']} steps: {reason}", file=sys.stderr)
    return 1 if output.error else 0


def cmd_scenarios(args) -> int:
    print(format_builtin_scenarios())
    return 0


def cmd_fmus(args) -> int:
    paths = build.built_paths(Path(args.fmu_dir or default_fmu_dir()))
    if not paths:
        return 1
    print(build.describe_fmus(paths))
    return 0


def cmd_plot(args) -> int:
    from .plot import plot_result
    from .results import read_csv

    result = read_csv(args.result)
    out = Path(args.out) if args.out else Path(args.result).with_suffix(".png")
    plot_result(result, out, title=Path(args.result).stem)
    print(f"wrote png: {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="seasquirt", description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="directory of built FMUs (default: $SEASQUIRT_FMU_DIR, build/fmus of "
                             "a source checkout, or a per-user cache where they are built on "
                             "first use)")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario and write CSV, JSON summary, log and PNG")
    run.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                     help=f"built-in scenario name or TOML file (default: {DEFAULT_SCENARIO})")
    run.add_argument("--out", help="output directory (default: results/<scenario>)")
    run.add_argument("--seed", type=int, help="override the scenario seed")
    run.add_argument("--stop-time", type=float, help="override the stop time [s]")
    run.add_argument("--mode", choices=("gauss-seidel", "jacobi"), help="master algorithm")
    run.add_argument("--fmi", choices=("2", "3"), default="2",
                     help="FMI generation of the FMUs named by model name: 3 takes the FMI 3.0 "
                          "twins from the folder beside the FMI 2.0 one (build/fmus3); an FMU "
                          "given by path runs as the generation it is")
    run.add_argument("--set", action="append", metavar="COMPONENT.PARAMETER=VALUE",
                     help="override a component parameter (repeatable)")
    run.add_argument("--no-plot", action="store_true", help="skip the PNG")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--verbose", action="store_true", help="echo FMU warnings and errors")
    run.add_argument("--strict", action="store_true",
                     help="an input a connection would feed but the FMU lacks (a contract "
                          "input of a wildcard, an inherited connection's) is an error before "
                          "the first step, not a warning")
    run.add_argument("--checkpoint-every", type=int, metavar="N",
                     help="write the full state (every FMU's fmi2FMUstate, rows so far) "
                          "atomically every N steps")
    run.add_argument("--checkpoint", type=Path, metavar="FILE",
                     help="checkpoint file (default: OUT/<scenario>.checkpoint)")
    run.add_argument("--resume", type=Path, metavar="FILE",
                     help="continue from a checkpoint of this same scenario; the result is "
                          "bit-identical to the uninterrupted run")
    run.set_defaults(func=cmd_run)

    scenarios = sub.add_parser("scenarios", help="list the built-in scenarios")
    scenarios.set_defaults(func=cmd_scenarios)

    fmus = sub.add_parser("fmus", help="list the built FMUs with their ports and units")
    fmus.set_defaults(func=cmd_fmus)

    plot = sub.add_parser("plot", help="plot a result CSV to PNG")
    plot.add_argument("result", help="result CSV written by `seasquirt run`")
    plot.add_argument("--out", help="PNG path (default: next to the CSV)")
    plot.set_defaults(func=cmd_plot)

    # The larger commands live in their own modules, each with register(subparsers),
    # named here one by one, never discovered: a module that is missing or renamed
    # fails at import, loudly, instead of its command quietly leaving the CLI.
    check.register(sub)
    template.register(sub)
    build.register(sub)
    studies.register(sub)
    export.register(sub)
    campaign.register(sub)
    learning.register(sub)
    beyond.register(sub)
    grade.register(sub)
    law_design.register(sub)
    return parser


# Third-party modules of the optional extras -> the extra that installs them.
OPTIONAL_EXTRAS = {"fmu_manipulation_toolbox": "hosts", "libcosimpy": "hosts", "ecospy": "hosts",
                   "dask": "campaign", "distributed": "campaign"}


def missing_extra(error: ModuleNotFoundError) -> str | None:
    """The pip command that installs the optional extra ``error``'s module belongs to."""
    extra = OPTIONAL_EXTRAS.get((error.name or "").split(".")[0])
    return None if extra is None else f"pip install 'seasquirt-fmi[{extra}]'"


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ModuleNotFoundError as error:
        command = missing_extra(error)
        if command is None:
            raise
        print(f"seasquirt: error: `seasquirt {args.command}` needs the Python package "
              f"{error.name.split('.')[0]!r} of an optional extra: {command}", file=sys.stderr)
        return 2
    except (ScenarioError, SimulationError, KeyError, FileNotFoundError) as error:
        message = error.args[0] if isinstance(error, KeyError) and error.args else error
        if isinstance(error, SimulationError):  # before the first step: a rejected parameter
            message = error.brief
        print(f"seasquirt: error: {message}", file=sys.stderr)
        return 2


def entry() -> None:
    """Console-script entry point: run :func:`main`, then leave without finalization.

    FMUs built with pythonfmu 0.7's binary (the fallback where seasquirt's
    runtime cannot be compiled) occasionally corrupt the heap while the
    interpreter finalizes after they have run (glibc's "corrupted
    double-linked list", seen a handful of times in hundreds of runs, always
    after every result was written). The command has flushed and closed its
    files by then, so it ends with ``os._exit`` and its own exit code instead of
    letting an upstream teardown bug turn a good run into an abort. (With the
    runtime a normal exit is safe: docs/hosts.md.)
    """
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    entry()
