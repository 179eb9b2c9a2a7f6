"""`seasquirt grade` end to end on 2 vehicles and a short mission, on a 2-worker cluster.

One module-scoped learning folder serves every grade here, as results/learning
serves a user's grades: the first grade flies the built-in rows, the later ones
reuse them.
"""

import json
import math

import pytest

from seasquirt.campaign import read_rows
from seasquirt.cli import main
from seasquirt.grade import run_grade
from seasquirt.grade_report import COUNT_KEYS
from seasquirt.studies.learning import run_rows
from tests.grade_fmus import build_hanging, build_zero_thrust
# A 2-worker loopback cluster for the module, and rows compared run by run without
# their timing: the campaign tests'.
from tests.integration.test_campaign_cluster import _metrics, client  # noqa: F401

pytestmark = pytest.mark.integration

# 280 s of the mission: the heading step at 230 s and the 5 -> 7 ft depth step at 260 s
# are after 200 s, so each run has one late step per channel.
STOP = 280.0
RUNS = 2
ROW_KEYS = {"label", "fmu_sha256", *COUNT_KEYS, "nominal"}


@pytest.fixture(scope="module")
def learning_out(tmp_path_factory):
    return tmp_path_factory.mktemp("learning")


@pytest.fixture(scope="module")
def own(tmp_path_factory, own_fmus):
    directory = tmp_path_factory.mktemp("own")
    return {"zero": build_zero_thrust(directory), "hang": build_hanging(directory),
            "python_pd": own_fmus.python_pd(), "c_pd": own_fmus.c_pd()}


def _grade(fmu, out, learning_out, client, **options):
    return run_grade(fmu, "depth", runs=RUNS, out=out, learning_out=learning_out,
                     client=client, stop_time=STOP, progress=False, **options)


@pytest.fixture(scope="module")
def pp_grade(built_fmus, client, learning_out, tmp_path_factory):
    """learning-pp on its own folder, then the PP FMU graded: it flies every built-in row."""
    root = tmp_path_factory.mktemp("pp")
    run_rows((("PP", "learning-pp"),), runs=RUNS, out=root / "reference", client=client,
             stop_time=STOP, progress=False)
    report = _grade(built_fmus["PolePlacementController"], root / "grade", learning_out, client)
    return root, report


def test_the_pp_fmu_graded_is_the_pp_row_and_the_learning_campaigns(pp_grade, learning_out):
    root, report = pp_grade
    expected = _metrics(read_rows(root / "reference" / "learning-pp" / "runs.csv"))
    assert len(expected) == RUNS
    # The grade flew PP into the learning folder: the learning campaign's rows, bit for bit;
    # and the PP FMU graded as the user's controller flies the same vehicles the same way.
    assert _metrics(read_rows(learning_out / "learning-pp" / "runs.csv")) == expected
    assert _metrics(read_rows(root / "grade" / "vehicles" / "runs.csv")) == expected
    graded = json.loads(report["json"].read_text())
    rows = {row["label"]: row for row in graded["rows"]}
    assert list(rows) == ["PolePlacementController", "PP", "LQG", "SM", "baseline"]
    for row in graded["rows"]:
        assert ROW_KEYS <= set(row) and set(COUNT_KEYS) <= set(row["nominal"]), row["label"]
        assert row["runs"] == RUNS and row["nominal"]["runs"] == 5 and row["failed_runs"] == 0
        assert len(row["fmu_sha256"]) == 64
    yours, pp = rows["PolePlacementController"], rows["PP"]
    assert {k: yours[k] for k in COUNT_KEYS} == {k: pp[k] for k in COUNT_KEYS}
    assert yours["nominal"] == pp["nominal"] and yours["fmu_sha256"] == pp["fmu_sha256"]
    assert pp["depth_steps"] == RUNS and pp["nominal"]["depth_steps"] == 5  # one late step each
    text = report["md"].read_text()
    for label in rows:
        assert f"| {label} |" in text
    assert report["figure"].stat().st_size > 10_000


def test_a_profile_is_flown_as_it_is_with_only_the_controller_replaced(
        pp_grade, built_fmus, client, learning_out, tmp_path):
    # PP's FMU graded on the accelerometer profile flies the learning study's
    # "PP + accelerometer" row: the profile's plant, estimator and wiring, bit for bit.
    run_rows((("PP + accelerometer", "learning-accelerometer"),), runs=RUNS, out=learning_out,
             client=client, stop_time=STOP, progress=False)
    report = _grade(built_fmus["PolePlacementController"], tmp_path / "accelerometer",
                    learning_out, client, profile="autonomous-accelerometer")
    graded = json.loads(report["json"].read_text())
    assert graded["profile"] == "autonomous-accelerometer" and graded["unset"] == []
    assert 'extends = ["autonomous-accelerometer"]' in \
        (tmp_path / "accelerometer" / "scenario.toml").read_text()
    flown = _metrics(read_rows(tmp_path / "accelerometer" / "vehicles" / "runs.csv"))
    assert flown == _metrics(read_rows(learning_out / "learning-accelerometer" / "runs.csv"))
    plain = _metrics(read_rows(learning_out / "learning-pp" / "runs.csv"))
    assert all(flown[k]["depth.iae"] != plain[k]["depth.iae"] for k in flown)  # it mattered


