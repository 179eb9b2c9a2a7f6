"""Exports of a scenario for third-party hosts: SSP, OSP-IS and a closed-loop container FMU.

    seasquirt export ssp SCENARIO [--out PATH]         an .ssp (libcosim, fmpy's SSP runner)
    seasquirt export ssp SCENARIO --fmi 3              the same of the FMI 3.0 twins
    seasquirt export osp SCENARIO [--out DIR]          OspSystemStructure.xml + the FMUs (libcosim)
    seasquirt export container SCENARIO [--out PATH]   one FMU holding the closed loop

All three start from one :class:`~seasquirt.export_plan.ExportPlan`, the
scenario resolved against the built FMUs (:mod:`seasquirt.export_plan`); this
module is the command that builds the plan and hands it to the writer asked for.

Timing (docs/design.md): the discrete FMUs act when a sample instant k*T
falls in ``[t, t+h)`` of ``doStep(t, h)``, with a tolerance of 1e-6 T, so a host
may use any communication step h = T/k and may accumulate time in floating point.
SSP and OSP hosts (libcosim, fmpy) step every FMU with the previous step's
outputs (Jacobi): each connection is then one communication step late. The
container steps its FMUs in the scenario's Gauss-Seidel order.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

# The plan's names stay importable from here, where they were first defined.
from .export_plan import ExportPlan, PlannedConnection, Variable, build_plan, format_value
from .scenario import Scenario, load_scenario

__all__ = ["ExportPlan", "PlannedConnection", "Variable", "build_plan", "format_value",
           "cmd_export", "register"]


# -- command line --------------------------------------------------------------
def _scenario_from_args(args) -> Scenario:
    scenario = load_scenario(args.scenario)
    changes = {}
    if args.stop_time is not None:
        changes["stop_time"] = args.stop_time
    if args.communication_step is not None:
        changes["communication_step"] = args.communication_step
    return scenario.with_experiment(**changes) if changes else scenario


def cmd_export(args) -> int:
    scenario = _scenario_from_args(args)
    fmu_dir = args.fmu_dir
    if args.fmi == "3":
        if args.format != "ssp":
            print(f"seasquirt: error: --fmi 3 exports an SSP only: {args.format}'s host "
                  "(libcosim, fmpy's FMUContainer) loads FMI 2.0 FMUs", file=sys.stderr)
            return 2
        from .build import ensure_built
        fmu_dir = ensure_built(fmu_dir, fmi3=True)
    plan = build_plan(scenario, fmu_dir)
    for connection in plan.left_out:
        print(f"seasquirt: warning: {connection.source} -> {connection.target} of "
              f"{connection.origin} is left out: {connection.target_component}'s FMU has no "
              f"input {connection.target_variable!r}", file=sys.stderr)
    if args.format == "ssp":
        from .ssp import write_ssp
        out = Path(args.out) if args.out else Path(f"{scenario.name}.ssp")
        written = write_ssp(plan, out)
    elif args.format == "osp":
        from .osp import write_osp
        out = Path(args.out) if args.out else Path(f"{scenario.name}-osp")
        written = write_osp(plan, out)
    else:
        from .container import write_container
        out = Path(args.out) if args.out else Path(f"{scenario.name}-container.fmu")
        written = write_container(plan, out)
    print(f"wrote {args.format}: {written}")
    return 0


def register(subparsers) -> None:
    """Add ``seasquirt export ssp|osp|container SCENARIO [--out PATH]``."""
    parser = subparsers.add_parser(
        "export", help="export a scenario as SSP, OSP-IS or a closed-loop container FMU",
        description=__doc__.split("\n\n")[1],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("format", choices=("ssp", "osp", "container"))
    parser.add_argument("scenario", help="built-in scenario name or TOML file")
    parser.add_argument("--out", help="output path (.ssp file, OSP directory or .fmu file)")
    parser.add_argument("--stop-time", type=float, help="override the stop time [s]")
    parser.add_argument("--communication-step", type=float,
                        help="host communication step h = T/k [s] (default: the scenario's)")
    parser.add_argument("--fmi", choices=("2", "3"), default="2",
                        help="FMI generation of the FMUs named by model name (3: the FMI 3.0 "
                             "twins, build/fmus3; SSP only)")
    parser.set_defaults(func=cmd_export)


if __name__ == "__main__":  # pragma: no cover - convenience
    from .cli import main
    sys.exit(main(["export", *sys.argv[1:]]))
