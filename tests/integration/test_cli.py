"""The seasquirt command line: a thin layer whose errors name what is wrong."""

import json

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
