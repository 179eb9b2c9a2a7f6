"""The grade's parts without flying: the FMU checks, its scenario, its campaigns, its counts."""

import math
import zipfile

import numpy as np
import pytest

from seasquirt.campaign import load_campaign, plan_runs
from seasquirt.grade import (NOMINAL_SEEDS, VEHICLE_SPEC, builtin_rows, nominal_spec,
                             vehicle_spec)
from seasquirt.grade_fmu import (GradeError, UserFmu, grade_scenario_text, read_user_fmu,
                                 write_grade_scenario)
from seasquirt.grade_report import COUNT_KEYS, GradeRow, counts, json_row
from seasquirt.studies.learning_report import row_summary
from seasquirt.scenario import load_scenario

VARIABLE = ('<ScalarVariable name="{name}" valueReference="{ref}" causality="{causality}"'
            '{variability}><Real{start}/></ScalarVariable>')


def _fmu(path, *, version="2.0", cosimulation=True, platforms=("linux64",),
         variables=(("control", "output"), ("state_estimate", "input"))):
    """A zip with a modelDescription.xml fmpy reads (no working binary)."""
    interface = ('<CoSimulation modelIdentifier="mine"/>' if cosimulation
                 else '<ModelExchange modelIdentifier="mine"/>')
    scalars = "".join(VARIABLE.format(
        name=name, ref=k, causality=causality,
        variability=' variability="discrete"' if causality != "parameter" else "",
        start=' start="0"' if causality != "output" else "")
        for k, (name, causality) in enumerate(variables))
    xml = (f'<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="{version}" '
           f'modelName="Mine" guid="{{0}}" instantiationToken="{{0}}">{interface}'
           f"<ModelVariables>{scalars}</ModelVariables><ModelStructure/></fmiModelDescription>")
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        for platform in platforms:
            suffix = {"linux64": ".so", "win64": ".dll", "darwin64": ".dylib"}[platform]
            archive.writestr(f"binaries/{platform}/mine{suffix}", b"\0")
    return path


def test_a_good_fmu_is_read_with_its_variables_and_hash(tmp_path):
    import hashlib

    path = _fmu(tmp_path / "Mine.fmu")
    fmu = read_user_fmu(path)
    assert fmu.path == path and fmu.name == "Mine"
    assert fmu.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert fmu.variables == {"control": "output", "state_estimate": "input"}


def _text(path):
    path.write_text("hello")
    return path


def _empty_zip(path):
    zipfile.ZipFile(path, "w").close()
    return path


@pytest.mark.parametrize("make, message", [
    (lambda p: p, r"FMU file '.*nothing\.fmu' does not exist \(looked for /.*nothing\.fmu\)"),
    (_text, r"nothing\.fmu: not an FMU \(an FMU is a zip archive with a modelDescription"),
    (_empty_zip, "nothing\\.fmu: not an FMU: the archive has no modelDescription\\.xml"),
    (lambda p: _fmu(p, version="3.0"), "nothing\\.fmu: an FMI 3\\.0 FMU; seasquirt runs FMI 2\\.0 "
                                       "co-simulation FMUs"),
    (lambda p: _fmu(p, cosimulation=False), "nothing\\.fmu: a model-exchange-only FMU; "
                                            "seasquirt runs FMI 2\\.0 co-simulation FMUs"),
    (lambda p: _fmu(p, platforms=("win64",)), r"has no binary for this platform \(linux64\); "
                                              "it has: win64"),
])
def test_an_fmu_the_grade_cannot_fly_is_one_line_saying_why(tmp_path, make, message):
    path = make(tmp_path / "nothing.fmu")
    with pytest.raises(GradeError, match=message) as error:
        read_user_fmu(path)
    assert "\n" not in str(error.value)


def _user(tmp_path, variables):
    path = tmp_path / "Mine.fmu"
    path.write_bytes(b"not flown in these tests")
    return UserFmu(path=path, name="Mine", sha256="ab" * 32, variables=variables)


def test_the_scenario_unsets_each_inherited_parameter_the_fmu_lacks(tmp_path):
    plain = _user(tmp_path, {"control": "output"})
    text = grade_scenario_text(plain, "depth")
    assert 'extends = ["autonomous"]' in text and "[components.controller_depth]" in text
    assert f'fmu = "{plain.path}"' in text and 'unset = ["channel"]' in text
    # An FMU that declares `channel` keeps it; the LQG profile's heading weights are unset too.
    with_channel = _user(tmp_path, {"channel": "parameter", "q1": "parameter"})
    assert "unset =" not in grade_scenario_text(with_channel, "depth")
    heading = grade_scenario_text(with_channel, "heading", "autonomous-lqg")
    assert 'extends = ["autonomous-lqg"]' in heading and 'unset = ["q2"]' in heading
    # What was written loads: the FMU in the controller's place, no parameter left over.
    path = write_grade_scenario(tmp_path / "grade", plain, "depth")
    scenario = load_scenario(str(path))
    assert scenario.components["controller_depth"].fmu == str(plain.path)
    assert scenario.components["controller_depth"].parameters == {}
    assert scenario.components["controller_heading"].parameters == {"channel": "heading"}


