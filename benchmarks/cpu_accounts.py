"""Where a machine's CPU went over a window: this process tree by role, the rest, idle.

Read from Linux's /proc: ``/proc/stat`` for the whole machine (every CPU's busy
and idle ticks) and ``/proc/<pid>/stat`` for each process of the tree rooted at
this process (user + system ticks). A campaign's processes are told apart by
their command line: the dask worker processes, the run children of
seasquirt.campaign.isolation, and this process (scheduler, nannies, client,
the table's writes). A process that starts inside the window counts from zero;
one that ends inside it is lost (none does in a campaign that times nothing out).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

TICK = os.sysconf("SC_CLK_TCK")  # [ticks/s] the unit of /proc's CPU times
ROLES = ("this process (scheduler, nannies, client, table)", "dask worker processes",
         "run children", "other processes of this tree")
CHILD_MARKER = b"seasquirt.campaign.child"
WORKER_MARKER = b"multiprocessing"  # spawned by the nannies: "from multiprocessing.spawn ..."


def _machine_ticks() -> tuple:
    """(busy, idle) ticks of every CPU together since boot."""
    fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    user, nice, system, idle, iowait, irq, softirq, steal = (fields + [0] * 8)[:8]
    return user + nice + system + irq + softirq + steal, idle + iowait


def _processes() -> dict:
    """pid -> (parent pid, user + system ticks, command line) of every readable process."""
    table = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            command = (entry / "cmdline").read_bytes()
        except OSError:  # it ended while we looked
            continue
        # the command name in parentheses may hold spaces: split after its last ')'
        rest = stat[stat.rfind(")") + 2:].split()
        table[int(entry.name)] = (int(rest[1]), int(rest[11]) + int(rest[12]), command)
    return table


def _role(pid: int, command: bytes) -> str:
    if pid == os.getpid():
        return ROLES[0]
    if CHILD_MARKER in command:
        return ROLES[2]
    if WORKER_MARKER in command and b"resource_tracker" not in command:
        return ROLES[1]
    return ROLES[3]


def snapshot() -> dict:
    """The machine's ticks and this tree's ticks per process, now."""
    processes = _processes()
    tree, frontier = {}, [os.getpid()]
    while frontier:
        pid = frontier.pop()
        if pid in processes and pid not in tree:
            tree[pid] = processes[pid]
            frontier += [child for child, (parent, _, _) in processes.items() if parent == pid]
    return {"wall": time.perf_counter(), "machine": _machine_ticks(), "tree": tree}


def accounts(before: dict, after: dict) -> dict:
    """CPU seconds of the window between two snapshots, by where they went.

    Returns
    -------
    dict
        ``wall_s``; ``capacity_core_s`` (every CPU's ticks in the window);
        ``core_s`` per role of :data:`ROLES`, ``other_processes`` (busy ticks of
        processes outside this tree) and ``idle``; ``per_process`` (role, CPU s);
        and ``machine_busy_share`` of the other processes.
    """
    busy = after["machine"][0] - before["machine"][0]
    idle = after["machine"][1] - before["machine"][1]
    by_role = {role: 0.0 for role in ROLES}
    per_process = []
    for pid, (_, ticks, command) in after["tree"].items():
        previous = before["tree"].get(pid)
        used = (ticks - (previous[1] if previous and previous[2] == command else 0)) / TICK
        role = _role(pid, command)
        by_role[role] += used
        per_process.append((role, used))
    tree_s = sum(by_role.values())
    other = max(0.0, busy / TICK - tree_s)
    capacity = (busy + idle) / TICK
    return {"wall_s": after["wall"] - before["wall"], "capacity_core_s": capacity,
            "core_s": {**by_role, "other processes on the machine": other, "idle": idle / TICK},
            "per_process": sorted(per_process, key=lambda entry: -entry[1]),
            "other_processes_share_of_capacity": other / capacity if capacity else 0.0}
