"""Campaigns through the built FMUs on a 2-worker loopback LocalCluster."""

import math
import textwrap

import pytest

from seasquirt.campaign import (METRIC_COLUMNS, CampaignError, load_campaign, read_rows,
                                run_campaign, start_client)
from seasquirt.campaign.runner import LOCAL_CLUSTER_CONFIG, warm_workers
from seasquirt.campaign.spec import base_scenario
from seasquirt.cli import main

pytestmark = pytest.mark.integration

# 30 s of the autonomous mission: the depth step at 20 s is in it.
SPEC = """\
    name = "small"
    scenario = "autonomous"
    runs = 4
    seed = 3
    stop_time = 30.0
    [parameters]
    "plant.net_buoyancy" = { uniform = [0.0, 0.5] }
    [coefficients]
    Z_ww = { uniform = [0.5, 1.5] }
    M_uw = { uniform = [0.5, 1.5] }
"""
TIMING = ("wall_time_s", "real_time_factor")


@pytest.fixture(scope="module")
def client(built_fmus):
    client, cluster = start_client(None, workers=2)
    yield client
    client.close()
    cluster.close()


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(textwrap.dedent(SPEC))
    return load_campaign(str(path))


def _metrics(rows):
    return {r["run"]: {k: v for k, v in r.items() if k not in TIMING} for r in rows}


def test_cluster_listens_on_loopback_only(client):
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    workers = client.scheduler_info()["workers"]
    assert len(workers) == 2 and all(a.startswith("tcp://127.0.0.1:") for a in workers)
    assert all(w["nthreads"] == 1 for w in workers.values())
    # Every listening socket of the scheduler process and of the worker processes.
    import os

    import psutil
    pids = [os.getpid()] + list(client.run(os.getpid).values())
    listening = [c.laddr for pid in pids for c in psutil.Process(pid).net_connections("inet")
                 if c.status == psutil.CONN_LISTEN]
    assert listening and all(address.ip == "127.0.0.1" for address in listening), listening


def test_small_campaign_table(client, spec, tmp_path):
    out = tmp_path / "out"
    report = run_campaign(spec, out, client=client, progress=False)
    assert report["finished"] == 4 and report["failed"] == 0
    rows = read_rows(out / "runs.csv")
    assert sorted(int(r["run"]) for r in rows) == [0, 1, 2, 3]
    components = base_scenario(spec).components  # each FMU's SHA-256, before the error
    assert list(rows[0]) == (["run", "seed", "plant.net_buoyancy", "coefficient.Z_ww",
                              "coefficient.M_uw"] + list(METRIC_COLUMNS)
                             + [f"fmu_sha256.{name}" for name in components] + ["error"])
    for row in rows:
        assert row["error"] == ""
        assert int(row["steps_completed"]) == 150  # 30 s / 0.2 s
        assert int(row["depth.steps"]) == 1  # 5 -> 6 ft at 20 s
        assert float(row["depth.iae"]) > 0 and math.isfinite(float(row["depth.iae"]))
        assert 0.0 <= float(row["plant.net_buoyancy"]) <= 0.5
        assert 0.5 <= float(row["coefficient.Z_ww"]) <= 1.5
    # Different hydrodynamics give different responses.
    assert len({r["depth.iae"] for r in rows}) == 4
    assert (out / "summary.png").stat().st_size > 10_000


def test_the_workers_run_with_the_quieter_housekeeping(client):
    import dask

    def settings():
        return {key: dask.config.get(key) for key in LOCAL_CLUSTER_CONFIG}

    for found in client.run(settings).values():  # what the nannies handed each worker
        assert found == LOCAL_CLUSTER_CONFIG
    assert dask.config.get("distributed.worker.profile.enabled")  # this process's own config


def test_every_worker_is_warmed_before_the_runs(client, spec, tmp_path):
    report = run_campaign(spec, tmp_path / "out", client=client, progress=False, plot=False)
    warmed = report["warm_up"]
    assert sorted(warmed) == sorted(client.scheduler_info()["workers"])
    assert all(isinstance(seconds, float) and seconds > 0 for seconds in warmed.values())
    assert 0 < report["start_up_s"] and 0 < report["runs_wall_s"]
    assert report["start_up_s"] + report["runs_wall_s"] <= report["wall_time_s"]


def test_a_warm_up_that_fails_says_why_and_the_runs_record_their_error(client, tmp_path):
    path = tmp_path / "missing.toml"
    path.write_text(textwrap.dedent(SPEC).replace('scenario = "autonomous"',
                                                  'scenario = "no-such.toml"'))
    (tmp_path / "no-such.toml").write_text(
        'extends = ["autonomous"]\n[components.plant]\nfmu = "NoSuchPlant"\n')
    spec = load_campaign(str(path))
    payload = {"data": spec.raw, "source": spec.source, "base_dir": str(tmp_path)}
    for timeout in (0.0, 60.0):  # in the worker, and in its run child
        outcome = warm_workers(client, payload, run_timeout=timeout)
        assert len(outcome) == 2
        assert all(text.startswith("warm-up failed: ") and "NoSuchPlant" in text
                   for text in outcome.values()), outcome
    report = run_campaign(spec, tmp_path / "out", client=client, progress=False, plot=False)
    assert report["finished"] == 4 and report["failed"] == 4
    assert all("NoSuchPlant" in row["error"] for row in read_rows(tmp_path / "out" / "runs.csv"))


def test_interrupted_campaign_resumes_only_missing_runs(client, spec, tmp_path):
    out = tmp_path / "out"
    first = run_campaign(spec, out, client=client, limit=2, progress=False, plot=False)
    assert first["finished"] == 2
    kept = _metrics(read_rows(out / "runs.csv"))
    assert len(kept) == 2
    with pytest.raises(CampaignError, match="--resume"):
        run_campaign(spec, out, client=client, progress=False, plot=False)
    second = run_campaign(spec, out, client=client, resume=True, progress=False, plot=False)
    assert second["already_done"] == 2 and second["submitted"] == 2
    rows = read_rows(out / "runs.csv")
    assert sorted(int(r["run"]) for r in rows) == [0, 1, 2, 3]  # no run twice
    assert all(_metrics(rows)[k] == v for k, v in kept.items())  # finished rows untouched
    third = run_campaign(spec, out, client=client, resume=True, progress=False, plot=False)
    assert third["submitted"] == 0


def test_same_spec_same_seed_identical_rows(client, spec, tmp_path):
    run_campaign(spec, tmp_path / "a", client=client, progress=False, plot=False)
    run_campaign(spec, tmp_path / "b", client=client, progress=False, plot=False)
    a = _metrics(read_rows(tmp_path / "a" / "runs.csv"))
    b = _metrics(read_rows(tmp_path / "b" / "runs.csv"))
    assert a == b and len(a) == 4


def test_cli_with_an_existing_scheduler(client, spec, tmp_path, capsys):
    out = tmp_path / "cli"
    code = main(["campaign", spec.source, "--scheduler", client.scheduler.address,
                 "--out", str(out), "--limit", "1", "--no-plot", "--quiet"])
    assert code == 0
    assert "1 run(s) finished" in capsys.readouterr().out
    assert len(read_rows(out / "runs.csv")) == 1
    code = main(["campaign", spec.source + "x"])
    assert code == 2 and "unknown campaign" in capsys.readouterr().err