def test_a_started_grade_refuses_another_build_channel_or_profile(tmp_path):
    out = tmp_path / "grade"
    fmu = _user(tmp_path, {})
    write_grade_scenario(out, fmu, "depth")
    write_grade_scenario(out, fmu, "depth", started=True)  # the same grade resumes
    for channel, changed in (("heading", fmu), ("depth", UserFmu(fmu.path, fmu.name, "cd" * 32,
                                                                   {}))):
        with pytest.raises(GradeError, match="holds the grade of another FMU build, channel or "
                                             "profile.*choose another --out"):
            write_grade_scenario(out, changed, channel, started=True)
    with pytest.raises(GradeError, match="--channel 'pitch' must be one of depth, heading"):
        grade_scenario_text(fmu, "pitch")
    with pytest.raises(GradeError, match="--profile 'depth-step'.*has no component "
                                         "'controller_heading'"):
        grade_scenario_text(fmu, "heading", "depth-step")


def test_the_users_row_flies_learning_pps_vehicles_and_the_nominal_seeds(tmp_path):
    fmu = _user(tmp_path, {})
    path = write_grade_scenario(tmp_path, fmu, "depth")
    spec = vehicle_spec(path, fmu, "controller_depth", "autonomous")
    reference = load_campaign(VEHICLE_SPEC)
    assert spec.scenario == str(path) and spec.name == "grade-Mine"
    assert plan_runs(spec)[:20] == plan_runs(reference)[:20]  # the same draws and seeds
    assert fmu.sha256 in spec.description  # another build is another plan
    nominal = plan_runs(nominal_spec(spec))
    assert [run["seed"] for run in nominal] == list(NOMINAL_SEEDS) == [1, 2, 3, 4, 5]
    from seasquirt.campaign.spec import base_scenario
    assert base_scenario(nominal_spec(spec)).experiment.stop_time == 480.0  # the mission's own
    assert base_scenario(nominal_spec(spec, 30.0)).experiment.stop_time == 30.0
    assert [label for label, _ in builtin_rows()] == ["PP", "LQG", "SM", "baseline"]


def _table(late_steps, met, every, envelope, error=""):
    """A campaign row of strings; heading 4 steps, 3 in spec (none if the run has an error)."""
    return {"run": "0", "depth.late_steps": str(late_steps), "depth.late_steps_in_spec": str(met),
            "depth.late_all_in_spec": str(every), "depth.envelope_exceedance": str(envelope),
            "heading.late_steps": "" if error else "4",
            "heading.late_steps_in_spec": "" if error else "3",
            "non_finite_values": "" if error else "0", "error": error}


def test_the_counts_are_the_learning_summarys_with_null_for_nan():
    rows = [_table(4, 4, 1.0, 0.0), _table(4, 2, 0.0, 0.7), _table("nan", "nan", "nan", "nan",
                                                                   "run timed out after 3 s")]
    summary = row_summary("Mine", "grade-Mine", rows)
    count = counts(summary)
    assert count == {"runs": 3, "failed_runs": 1, "non_finite_runs": 0, "depth_steps": 8,
                     "depth_steps_in_spec": 6, "vehicles_every_depth_step": 1,
                     "heading_steps": 8, "heading_steps_in_spec": 6,
                     "depth_envelope_max": 0.7}
    assert tuple(count) == COUNT_KEYS
    empty = counts(row_summary("Mine", "grade-Mine", [_table(0, 0, "nan", "nan")]))
    assert empty["vehicles_every_depth_step"] is None and empty["depth_envelope_max"] is None
    row = json_row(GradeRow("Mine", "grade-Mine", "scenario.toml", "ab" * 32, summary, summary))
    assert {"label", "fmu_sha256", "nominal", *COUNT_KEYS} <= set(row)
    assert row["nominal"] == count and row["label"] == "Mine"
    assert all(not (isinstance(v, float) and math.isnan(v)) for v in row.values())
    assert np.isfinite(row["heading_envelope_max"] or 0.0)
