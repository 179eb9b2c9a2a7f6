"""`seasquirt learning` end to end: five small campaigns, the report, resumed without rerunning."""

import pytest

from seasquirt.campaign import read_rows
from seasquirt.studies.ceiling import FIT_COLUMNS
from seasquirt.cli import main
from seasquirt.studies.learning import ROWS

pytestmark = pytest.mark.integration

# 236 s of the mission: the heading step at 230 s is the one step after 200 s.
STOP = 236.0


def test_learning_command_writes_the_report_and_resumes(built_fmus, tmp_path, capsys):
    out, docs = tmp_path / "runs", tmp_path / "docs"
    arguments = ["learning", "--runs", "2", "--stop-time", str(STOP), "--out", str(out),
                 "--docs", str(docs), "--workers", "2", "--quiet"]
    assert main(arguments) == 0
    tables = {}
    for label, name in ROWS:
        rows = sorted(read_rows(out / name / "runs.csv"), key=lambda r: int(r["run"]))
        assert [int(r["run"]) for r in rows] == [0, 1], name
        for row in rows:
            assert row["error"] == "", (name, row["error"])
            assert int(row["steps_completed"]) == int(STOP / 0.2)
            assert int(row["heading.late_steps"]) == 1 and int(row["depth.late_steps"]) == 0
            assert int(row["non_finite_values"]) == 0
            assert float(row["depth.envelope_exceedance"]) >= 0.0
        tables[label] = rows
    assert all(c in tables["ceiling"][0] for c in FIT_COLUMNS)
    assert int(tables["ceiling"][0]["identification.depth.late_steps"]) == 0
    assert float(tables["ceiling"][0]["estimator_depth.final_forward_setpoint_error"]) == 0.0
    assert float(tables["ceiling"][0]["fit.b2"]) > 0.0
    # Same vehicles in every row: the drawn values agree.
    for label in ("LQG", "SM", "baseline", "ceiling"):
        assert [r["plant.net_buoyancy"] for r in tables[label]] == \
            [r["plant.net_buoyancy"] for r in tables["PP"]]
    report = docs / "learning.md"
    text = report.read_text()
    assert "**2 vehicle(s) per row** with the stop time cut to 236 s" in text
    assert (docs / "figures" / "learning-learned-by.png").exists()
    for label, _ in ROWS:
        assert f"| {label} |" in text
    # Again: every run is already done; nothing reruns and the report is the same.
    first = report.read_bytes()
    capsys.readouterr()
    assert main(arguments) == 0
    assert capsys.readouterr().err.count("0 to run") == len(ROWS)
    assert report.read_bytes() == first
