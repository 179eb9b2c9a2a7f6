"""``seasquirt grade``: a controller FMU on the learning study's vehicles, beside the built-in laws.

    seasquirt grade FMU --channel depth|heading [--profile SCENARIO] [--runs N] [--workers W]
                    [--out DIR] [--run-timeout S] [--learning-out DIR] [--scheduler ADDRESS]
                    [--stop-time S] [--quiet]

The FMU flies in place of the channel's controller (``controller_depth`` or
``controller_heading``) of ``autonomous`` or the profile, everything else as
there (``DIR/scenario.toml``, :mod:`seasquirt.grade_fmu`), on

* the learning study's vehicles: the first N draws of the ``learning-pp``
  campaign, a campaign built in memory from it (``DIR/vehicles/``), and
* the nominal vehicle at seeds 1-5 (``DIR/nominal/``),

and beside it the learning study's rows PP, LQG, SM and baseline (the thesis's
loop) on the same vehicles: their campaigns in ``--learning-out``
(``results/learning/<spec>/``, where ``seasquirt learning`` keeps them), of
which the runs already there are reused and the missing ones flown there (so
a later ``seasquirt learning`` reuses them too), and their nominal missions in
``<spec>-nominal/`` beside them. Every table resumes: a grade run again flies
only what is missing. It writes ``DIR/grade.md``, ``DIR/grade.json`` and
``DIR/nominal-seed1.png`` (:mod:`seasquirt.grade_report`).

Each run has a wall-clock limit (``--run-timeout``, :mod:`seasquirt.campaign.isolation`):
a controller that hangs in ``doStep`` costs its runs that long each, is recorded
as failed, and the grade goes on.
"""

from __future__ import annotations

import shlex
import sys
from collections import Counter
from pathlib import Path

from .campaign.child import call_target
from .campaign.command import add_run_timeout_argument
from .campaign.isolation import (DEFAULT_RUN_TIMEOUT, RunnerDied, RunnerError, RunnerProcess,
                                 RunTimeout, timeout_message)
from .campaign.plan import plan_runs
from .campaign.report import HASH_PREFIX
from .campaign.runner import ROWS_FILE, read_rows, run_campaign, start_client
from .campaign.spec import CampaignSpec, campaign_from_data
from .grade_fmu import (CHANNELS, DEFAULT_PROFILE, GradeError, UserFmu, controller_component,
                        read_user_fmu, unset_parameters, write_grade_scenario)
from .grade_report import (FIGURE_FILE, JSON_FILE, REPORT_FILE, TRACE_COLUMNS, GradeRow,
                           counts, plot_nominal, write_grade_json, write_grade_md)
from .studies.learning import DEFAULT_OUT as LEARNING_OUT
from .studies.learning import ROWS, learning_spec
from .studies.learning_report import row_summary
from .scenario import load_scenario

__all__ = ["run_grade", "fly_trace", "vehicle_spec", "nominal_spec", "builtin_rows",
           "NOMINAL_SEEDS", "VEHICLE_SPEC", "DEFAULT_RUNS", "DEFAULT_OUT_ROOT", "register"]

VEHICLE_SPEC = "learning-pp"  # the learning study's vehicles: the draws of this campaign
BUILTIN_LABELS = ("PP", "LQG", "SM", "baseline")  # rows of learning.ROWS beside the user's
NOMINAL_SEEDS = (1, 2, 3, 4, 5)
# The vehicles per row by default: the size docs/learning.md is written at. The
# user's row costs about N + 5 runs of a few seconds each per worker.
DEFAULT_RUNS = 60
DEFAULT_OUT_ROOT = Path("results") / "grade"
VEHICLES_DIR, NOMINAL_DIR = "vehicles", "nominal"
TRACE_SEED = 1  # the nominal seed of the figure


def builtin_rows() -> tuple:
    """(label, campaign spec) of the learning study's rows a grade sets beside the user's."""
    return tuple((label, name) for label, name in ROWS if label in BUILTIN_LABELS)


