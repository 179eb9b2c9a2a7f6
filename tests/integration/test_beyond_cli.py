"""`seasquirt beyond` end to end in seconds: one seed, one vehicle per Monte Carlo row, a
285 s mission, the pitch section's loops and rows (the study's own, cut short); and the
first nominal case of every other section, rendered. The report's structure, not its
numbers (docs/beyond.md has those; the claims' logic is tested on a synthetic result in
tests/unit/test_beyond_report.py)."""

import re
from pathlib import Path

import pytest

from seasquirt.campaign import read_rows
from seasquirt.cli import main
from seasquirt.studies.beyond import command
from seasquirt.studies.beyond.claims import VERDICTS
from seasquirt.studies.beyond.pool import run_jobs
from seasquirt.studies.beyond.report import (TEMPLATE_FILE, render_stored, results_path,
                                             write_report)
from seasquirt.studies.beyond.settings import loops
from tests.beyond_results import claim_table_rows, report_sections, synthetic_results

pytestmark = pytest.mark.integration

# The heading step at 230 s is inside the depth hold from 200 s: one late turn; the depth
# step at 260 s is a late step.
STOP = 285.0  # [s] the depth step at 260 s settles too
NUMBER = re.compile(r"\d")


@pytest.fixture
def short_study(monkeypatch):
    """The study cut to the pitch section: its three loops (whose claims compare them) and
    their Monte Carlo rows."""
    cases = {"nominal": command.nominal_jobs()["nominal"]}
    kept = {"campaigns": command.monte_carlo_rows()["campaigns"]}
    monkeypatch.setattr(command, "nominal_jobs", lambda: cases)
    monkeypatch.setattr(command, "monte_carlo_rows", lambda: kept)
    return cases, kept


def test_beyond_command_writes_the_report_and_its_stored_results(built_fmus, tmp_path,
                                                                 short_study):
    _, kept = short_study
    out, docs = tmp_path / "runs", tmp_path / "docs"
    arguments = ["beyond", "--runs", "1", "--seeds", "1", "--stop-time", str(STOP),
                 "--out", str(out), "--docs", str(docs), "--workers", "2", "--quiet"]
    assert main(arguments) == 0
    for _, campaign in (row for group in kept.values() for row in group):
        rows = read_rows(out / campaign / "runs.csv")
        assert [int(r["run"]) for r in rows] == [0] and rows[0]["error"] == ""
    report = (docs / "beyond.md").read_text()
    assert not re.search(r"\{[a-z_]+\}", report), "a template field left unfilled"
    sections = report_sections(report)
    template = Path(command.__file__).with_name(TEMPLATE_FILE).read_text()
    headings = re.findall(r"^## (.+)$", template, flags=re.MULTILINE)
    assert list(sections) == headings
    for loop in loops():
        assert f"| {loop.label} | " in sections[headings[0]]
    claims = claim_table_rows(report)
    assert claims, "the pitch section's claims are measured"
    for claim, measured, verdict in claims:
        assert verdict in VERDICTS, claim
        assert NUMBER.search(measured), f"{claim}: {measured!r} has no measured number"
    assert "figures/beyond-turn.png" in sections[headings[0]]
    assert (docs / "figures" / "beyond-turn.png").stat().st_size > 0
    # the stored results write the same report again, without flying
    assert results_path(out).is_file()
    assert render_stored(out, tmp_path / "again").read_text() == report


def test_beyond_refuses_no_vehicles_and_no_seeds(capsys):
    assert main(["beyond", "--runs", "0"]) == 2
    assert "--runs 0 must be >= 1" in capsys.readouterr().err
    assert main(["beyond", "--seeds", "0"]) == 2
    assert "--seeds 0 must be >= 1" in capsys.readouterr().err


def test_nominal_mission_counts_its_late_steps_and_turns(built_fmus):
    # the mission's own stop time (480 s): depth steps at 260, 320, 380, 440 s and
    # heading steps at 230, 290, 350, 410 s, each inside a depth hold
    summary = command.nominal_summary(loops()[-1], seeds=(1,))
    assert summary["steps"] == 4
    assert len(summary["excursions"]) == 4
    assert all(0.0 < excursion < 0.5 for excursion, _ in summary["excursions"])
    assert summary["trace"]["time"][-1] > 470.0


def test_every_section_summarises_and_draws_a_flight(built_fmus, tmp_path):
    """The first nominal case of every other section, flown for 285 s and put in place
    of the synthetic result's section: each renders its table and draws its figure."""
    flown = dict(seeds=(1,), stop_time=STOP, fmu_dir=None)
    sections = {name: calls[:1] for name, calls in command.nominal_jobs().items()
                if name != "nominal"}
    summaries = run_jobs([(function, arguments, flown) for calls in sections.values()
                          for function, arguments in calls], workers=1)
    results = dict(synthetic_results(), **{name: [summary] for name, summary in
                                           zip(sections, summaries)})
    report = write_report(results, tmp_path).read_text()
    for name, figure in (("speeds", "beyond-speeds.png"), ("gyro", "beyond-gyro.png"),
                         ("lags", "beyond-lag.png"), ("fast", "beyond-fast.png")):
        assert f"(figures/{figure})" in report, name
        assert (tmp_path / "figures" / figure).stat().st_size > 0
    gyro, = results["gyro"]
    assert f"| `{gyro['scenario']}` | EKF (compass) |" in report
    assert gyro["heading_steps"] >= 1 and gyro["depth_steps"] >= 1  # the late steps flown