def test_a_controller_that_commands_no_thrust_meets_no_depth_step(pp_grade, client,
                                                                  learning_out, own, tmp_path,
                                                                  capsys):
    out = tmp_path / "zero"
    code = main(["grade", str(own["zero"]), "--channel", "depth", "--runs", str(RUNS), "--out",
                 str(out), "--learning-out", str(learning_out), "--stop-time", f"{STOP:g}",
                 "--scheduler", client.scheduler.address, "--quiet"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    graded = json.loads((out / "grade.json").read_text())
    zero = graded["rows"][0]
    assert zero["label"] == "ZeroThrust" and graded["unset"] == ["channel"]
    assert zero["depth_steps"] == RUNS and zero["depth_steps_in_spec"] == 0
    assert zero["vehicles_every_depth_step"] == 0
    assert zero["nominal"]["depth_steps"] == 5 and zero["nominal"]["depth_steps_in_spec"] == 0
    # Net buoyancy up to 0.5 lbf and no thrust: it floats up, far outside the 1 ft envelope.
    assert zero["depth_envelope_max"] > 1.0
    # The heading channel is still PP's, and flies as it does in the PP row.
    pp = graded["rows"][1]
    assert zero["heading_steps_in_spec"] == pp["heading_steps_in_spec"] == RUNS
    # The built-in rows were reused from the learning folder, none flown again.
    for label in ("PP", "LQG", "SM", "baseline"):
        assert f"grade {label} " in captured.err
    assert captured.err.count(" 0 to run") == 8, captured.err
    assert "ZeroThrust: depth steps in spec 0/2" in captured.out
    # A second grade of the same FMU into the same folder resumes: nothing is flown.
    assert main(["grade", str(own["zero"]), "--channel", "depth", "--runs", str(RUNS), "--out",
                 str(out), "--learning-out", str(learning_out), "--stop-time", f"{STOP:g}",
                 "--scheduler", client.scheduler.address, "--quiet"]) == 0
    assert capsys.readouterr().err.count(" 0 to run") == 10
    # Another FMU into that folder is refused before anything flies.
    assert main(["grade", str(own["hang"]), "--channel", "depth", "--out", str(out),
                 "--learning-out", str(learning_out), "--stop-time", f"{STOP:g}"]) == 2
    assert "holds the grade of another FMU build" in capsys.readouterr().err


def test_a_hanging_controller_fails_its_runs_at_the_limit_and_the_grade_finishes(
        pp_grade, client, learning_out, own, tmp_path):
    report = run_grade(own["hang"], "depth", runs=1, out=tmp_path / "hang",
                       learning_out=learning_out, client=client, stop_time=STOP,
                       progress=False, run_timeout=3.0)
    graded = json.loads(report["json"].read_text())
    hang = graded["rows"][0]
    assert hang["label"] == "HangingController"
    assert hang["runs"] == hang["failed_runs"] == 1
    assert hang["nominal"]["runs"] == hang["nominal"]["failed_runs"] == 5
    assert hang["depth_steps"] == 0 and hang["vehicles_every_depth_step"] is None
    rows = read_rows(tmp_path / "hang" / "vehicles" / "runs.csv") + \
        read_rows(tmp_path / "hang" / "nominal" / "runs.csv")
    assert {r["error"] for r in rows} == {"run timed out after 3 s"}
    assert all(not r["depth.iae"] or math.isnan(float(r["depth.iae"])) for r in rows)
    text = report["md"].read_text()
    assert "HangingController: 6 run(s): run timed out after 3 s" in text
    assert graded["rows"][1]["failed_runs"] == 0  # PP, reused, is untouched


@pytest.mark.parametrize("form", ["python_pd", "c_pd"])
def test_a_users_pd_in_python_or_c_is_graded(pp_grade, client, learning_out, own, tmp_path,
                                             form):
    # examples/own-controller's PD: only the inputs its law reads, no `channel`.
    report = run_grade(own[form], "depth", runs=1, out=tmp_path / form,
                       learning_out=learning_out, client=client, stop_time=STOP,
                       progress=False)
    graded = json.loads(report["json"].read_text())
    pd = graded["rows"][0]
    assert graded["unset"] == ["channel"]
    assert pd["failed_runs"] == 0 and pd["nominal"]["failed_runs"] == 0
    assert pd["depth_steps"] == 1 and pd["nominal"]["depth_steps"] == 5
    # It flies: the nominal 5 -> 7 ft step meets the spec on (nearly) every seed, where the
    # zero-thrust floor meets it on none.
    assert pd["nominal"]["depth_steps_in_spec"] >= 4


def test_an_fmu_that_cannot_be_graded_is_one_line_before_any_run(tmp_path, capsys):
    missing = tmp_path / "Mine.fmu"
    assert main(["grade", str(missing), "--channel", "depth", "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.strip() == (f"seasquirt: error: FMU file {str(missing)!r} does not exist "
                             f"(looked for {missing})")