def vehicle_spec(scenario_path: Path, fmu: UserFmu, component: str, profile: str,
                 stop_time: float | None = None) -> CampaignSpec:
    """The user's row on the learning vehicles: ``learning-pp`` with the grade's scenario.

    Its description names the FMU's hash and the profile, so the plan's
    fingerprint (and a resumed table) belongs to this build on this profile.
    """
    base = learning_spec(VEHICLE_SPEC, stop_time)
    data = dict(base.raw, name=f"grade-{fmu.name}", scenario=str(scenario_path),
                description=f"{VEHICLE_SPEC}'s vehicles with {fmu.name} (SHA-256 "
                            f"{fmu.sha256}) as {component} of {profile}")
    return campaign_from_data(data, str(Path(scenario_path).parent / VEHICLES_DIR),
                              Path(scenario_path).parent)


def nominal_spec(base: CampaignSpec, stop_time: float | None = None) -> CampaignSpec:
    """``base``'s scenario (and ``[fixed]`` values) on its nominal vehicle, one run per seed.

    A grid over ``experiment.seed`` = :data:`NOMINAL_SEEDS`, at the scenario's own
    stop time unless ``stop_time`` [s] replaces it (a smoke test).
    """
    data = {"name": f"{base.name}-nominal",
            "description": f"{base.name}'s scenario on its nominal vehicle, seeds "
                           f"{NOMINAL_SEEDS[0]}-{NOMINAL_SEEDS[-1]}",
            "scenario": base.scenario, "method": "grid",
            "parameters": {"experiment.seed": {"values": list(NOMINAL_SEEDS)}}}
    if base.fixed:
        data["fixed"] = dict(base.fixed)
    if stop_time is not None:
        data["stop_time"] = float(stop_time)
    return campaign_from_data(data, base.source, Path(base.source).resolve().parent)


def first_rows(path: Path, count: int) -> list:
    """The rows of runs 0 .. count - 1 in a campaign table, in run order."""
    rows = [r for r in read_rows(path) if r.get("run", "").isdigit() and int(r["run"]) < count]
    return sorted(rows, key=lambda r: int(r["run"]))


class _Flights:
    """The campaigns of one grade: one dask client (started when first needed), the options."""

    def __init__(self, *, client, workers, fmu_dir, run_timeout, progress, stream):
        self.client, self.own_cluster = client, None
        self.workers, self.fmu_dir, self.run_timeout = workers, fmu_dir, run_timeout
        self.progress, self.stream = progress, stream

    def rows(self, label: str, spec: CampaignSpec, directory: Path, count: int) -> list:
        """Resume ``spec`` in ``directory`` up to its first ``count`` runs; return their rows."""
        path = Path(directory) / ROWS_FILE
        missing = count - len(first_rows(path, count))
        print(f"grade {label} ({spec.name}): {count - missing} of {count} run(s) done, "
              f"{missing} to run", file=self.stream, flush=True)
        if missing > 0:
            if self.client is None:
                self.client, self.own_cluster = start_client(None, self.workers)
            report = run_campaign(spec, directory, client=self.client, resume=True,
                                  limit=missing, fmu_dir=self.fmu_dir, progress=self.progress,
                                  plot=False, run_timeout=self.run_timeout)
            if report.get("interrupted"):
                raise KeyboardInterrupt
        return first_rows(path, count)

    def close(self):
        if self.own_cluster is not None:
            self.client.close()
            self.own_cluster.close()


def _grade_row(flights: _Flights, label: str, spec: CampaignSpec, directories: tuple,
               count: int, component: str, *, stop_time: float | None,
               yours: bool = False) -> GradeRow:
    """Fly (or resume) one row's vehicles and nominal missions; summarize both."""
    nominal = nominal_spec(spec, stop_time)
    vehicle_rows = flights.rows(label, spec, directories[0], count)
    nominal_rows = flights.rows(label, nominal, directories[1], len(NOMINAL_SEEDS))
    every = vehicle_rows + nominal_rows
    hashes = sorted({r.get(f"{HASH_PREFIX}{component}", "") for r in every} - {""})
    return GradeRow(
        label=label, spec=spec.name, scenario=spec.scenario, fmu_sha256=",".join(hashes),
        vehicles=row_summary(label, spec.name, vehicle_rows,
                             draws={run["run"]: run["values"] for run in plan_runs(spec)}),
        nominal=row_summary(label, nominal.name, nominal_rows),
        # by the error's first line: the FMU's logged reasons after it name run-specific values
        errors=Counter(r["error"].splitlines()[0] for r in every if r.get("error")),
        yours=yours)


