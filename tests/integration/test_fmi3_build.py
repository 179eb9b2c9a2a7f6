"""``seasquirt build`` makes the FMI 3.0 twins beside the FMI 2.0 FMUs, or not, as asked."""

from __future__ import annotations

import pytest
from fmpy import read_model_description

from seasquirt import build, fmu_runtime

pytestmark = pytest.mark.integration


def test_build_makes_the_twin_in_the_folder_named_plus_3_and_check_validates_both(
        tmp_path, capsys):
    folder = tmp_path / "fmus"
    assert build.main(["--only", "MissionSchedule", "--dest", str(folder), "--check"]) == 0
    twin = tmp_path / "fmus3" / "MissionSchedule.fmu"
    description = read_model_description(str(twin))
    assert (description.fmiVersion, description.modelName) == ("3.0", "MissionSchedule")
    printed = capsys.readouterr().out
    assert f"{folder}:" in printed and f"{tmp_path / 'fmus3'}:" in printed
    assert [line.split() for line in printed.splitlines() if "MissionSchedule" in line] == [
        ["MissionSchedule.fmu", "ok"]] * 2  # fmpy's validate_fmu found nothing in either
    before = twin.stat().st_mtime_ns
    assert build.main(["--only", "MissionSchedule", "--dest", str(folder)]) == 0
    assert twin.stat().st_mtime_ns == before  # up to date: not rebuilt


def test_fmi_2_builds_no_twin(tmp_path):
    assert build.main(["--only", "MissionSchedule", "--dest", str(tmp_path / "fmus"),
                       "--fmi", "2"]) == 0
    assert (tmp_path / "fmus" / "MissionSchedule.fmu").exists()
    assert not (tmp_path / "fmus3").exists()


def test_without_seasquirts_runtime_the_build_says_there_are_no_twins_and_succeeds(
        tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SEASQUIRT_RUNTIME", "pythonfmu")
    fmu_runtime.runtime.cache_clear()
    fmu_runtime.fmi3_runtime.cache_clear()
    try:
        assert build.main(["--only", "MissionSchedule", "--dest", str(tmp_path / "fmus"),
                           "--check"]) == 0
    finally:
        fmu_runtime.runtime.cache_clear()
        fmu_runtime.fmi3_runtime.cache_clear()
    assert "no FMI 3.0 FMUs in" in capsys.readouterr().err
    assert not (tmp_path / "fmus3" / "MissionSchedule.fmu").exists()
