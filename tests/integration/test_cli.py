"""The seasquirt command line: a thin layer whose errors name what is wrong."""

import json
import sys

import pytest

from seasquirt.cli import main

pytestmark = pytest.mark.integration


def test_run_writes_csv_json_log_and_png(tmp_path, capsys, built_fmus):
    code = main(["run", "depth-step", "--out", str(tmp_path), "--stop-time", "20", "--quiet",
                 "--set", "plant.depth_noise_std=0.05", "--seed", "4"])
    assert code == 0
    for suffix in ("csv", "json", "png"):
        assert (tmp_path / f"depth-step.{suffix}").stat().st_size > 0
    assert (tmp_path / "depth-step.log").exists()  # empty: this run logs nothing
    summary = json.loads((tmp_path / "depth-step.json").read_text())
    assert summary["seed"] == 4 and summary["steps_completed"] == 100
    assert summary["parameters"]["plant"]["depth_noise_std"] == 0.05
    assert set(summary["fmus"]) == {"mission", "controller", "plant"}
    assert "depth: 1 command step(s)" in capsys.readouterr().out


def test_misspelt_scenario_key_exits_2_naming_it(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('extends = "depth-step"\n[experiment]\nstop_tim = 3.0\n')
    assert main(["run", str(bad), "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert "'stop_tim'" in error and "did you mean 'stop_time'" in error


def test_unknown_parameter_override_is_named(tmp_path, capsys, built_fmus):
    code = main(["run", "depth-step", "--out", str(tmp_path), "--set", "plant.depht_noise_std=1"])
    assert code == 2
    assert "no parameter 'depht_noise_std'; did you mean 'depth_noise_std'" in capsys.readouterr().err


def test_fmus_lists_ports_with_units(capsys, built_fmus):
    assert main(["fmus"]) == 0
    out = capsys.readouterr().out
    assert "SeaSquirtPlant" in out and "depth_measured [ft] (Real)" in out
    assert "safety_net_active (Boolean)" in out


def test_scenarios_and_plot(tmp_path, capsys, built_fmus):
    assert main(["scenarios"]) == 0
    assert "autonomous" in capsys.readouterr().out
    main(["run", "depth-step", "--out", str(tmp_path), "--stop-time", "10", "--quiet", "--no-plot"])
    png = tmp_path / "again.png"
    assert main(["plot", str(tmp_path / "depth-step.csv"), "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_rejected_parameter_names_the_fmu_parameter_and_value_on_stderr(tmp_path, capsys,
                                                                        built_fmus):
    code = main(["run", "autonomous", "--out", str(tmp_path), "--quiet",
                 "--set", "plant.net_buoyancy=1e308"])
    assert code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    # refused before any FMU is set: the modelDescription's min/max name the range
    assert error.startswith("seasquirt: error: ") and error.endswith(
        "plant.net_buoyancy = 1e+308 is outside its range [-50, 50] lbf (the FMU's min/max)")


def test_run_stopped_by_an_fmu_says_which_when_and_why_on_stderr(tmp_path, capsys, built_fmus):
    # The mission commands 20000 ft at 1 s, outside the estimator's command input range.
    scenario = tmp_path / "deep.toml"
    scenario.write_text('extends = "autonomous"\nname = "deep"\n'
                        '[components.mission.parameters]\nschedule = "0 5 0 0; 1 20000 0 0"\n')
    code = main(["run", str(scenario), "--out", str(tmp_path), "--quiet", "--no-plot",
                 "--stop-time", "5"])
    captured = capsys.readouterr()
    assert code == 1
    stopped = [line for line in captured.err.splitlines() if "run stopped" in line]
    assert len(stopped) == 1, captured.err
    assert stopped[0].startswith("seasquirt: run stopped after 5 of 25 steps: ")
    assert stopped[0].endswith("estimator_depth (SeaSquirtEstimator.fmu): fmi2SetReal at "
                               "t = 1 s returned ERROR: input command = 20000.0 is outside "
                               "[-10000.0, 10000.0]; keeping 5.0")


def test_progress_is_a_line_per_tenth_when_not_a_terminal(tmp_path, capsys, built_fmus):
    assert main(["run", "depth-step", "--out", str(tmp_path), "--stop-time", "10",
                 "--no-plot"]) == 0
    error = capsys.readouterr().err
    assert "\r" not in error
    lines = [line.strip() for line in error.splitlines() if "steps)" in line]
    # 50 steps: a line at 10 %, 20 %, ... 100 %, each on its own line.
    assert lines == [f"{p}% ({p // 2}/50 steps)" for p in range(10, 101, 10)]


def test_the_documented_poor_start_is_logged_at_info_not_as_a_warning(tmp_path, built_fmus):
    assert main(["run", "autonomous", "--out", str(tmp_path), "--stop-time", "4", "--quiet",
                 "--no-plot"]) == 0
    log = (tmp_path / "autonomous.log").read_text().splitlines()
    projected = [line for line in log if "is outside its bounds: projected to" in line]
    # The scenario's initial estimates (0, .5, 0, 0, 0) start b2 below its bound, on purpose.
    assert any(line.startswith("[OK] estimator_depth: ") and
               line.endswith("initial b2 = 0.0 is outside its bounds: projected to 0.001")
               for line in projected), projected
    assert all(line.startswith("[OK]") for line in projected)


@pytest.mark.parametrize("command, module, extra", [
    (["export", "container", "depth-step"], "fmu_manipulation_toolbox", "hosts"),
    (["campaign", "autonomous-mc", "--limit", "1", "--no-plot", "--quiet"], "dask", "campaign"),
])
def test_a_command_of_an_optional_extra_says_which_to_install(tmp_path, capsys, monkeypatch,
                                                               built_fmus, command, module, extra):
    for name in [m for m in sys.modules if m.split(".")[0] == module]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)  # as if not installed
    assert main(command + ["--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert f"needs the Python package {module!r}" in error
    assert f"pip install 'seasquirt-fmi[{extra}]'" in error