def fly_trace(scenario: str, seed: int, stop_time: float | None = None,
              fmu_dir: str | None = None) -> dict:
    """One nominal mission of ``scenario`` at ``seed``: the figure's columns, with ``time``.

    A run that stopped early gives its rows so far and ``error``.
    """
    from .run import run_scenario

    flown = load_scenario(scenario).with_experiment(
        seed=int(seed), **({} if stop_time is None else {"stop_time": float(stop_time)}))
    output = run_scenario(flown, out_dir=None, fmu_dir=Path(fmu_dir) if fmu_dir else None,
                          plot=False)
    trace = {"time": output.result.time}
    trace.update({c: output.result[c] for c in TRACE_COLUMNS if c in output.result})
    if output.error:
        trace["error"] = output.error
    return trace


def _call(target: str, arguments: tuple, run_timeout: float):
    """``target(*arguments)`` under the run time limit: in a child, or here if there is none."""
    if not run_timeout:
        return call_target(target, arguments)
    runner = RunnerProcess()
    try:
        return runner.call(target, arguments, run_timeout)
    finally:
        runner.close()


def _traces(rows: list, stop_time, fmu_dir, run_timeout) -> dict:
    """Nominal seed 1 flown by the user's row and by PP: {label: trace or error text}."""
    traces = {}
    for row in rows:
        if not (row.yours or row.label == "PP"):
            continue
        try:
            traces[row.label] = _call("seasquirt.grade:fly_trace",
                                      (row.scenario, TRACE_SEED, stop_time, fmu_dir),
                                      run_timeout)
        except RunTimeout:
            traces[row.label] = timeout_message(run_timeout)
        except (RunnerDied, RunnerError) as failure:
            traces[row.label] = str(failure)
    return traces


def _regenerate_command(fmu: UserFmu, channel: str, *, profile, runs, out, learning_out,
                        run_timeout, stop_time) -> str:
    """The ``seasquirt grade`` command line that resumes or refreshes this grade."""
    words = ["seasquirt", "grade", str(fmu.path), "--channel", channel]
    if profile != DEFAULT_PROFILE:
        words += ["--profile", str(profile)]
    words += ["--runs", str(runs), "--out", str(out)]
    if Path(learning_out) != LEARNING_OUT:
        words += ["--learning-out", str(learning_out)]
    if run_timeout != DEFAULT_RUN_TIMEOUT:
        words += ["--run-timeout", f"{run_timeout:g}"]
    if stop_time is not None:
        words += ["--stop-time", f"{stop_time:g}"]
    return shlex.join(words)


def _check_flyable(fmu: UserFmu, scenario_path: Path, component: str, channel: str, *,
                   profile: str, fmu_dir, run_timeout: float) -> None:
    """Load the grade's scenario once; a scenario the FMU cannot fly is one GradeError."""
    try:
        error = _call("seasquirt.grade_fmu:dry_load",
                      (str(scenario_path), str(fmu_dir) if fmu_dir else None), run_timeout)
    except RunTimeout:
        error = f"loading its FMUs took longer than the run time limit, {run_timeout:g} s"
    except (RunnerDied, RunnerError) as failure:
        error = str(failure)
    if error:
        raise GradeError(f"{fmu.path.name} cannot fly {component} of {profile}: "
                         f"{error.splitlines()[0]} (`seasquirt check {fmu.path} --role "
                         f"controller --channel {channel}` lists what it lacks)")


