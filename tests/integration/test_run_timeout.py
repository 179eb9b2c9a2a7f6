"""The run time limit through the built FMUs: the same rows in a child, a hung run ended."""

import textwrap
import time

import pytest

from seasquirt.campaign import load_campaign, read_rows, run_campaign
from seasquirt.cli import main
from tests.grade_fmus import HANG_AFTER, build_hanging
# The small campaign (30 s of autonomous on four vehicles), its cluster and its row
# comparison (timing left out) are the campaign tests'.
from tests.integration.test_campaign_cluster import SPEC, _metrics, client  # noqa: F401

pytestmark = pytest.mark.integration

TIMEOUT = 3.0  # [s] far above a 20 s run's wall time (about 0.1 s), far below a hang's


def test_rows_are_bit_identical_with_and_without_the_child(client, tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(textwrap.dedent(SPEC))
    spec = load_campaign(str(path))
    for directory, timeout in (("inline", 0.0), ("child", 120.0)):
        report = run_campaign(spec, tmp_path / directory, client=client, progress=False,
                              plot=False, run_timeout=timeout)
        assert report["finished"] == 4 and report["failed"] == 0
    inline = _metrics(read_rows(tmp_path / "inline" / "runs.csv"))
    child = _metrics(read_rows(tmp_path / "child" / "runs.csv"))
    assert len(inline) == 4 and inline == child  # every metric's repr, every hash
    assert all(len(row["fmu_sha256.plant"]) == 64 for row in child.values())


def test_a_hung_run_is_ended_recorded_and_the_campaign_goes_on(built_fmus, tmp_path, capsys):
    fmu = build_hanging(tmp_path)
    (tmp_path / "hang.toml").write_text(
        'extends = ["autonomous"]\n[components.controller_depth]\n'
        f'fmu = "{fmu}"\nunset = ["channel"]\n')
    # hang_after: the first doStep that never returns [s]; < 0 never hangs.
    (tmp_path / "spec.toml").write_text(textwrap.dedent(f"""\
        name = "hang"
        scenario = "hang.toml"
        runs = 4
        seed = 5
        stop_time = 20.0
        [parameters]
        "controller_depth.hang_after" = {{ values = [{HANG_AFTER}, -1.0] }}
    """))
    out = tmp_path / "out"
    started = time.perf_counter()
    code = main(["campaign", str(tmp_path / "spec.toml"), "--out", str(out), "--run-timeout",
                 f"{TIMEOUT:g}", "--no-plot", "--quiet", "--workers", "2"])
    elapsed = time.perf_counter() - started
    rows = {int(r["run"]): r for r in read_rows(out / "runs.csv")}
    hung = [k for k, r in rows.items() if float(r["controller_depth.hang_after"]) >= 0]
    assert sorted(rows) == [0, 1, 2, 3] and hung, rows  # every run has its row
    assert code == 1  # a failed run
    assert f"4 run(s) finished ({len(hung)} failed)" in capsys.readouterr().out
    for k, row in rows.items():
        assert row["fmu_sha256.controller_depth"] and len(row["fmu_sha256.controller_depth"]) == 64
        if k in hung:
            assert row["error"] == "run timed out after 3 s" and row["steps_completed"] == ""
        else:
            assert row["error"] == "" and int(row["steps_completed"]) == 100  # 20 s / 0.2 s
    # Each hung run cost about the limit, not the minute of one sleep: the workers went on.
    assert elapsed < 60.0, elapsed
