"""Campaign throughput on 1 and 2 workers, and where the second worker's share goes.

The first ``missions`` runs of ``learning-pp`` (the learning study's vehicles,
600 s missions) fly on a loopback LocalCluster of 2 workers, and the same runs
on 1 worker, in three phases: 1 worker flies the first half, 2 workers all of
them, 1 worker the second half (so a change of the machine's load between
phases hits both counts alike). Each phase's cluster is started and its workers
warmed (:func:`seasquirt.campaign.runner.warm_workers`) before the timing, and
both are reported. Parallel efficiency: ``E = throughput_2 / (2 throughput_1)``.

Where a phase's CPU went (:mod:`benchmarks.cpu_accounts`): the run children,
the dask worker processes, this process (scheduler, nannies, client, the
table's writes), other processes on the machine, idle. With ``u`` the run
children's share of the workers' cores (children CPU over workers x wall) and
``c`` their CPU seconds per run, throughput is ``u workers / c``, so exactly
``E = (u_2 / u_1) (c_1 / c_2)``: ``u_2 / u_1`` is the share the second
worker's core lost to other work or idleness, ``c_1 / c_2`` what its runs lost
to sharing the machine's caches and memory (and host). dask's task stream
splits the idle time into gaps between a worker's tasks and the tail after its
last one; the time a task took beyond its run's own ``wall_time_s`` is the
per-run work outside the simulation (the spec, the metrics, the pipe to the
child). Measurements, not assertions.
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.cpu_accounts import accounts, snapshot

SPEC = "learning-pp"  # the learning study's first row: its vehicles and missions
IDLE_SECONDS = 6.0  # [s] of the idle cluster in each housekeeping measurement
PAIRING_ROUNDS = 4  # alone, then paired, this many times
# One learning mission flown in a process of its own, its FMUs loaded first (the
# campaign's own work without dask): the run's CPU seconds, printed.
PAIRING_WORK = ("import sys; sys.path.insert(0, '.')\n"
                "from benchmarks.system_campaign import pairing_probe; pairing_probe()\n")


def campaign_efficiency(missions: int, tmp: Path, fmu_dir=None) -> dict:
    """Fly the phases and account for them.

    Parameters
    ----------
    missions : int
        Runs flown on 2 workers (and, in two halves, on 1).
    tmp : Path
        Scratch folder for the campaigns' tables.
    fmu_dir : Path, optional
        The built FMUs (default: where the runs look them up).

    Returns
    -------
    dict
        ``phases`` (each measured as :func:`_phase` says), per worker count
        ``throughput`` [runs/s] and ``cpu_per_run_s``, ``parallel_efficiency``,
        its factors, the 2-worker capacity's ``breakdown``, ``missions_per_minute``
        on 2 workers and the estimate for 1000 learning missions.
    """
    from seasquirt.campaign.spec import load_campaign

    spec = load_campaign(SPEC)
    half = missions // 2
    phases = [_phase(spec, 1, half, tmp / "one-a", fmu_dir),
              _phase(spec, 2, missions, tmp / "two", fmu_dir),
              _phase(spec, 1, missions - half, tmp / "one-b", fmu_dir, resume_from=tmp / "one-a")]
    one = [phases[0], phases[2]]
    two = phases[1]
    result = {"spec": SPEC, "missions": missions, "phases": phases,
              "order": "1 worker (first half), 2 workers (all), 1 worker (second half)"}
    totals = {1: _sum(one), 2: _sum([two])}
    for workers, total in totals.items():
        result[f"workers_{workers}"] = total
    efficiency = totals[2]["throughput"] / (2.0 * totals[1]["throughput"])
    result["parallel_efficiency"] = efficiency
    result["occupancy_ratio"] = totals[2]["occupancy"] / totals[1]["occupancy"]
    result["cpu_per_run_ratio"] = totals[1]["cpu_per_run_s"] / totals[2]["cpu_per_run_s"]
    # the same runs' own wall time (run_scenario's): the host's drift between phases and
    # what sharing the machine costs a run, without dask or the campaign's code
    ones = {k: v for p in one for k, v in p["run_wall_times_s"].items()}
    result["same_runs_wall_ratio_1_over_2"] = (
        sum(ones.values()) / sum(two["run_wall_times_s"][k] for k in ones))
    result["breakdown_2_workers"] = _breakdown(two)
    result["missions_per_minute_2_workers"] = totals[2]["throughput"] * 60.0
    per_second = totals[2]["throughput"]
    result["learning_1000_estimate_min"] = (two["start_up_s"] + 1000.0 / per_second) / 60.0
    result["housekeeping"] = housekeeping()
    result["pairing"] = pairing()
    return result


def _phase(spec, workers: int, runs: int, out: Path, fmu_dir, resume_from: Path | None = None):
    """One campaign of ``runs`` runs on a new cluster of ``workers``, warmed, then timed.

    ``resume_from``: a finished phase whose table is copied first, so this one
    flies the runs after it.
    """
    from distributed import get_task_stream

    from seasquirt.campaign import runner
    from seasquirt.campaign.runner import read_rows, run_campaign, start_client, warm_workers

    if resume_from is not None:
        shutil.copytree(resume_from, out)
    started = time.perf_counter()
    client, cluster = start_client(None, workers)
    cluster_start = time.perf_counter() - started
    writes = _TimedWrites(runner.Table)
    try:
        warm = warm_workers(client, runner.worker_payload(spec), fmu_dir)
        before = snapshot()
        with get_task_stream(client) as stream, writes:
            report = run_campaign(spec, out, client=client, resume=resume_from is not None,
                                  limit=runs, fmu_dir=fmu_dir, progress=False, plot=False)
        cpu = accounts(before, snapshot())
    finally:
        client.close()
        cluster.close()
    done = read_rows(out / runner.ROWS_FILE)[-runs:]
    tasks = _tasks(stream.data)
    run_walls = {int(row["run"]): float(row["wall_time_s"] or 0.0) for row in done}
    simulated = sum(run_walls.values())
    return {"workers": workers, "runs": runs, "failed": report["failed"],
            "cluster_start_s": cluster_start, "warm_up_s": warm,
            "start_up_s": cluster_start + max(v for v in warm.values()
                                              if isinstance(v, float)),
            "runs_wall_s": report["runs_wall_s"], "cpu": cpu,
            "task_s": tasks["busy_s"], "run_wall_time_s": simulated,
            "outside_run_s_per_run": (tasks["busy_s"] - simulated) / runs,
            "gaps_s": tasks["gaps_s"], "tail_s": tasks["tail_s"],
            "table_writes_s": writes.seconds, "run_wall_times_s": run_walls}


class _TimedWrites:
    """While entered, the seconds the campaign table's appends take (fsync included)."""

    def __init__(self, table_class):
        self.table_class, self.seconds = table_class, 0.0

    def __enter__(self):
        append = self.original = self.table_class.append

        def timed(table, row):
            start = time.perf_counter()
            append(table, row)
            self.seconds += time.perf_counter() - start

        self.table_class.append = timed
        return self

    def __exit__(self, *exc):
        self.table_class.append = self.original
        return False


