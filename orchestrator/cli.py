"""``seasquirt``: a thin command line over the importable orchestrator.

    seasquirt run [SCENARIO] [--out DIR] [--seed N] [--set comp.param=value ...]
    seasquirt scenarios
    seasquirt fmus
    seasquirt plot RESULT.csv [--out PNG]
    seasquirt build [--check] [--force] [--only MODEL] [--dest DIR]
    seasquirt study | export | campaign ...
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .master import SimulationError, default_fmu_dir
from .scenario import ScenarioError, apply_overrides, builtin_scenarios, load_scenario

__all__ = ["main", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = "autonomous"


def _progress_printer(stream=None):
    """Progress per tenth of the run: one line rewritten on a terminal, else a line each."""
    stream = stream or sys.stderr
    terminal = stream.isatty()
    last = [-1]

    def progress(done, total):
        percent = done * 100 // total
        if percent != last[0] and (percent % 10 == 0 or done == total):
            last[0] = percent
            text = f"  {percent:3d}% ({done}/{total} steps)"
            if terminal:
                print(f"\r{text}", end="" if done < total else "\n", file=stream, flush=True)
            else:
                print(text, file=stream, flush=True)
    return progress


def _format_summary(summary: dict) -> str:
    lines = [f"scenario {summary['scenario']}: {summary['steps_completed']} of "
             f"{summary['steps_planned']} steps, seed {summary['seed']}, {summary['mode']}, "
             f"{summary['wall_time_s']:.2f} s wall"
             + (f" ({summary['real_time_factor']:.0f}x real time)"
                if summary.get("real_time_factor") else "")]
    channels = summary.get("metrics", {}).get("channels", {})
    for channel, steps in channels.items():
        if not steps:
            continue
        lines.append(f"\n{channel}: {len(steps)} command step(s)")
        lines.append(f"  {'t [s]':>7} {'from':>8} {'to':>8} {'settle [s]':>10} {'over [%]':>9} "
                     f"{'ss err':>8} {'IAE':>8} {'track/step':>10} {'out var':>9} "
                     f"{'thr var':>9} {'thr mean':>9}")
        for s in steps:
            settle = "never" if s["settling_time"] is None else f"{s['settling_time']:.1f}"
            tracking = ("-" if s.get("tracking_iae") is None
                        else f"{s['tracking_iae'] / abs(s['size']):.3f}")
            lines.append(f"  {s['start']:7.1f} {s['initial']:8.2f} {s['target']:8.2f} "
                         f"{settle:>10} {s['overshoot_percent']:9.1f} "
                         f"{s['steady_state_error']:8.3f} {s['iae']:8.2f} {tracking:>10} "
                         f"{s['output_variance']:9.4f} {s['control_variance']:9.4f} "
                         f"{s['control_mean']:9.3f}")
        if len(steps) > 1 and steps[0].get("tracking_iae") is not None:
            first, last = (steps[k]["tracking_iae"] / abs(steps[k]["size"]) for k in (0, -1))
            lines.append(f"  tracking of the reference model, IAE per unit step: first "
                         f"{first:.3f}, last {last:.3f} ({(1 - last / first) * 100:.0f}% better)")
    for estimator, entry in summary.get("metrics", {}).get("supervisors", {}).items():
        shares = ", ".join(f"{k.replace('_share', '')} {v * 100:.0f}%"
                           for k, v in entry.items() if k.endswith("_share"))
        parameters = ", ".join(f"{k} = {v:.4g}" for k, v in entry["final_parameters"].items())
        lines.append(f"\n{estimator}: FBI events {entry['buoyancy_identifications']}; {shares}")
        lines.append(f"  final estimates: {parameters}")
    coupling = summary.get("metrics", {}).get("turn_coupling", [])
    if coupling:
        lines.append("\ndepth excursion during turns (Fig. 6.8; + = deeper), 15 s after each "
                     "heading step, against the 10 s before:")
        for turn in coupling:
            lines.append(f"  t {turn['time']:6.1f} s, turn {turn['heading_step']:+6.1f} deg: "
                         f"{turn['depth_excursion']:+.3f} ft (before: {turn['baseline']:.3f} ft)")
    counts = summary.get("log_counts", {})
    if any(k != "OK" for k in counts):
        lines.append(f"\nFMU log: {counts}")
    if summary.get("error"):
        lines.append(f"\nERROR: {summary['error']}")
    return "\n".join(lines)


def cmd_run(args) -> int:
    from .run import run_scenario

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
    print(f"running {scenario.name} ({scenario.source})", file=sys.stderr)
    from .checkpoint import CheckpointError

    try:
        output = run_scenario(scenario, out_dir=out_dir, fmu_dir=args.fmu_dir,
                              progress=None if args.quiet else _progress_printer(),
                              echo_log=args.verbose, plot=not args.no_plot,
                              checkpoint_every=args.checkpoint_every,
                              checkpoint_path=args.checkpoint, resume_from=args.resume)
    except CheckpointError as error:
        print(f"seasquirt: error: {error}", file=sys.stderr)
        return 2
    print(_format_summary(output.summary))
    for kind, path in output.files.items():
        print(f"wrote {kind}: {path}")
    if output.error:
        reason = output.failure.brief if output.failure is not None else output.error
        print(f"seasquirt: run stopped after {output.summary['steps_completed']} of "
              f"{output.summary['steps_planned']} steps: {reason}", file=sys.stderr)
    return 1 if output.error else 0


def cmd_scenarios(args) -> int:
    for name, path in sorted(builtin_scenarios().items()):
        try:
            scenario = load_scenario(name)
            description = scenario.description
        except ScenarioError as error:
            description = f"(invalid: {error})"
        print(f"{name:28s} {description}")
    return 0


def cmd_fmus(args) -> int:
    from fmpy import read_model_description

    from .build import built_paths

    fmu_dir = Path(args.fmu_dir or default_fmu_dir())
    paths = built_paths(fmu_dir)
    if not paths:
        return 1
    for path in paths:
        description = read_model_description(str(path))
        print(f"{description.modelName}  ({path})")
        if description.description:
            print(f"  {description.description}")
        for causality in ("parameter", "input", "output"):
            variables = [v for v in description.modelVariables if v.causality == causality]
            if not variables:
                continue
            print(f"  {causality}s:")
            for v in variables:
                unit = f" [{v.unit}]" if v.unit else ""
                start = f" = {v.start}" if v.start is not None and causality == "parameter" else ""
                print(f"    {v.name}{unit} ({v.type}){start}")
        print()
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
    run.add_argument("--set", action="append", metavar="COMPONENT.PARAMETER=VALUE",
                     help="override a component parameter (repeatable)")
    run.add_argument("--no-plot", action="store_true", help="skip the PNG")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--verbose", action="store_true", help="echo FMU warnings and errors")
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

    # Larger commands live in their own modules, each with register(subparsers).
    from . import build, campaign, export, learning, studies

    for module in (build, studies, export, campaign, learning):
        module.register(sub)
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