def run_grade(fmu, channel: str, *, profile: str = DEFAULT_PROFILE, runs: int = DEFAULT_RUNS,
              out: Path | None = None, workers: int = 2, client=None,
              learning_out: Path = LEARNING_OUT, run_timeout: float = DEFAULT_RUN_TIMEOUT,
              stop_time: float | None = None, fmu_dir: Path | None = None,
              progress: bool = True, stream=None) -> dict:
    """Grade ``fmu`` as the ``channel`` controller; write grade.md, grade.json and the figure.

    Parameters
    ----------
    fmu : path-like
        The FMI 2.0 co-simulation controller FMU.
    channel : str
        "depth" or "heading": the controller it replaces.
    profile : str
        Built-in scenario or TOML file the FMU flies in (default ``autonomous``).
    runs : int
        Vehicles: the first ``runs`` draws of ``learning-pp`` (1 to 1000).
    out : Path, optional
        The grade's folder (default ``results/grade/<modelName>``).
    workers : int
        Worker processes of the local cluster (when ``client`` is None).
    client : dask.distributed.Client, optional
        An existing client.
    learning_out : Path
        The learning study's campaign folders, reused and extended.
    run_timeout : float
        [s] Wall-clock limit of each run; 0 for none (then no child processes).
    stop_time : float, optional
        [s] Replace every stop time (a smoke test: a new plan, use other folders).
    fmu_dir : Path, optional
        Where the built-in FMUs are looked up.
    progress : bool
        Show each campaign's progress bar.
    stream : file, optional
        Where the per-campaign lines go (default: sys.stderr).

    Returns
    -------
    dict
        ``json``, ``md`` and ``figure`` (paths; ``figure`` None if neither trace
        flew) and ``rows`` (:class:`~seasquirt.grade_report.GradeRow`, the user's first).
    """
    stream = stream or sys.stderr
    user = read_user_fmu(fmu)
    component = controller_component(channel)
    base = learning_spec(VEHICLE_SPEC, stop_time)
    if not isinstance(runs, int) or not 1 <= runs <= base.runs:
        raise GradeError(f"--runs {runs!r} must be an integer from 1 to {base.runs} "
                         f"({VEHICLE_SPEC} has {base.runs} vehicles)")
    out = Path(out) if out is not None else DEFAULT_OUT_ROOT / user.name
    learning_out = Path(learning_out)
    started = any((out / d / ROWS_FILE).exists() for d in (VEHICLES_DIR, NOMINAL_DIR))
    scenario_path = write_grade_scenario(out, user, channel, profile, started)
    yours = vehicle_spec(scenario_path.resolve(), user, component, profile, stop_time)
    _check_flyable(user, scenario_path, component, channel, profile=profile, fmu_dir=fmu_dir,
                   run_timeout=run_timeout)
    flights = _Flights(client=client, workers=workers, fmu_dir=fmu_dir, run_timeout=run_timeout,
                       progress=progress, stream=stream)
    try:
        rows = [_grade_row(flights, user.name, yours, (out / VEHICLES_DIR, out / NOMINAL_DIR),
                           runs, component, stop_time=stop_time, yours=True)]
        for label, name in builtin_rows():
            spec = learning_spec(name, stop_time)
            rows.append(_grade_row(flights, label, spec,
                                   (learning_out / name, learning_out / f"{name}-nominal"),
                                   runs, component, stop_time=stop_time))
    finally:
        flights.close()
    traces = _traces(rows, stop_time, fmu_dir, run_timeout)
    figure = (plot_nominal(traces, out / FIGURE_FILE, channel, TRACE_SEED)
              if any(not isinstance(t, str) for t in traces.values()) else None)
    header = {"fmu": str(user.path), "fmu_name": user.name, "fmu_sha256": user.sha256,
              "channel": channel, "component": component, "profile": profile,
              "scenario": str(scenario_path.resolve()),
              "unset": unset_parameters(load_scenario(profile), component, user),
              "vehicle_spec": VEHICLE_SPEC, "vehicles": runs,
              "nominal_seeds": list(NOMINAL_SEEDS), "stop_time": stop_time,
              "run_timeout": run_timeout, "learning_out": str(learning_out),
              "command": _regenerate_command(user, channel, profile=profile, runs=runs, out=out,
                                             learning_out=learning_out,
                                             run_timeout=run_timeout, stop_time=stop_time)}
    json_path = write_grade_json(out / JSON_FILE, header, rows)
    md_path = write_grade_md(out / REPORT_FILE, rows, header=header, figure=figure)
    return {"json": json_path, "md": md_path, "figure": figure, "rows": rows}