def _tasks(records: list) -> dict:
    """From dask's task stream: the seconds the tasks computed, the gaps between a
    worker's consecutive tasks, and each worker's idle tail after its last task."""
    spans = {}
    for record in records:
        for entry in record["startstops"]:
            if entry["action"] == "compute":
                spans.setdefault(record["worker"], []).append((entry["start"], entry["stop"]))
    if not spans:
        return {"busy_s": 0.0, "gaps_s": 0.0, "tail_s": 0.0}
    end = max(stop for runs in spans.values() for _, stop in runs)
    busy = gaps = tail = 0.0
    for runs in spans.values():
        runs.sort()
        busy += sum(stop - start for start, stop in runs)
        gaps += sum(later[0] - earlier[1] for earlier, later in zip(runs, runs[1:]))
        tail += end - runs[-1][1]
    return {"busy_s": busy, "gaps_s": gaps, "tail_s": tail}


def _sum(phases: list) -> dict:
    """Throughput, run children's CPU per run and occupancy of phases of one worker count."""
    workers = phases[0]["workers"]
    runs = sum(p["runs"] for p in phases)
    wall = sum(p["runs_wall_s"] for p in phases)
    children = sum(p["cpu"]["core_s"]["run children"] for p in phases)
    window = sum(p["cpu"]["wall_s"] for p in phases)
    return {"runs": runs, "runs_wall_s": wall, "throughput": runs / wall,
            "cpu_per_run_s": children / runs, "occupancy": children / (workers * window),
            "other_processes_share": sum(p["cpu"]["core_s"]["other processes on the machine"]
                                         for p in phases)
            / sum(p["cpu"]["capacity_core_s"] for p in phases)}


