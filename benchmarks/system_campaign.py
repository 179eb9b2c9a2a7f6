"""Campaign throughput: ten-minute missions on a loopback Dask LocalCluster, 1 and 2 workers.

Missions per minute per worker count, the speed-up and the parallel efficiency
T1 / (2 T2) of the second worker, and the extrapolated wall time of 1000
missions on 2 workers (issue 14's target: <= 12 minutes, efficiency >= 0.8 on a
quiet machine). The machine's load average is recorded beside it by the caller.
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

def campaign_throughput(missions: int, mission_time: float, tmp: Path) -> dict:
    from seasquirt.campaign.runner import run_campaign, start_client
    from seasquirt.campaign.spec import load_campaign

    spec_path = tmp / "bench-campaign.toml"
    spec_path.write_text(textwrap.dedent(f"""\
        name = "bench"
        scenario = "autonomous"
        runs = {missions}
        seed = 9
        stop_time = {mission_time!r}
        [parameters]
        "plant.net_buoyancy" = {{ uniform = [0.0, 0.5] }}
        [coefficients]
        "*" = {{ uniform = [0.5, 1.5] }}
        """))
    spec = load_campaign(str(spec_path))
    result = {"missions": missions, "mission_time_s": mission_time}
    for workers in (1, 2):
        client, cluster = start_client(None, workers)
        try:
            # Warm each worker (imports, FMU extraction) so the timing is the runs.
            client.run(lambda: __import__("seasquirt.run"))
            report = run_campaign(spec, tmp / f"campaign-{workers}", client=client,
                                  progress=False, plot=False)
        finally:
            client.close()
            cluster.close()
        wall = report["wall_time_s"]
        result[f"workers_{workers}"] = {
            "wall_s": wall, "failed": report["failed"],
            "missions_per_minute": missions / wall * 60.0,
            "missions_per_hour": missions / wall * 3600.0,
            "s_per_mission": wall / missions}
    t1, t2 = result["workers_1"]["wall_s"], result["workers_2"]["wall_s"]
    result["parallel_efficiency_1_to_2"] = t1 / (2.0 * t2)
    result["speedup_1_to_2"] = t1 / t2
    result["extrapolated_1000_missions_2_workers_s"] = t2 / missions * 1000.0
    result["cpus"] = os.cpu_count()
    return result