# -- command line ------------------------------------------------------------------
def _summary_line(row: GradeRow) -> str:
    vehicles, nominal = counts(row.vehicles), counts(row.nominal)
    every = vehicles["vehicles_every_depth_step"]
    return (f"{row.label:>12s}: depth steps in spec {vehicles['depth_steps_in_spec']}/"
            f"{vehicles['depth_steps']}, heading {vehicles['heading_steps_in_spec']}/"
            f"{vehicles['heading_steps']}, vehicles on every depth step "
            f"{'-' if every is None else every}/{vehicles['runs']}, failed "
            f"{vehicles['failed_runs']}; nominal depth {nominal['depth_steps_in_spec']}/"
            f"{nominal['depth_steps']}, heading {nominal['heading_steps_in_spec']}/"
            f"{nominal['heading_steps']}, failed {nominal['failed_runs']}")


def _cmd_grade(args) -> int:
    client = None
    if args.scheduler:
        client, _ = start_client(args.scheduler)
    try:
        report = run_grade(args.fmu, args.channel, profile=args.profile, runs=args.runs,
                           out=args.out, workers=args.workers, client=client,
                           learning_out=args.learning_out, run_timeout=args.run_timeout,
                           stop_time=args.stop_time, fmu_dir=args.fmu_dir,
                           progress=not args.quiet)
    except KeyboardInterrupt:
        print("seasquirt: grade interrupted; run the same command again to resume it",
              file=sys.stderr)
        return 1
    finally:
        if client is not None:
            client.close()
    for row in report["rows"]:
        print(_summary_line(row))
    for kind, path in (("md", report["md"]), ("json", report["json"]),
                       ("png", report["figure"])):
        if path is not None:
            print(f"wrote {kind}: {path}")
    return 0


def register(subparsers) -> None:
    """Add ``seasquirt grade`` to the CLI."""
    parser = subparsers.add_parser(
        "grade", help="fly your controller FMU on the learning study's vehicles and the nominal "
                      "missions, judged beside PP, LQG, SM and the thesis's loop",
        description="Fly a controller FMU in place of the channel's controller on the first N "
                    f"vehicles of {VEHICLE_SPEC} and the nominal missions (seeds "
                    f"{NOMINAL_SEEDS[0]}-{NOMINAL_SEEDS[-1]}), judged as docs/learning.md "
                    "judges, beside the rows " + ", ".join(BUILTIN_LABELS) + "; write "
                    f"DIR/{REPORT_FILE}, DIR/{JSON_FILE} and DIR/{FIGURE_FILE}. Resumes.")
    parser.add_argument("fmu", help="the controller: an FMI 2.0 co-simulation .fmu")
    parser.add_argument("--channel", required=True, choices=CHANNELS,
                        help="the controller it replaces: controller_depth or controller_heading")
    parser.add_argument("--profile", default=DEFAULT_PROFILE, metavar="SCENARIO",
                        help="built-in scenario or TOML file it flies in, everything but the "
                             f"controller as there (default {DEFAULT_PROFILE}); the built-in "
                             "rows fly their own scenarios")
    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS, metavar="N",
                        help=f"vehicles: the first N draws of {VEHICLE_SPEC} (default "
                             f"{DEFAULT_RUNS}, the size docs/learning.md is written at; up to "
                             "1000)")
    parser.add_argument("--workers", type=int, default=2, metavar="W",
                        help="worker processes of the local cluster (default 2)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help=f"the grade's folder (default {DEFAULT_OUT_ROOT}/<modelName>)")
    add_run_timeout_argument(parser)
    parser.add_argument("--learning-out", type=Path, default=LEARNING_OUT, metavar="DIR",
                        help="the learning study's campaign folders, whose runs the built-in "
                             f"rows reuse and extend (default {LEARNING_OUT}, "
                             "`seasquirt learning`'s)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of an existing dask scheduler")
    parser.add_argument("--stop-time", type=float, default=None, metavar="S",
                        help="replace every stop time [s] (smoke test: a new plan; use another "
                             "--out and --learning-out)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.set_defaults(func=_cmd_grade)
