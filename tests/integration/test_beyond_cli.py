"""`seasquirt beyond` end to end: a short mission, two vehicles per loop, the report."""

import pytest

from seasquirt.beyond import FAST_ROWS, GYRO_ROWS, LAG_ROWS, LOOPS, SPEED_ROWS, nominal_summary
from seasquirt.campaign import read_rows
from seasquirt.cli import main

pytestmark = pytest.mark.integration

# The heading step at 230 s is inside the depth hold from 200 s: one late turn.
STOP = 250.0


def test_beyond_command_writes_the_report(built_fmus, tmp_path):
    out, docs = tmp_path / "runs", tmp_path / "docs"
    arguments = ["beyond", "--runs", "2", "--seeds", "1", "--stop-time", str(STOP),
                 "--out", str(out), "--docs", str(docs), "--workers", "2", "--quiet"]
    assert main(arguments) == 0
    for campaign in ([loop.campaign for loop in LOOPS] + [name for _, name in GYRO_ROWS]
                     + [name for _, name in LAG_ROWS + FAST_ROWS + SPEED_ROWS]):
        rows = read_rows(out / campaign / "runs.csv")
        assert sorted(int(r["run"]) for r in rows) == [0, 1]
        assert all(r["error"] == "" for r in rows)
    report = (docs / "beyond.md").read_text()
    assert (docs / "figures" / "beyond-turn.png").stat().st_size > 0
    for loop in LOOPS:
        assert f"| {loop.label} | " in report
    # the one late turn of each loop is measured (1 turn), and every claim has a verdict
    assert report.count("(1) |") == len(LOOPS)
    claims = [line for line in report.splitlines() if line.startswith("| ") and
              line.rstrip().endswith(("| yes |", "| no change |", "| no: worse |", "| no |"))]
    # item 1: five claims; item 4: the calm compass, the burst, the dropout, and
    # three Monte Carlo claims (heading steps, the envelope, the depth loop); item 3:
    # four nominal claims (the lag's cost, known, fitted, the fitted tau) and three
    # Monte Carlo claims; item 5: three segments and the re-learning, then item 2's
    # options in the same three segments (the 250 s runs reach no later segment, so no
    # Monte Carlo claim of item 5); item 2: the turn, the heading steps, the depth
    # steps nominal and on the vehicles, the pitch rate at 1 and at 2 ft/s
    assert len(claims) == 5 + 6 + 7 + (4 + 3) + 6
    assert "| `fault-compass-dropout` | gyro-aided |" in report
    assert "| 0.5 s lag, identified |" in report


def test_beyond_refuses_no_vehicles(capsys):
    assert main(["beyond", "--runs", "0"]) == 2
    assert "--runs 0 must be >= 1" in capsys.readouterr().err


def test_nominal_mission_counts_its_late_steps_and_turns(built_fmus):
    # the mission's own stop time (480 s): depth steps at 260, 320, 380, 440 s and
    # heading steps at 230, 290, 350, 410 s, each inside a depth hold
    summary = nominal_summary(LOOPS[-1], seeds=(1,))
    assert summary["steps"] == 4
    assert len(summary["excursions"]) == 4
    assert all(0.0 < excursion < 0.5 for excursion, _ in summary["excursions"])
    assert summary["trace"].time[-1] > 470.0