def _breakdown(phase: dict) -> dict:
    """Shares of the 2 workers' cores over the phase: runs, dask, other processes, idle."""
    core_s = phase["cpu"]["core_s"]
    capacity = phase["cpu"]["capacity_core_s"]
    idle = core_s["idle"]
    share = {"run children (the runs)": core_s["run children"],
             "dask worker processes": core_s["dask worker processes"],
             "this process (scheduler, nannies, client, table)":
                 core_s["this process (scheduler, nannies, client, table)"],
             "other processes on the machine": core_s["other processes on the machine"],
             "idle: gaps between a worker's tasks": min(idle, phase["gaps_s"]),
             "idle: the workers' tails after their last task":
                 min(max(0.0, idle - phase["gaps_s"]), phase["tail_s"])}
    share["idle: the rest"] = max(0.0, idle - share["idle: gaps between a worker's tasks"]
                                  - share["idle: the workers' tails after their last task"])
    return {name: value / capacity for name, value in share.items()}


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def housekeeping() -> dict:
    """CPU an idle 2-worker cluster burns per second: dask's defaults against
    LOCAL_CLUSTER_CONFIG (the workers' tasks sleep, so every tick is housekeeping)."""
    import dask
    from dask.distributed import Client, LocalCluster

    from seasquirt.campaign.runner import LOCAL_CLUSTER_CONFIG

    result = {}
    for name, config in (("dask defaults", {}), ("LOCAL_CLUSTER_CONFIG", LOCAL_CLUSTER_CONFIG)):
        with dask.config.set(config):
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                   worker_dashboard_address=None, silence_logs=40)
        client = Client(cluster)
        try:
            client.gather([client.submit(_sleep, 0.01, pure=False) for _ in range(2)])
            before = snapshot()
            client.gather([client.submit(_sleep, IDLE_SECONDS / 2, pure=False)
                           for _ in range(4)])
            cpu = accounts(before, snapshot())
        finally:
            client.close()
            cluster.close()
        used = (cpu["core_s"]["dask worker processes"]
                + cpu["core_s"]["this process (scheduler, nannies, client, table)"])
        result[name] = {"core_s_per_s": used / cpu["wall_s"],
                        "share_of_machine": used / cpu["capacity_core_s"]}
    return result


def pairing_probe(run: int = 1) -> None:
    """Print the CPU seconds of learning mission ``run``, flown after a warm-up run."""
    from seasquirt.campaign.plan import plan_runs
    from seasquirt.campaign.runner import worker_payload
    from seasquirt.campaign.spec import campaign_from_data, load_campaign
    from seasquirt.campaign.task import evaluate_run

    spec = load_campaign(SPEC)
    payload = worker_payload(spec)
    short = dict(payload, data=dict(spec.raw, stop_time=0.4))  # loads the FMUs, 2 steps
    evaluate_run(short, plan_runs(campaign_from_data(short["data"], spec.source,
                                                     Path(payload["base_dir"])))[0])
    planned = plan_runs(spec)[run]
    start = time.process_time()
    evaluate_run(payload, planned)
    print(time.process_time() - start)


def pairing(rounds: int = PAIRING_ROUNDS) -> dict:
    """CPU seconds of the same learning mission alone and with a twin beside it, alternating.

    What two workers' runs lose to sharing the machine (caches, memory, the host's
    scheduling of the two virtual CPUs), apart from any dask or campaign code; the
    spread of the alone runs is the machine's own drift between seconds.
    """
    root = Path(__file__).resolve().parents[1]

    def fly(copies: int) -> list:
        processes = [subprocess.Popen([sys.executable, "-c", PAIRING_WORK], cwd=root,
                                      stdout=subprocess.PIPE, text=True)
                     for _ in range(copies)]
        return [float(process.communicate()[0]) for process in processes]

    alone, paired = [], []
    for _ in range(rounds):
        alone += fly(1)
        paired += fly(2)
    return {"alone_cpu_s": alone, "paired_cpu_s": paired,
            "paired_over_alone": statistics.median(paired) / statistics.median(alone),
            "alone_spread": (max(alone) - min(alone)) / statistics.median(alone)}
