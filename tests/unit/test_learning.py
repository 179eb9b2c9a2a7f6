"""The learning study's specs (same vehicles in every row) and its aggregation and report."""

import math

import numpy as np
import pytest

from seasquirt.campaign import load_campaign, plan_runs, scenario_for
from seasquirt.studies.learning import ROWS, learning_spec, row_summary, write_report


def test_every_row_draws_the_same_1000_vehicles():
    plans = {name: plan_runs(load_campaign(name)) for _, name in ROWS}
    first = plans["learning-pp"]
    assert len(first) == 1000
    for name, plan in plans.items():
        assert plan == first, name
    values = np.array([[r["values"]["plant.net_buoyancy"],
                        r["values"]["plant.vertical_forward_setpoint_error"]] for r in first])
    assert values[:, 0].min() >= -0.2 and values[:, 0].max() <= 0.5
    assert values[:, 1].min() >= 0.0 and values[:, 1].max() <= 2.7
    assert values[:, 1].min() < 0.1 and values[:, 1].max() > 2.6  # the whole range
    assert np.count_nonzero(np.abs(values[:, 0] - 0.07) < 0.05) > 100  # near hold thrust 0


def test_rows_fly_their_controllers():
    fmus = {}
    for label, name in ROWS:
        spec = load_campaign(name)
        scenario = scenario_for(spec, plan_runs(spec)[0])
        fmus[label] = (scenario.components["controller_depth"].fmu,
                       scenario.components["controller_heading"].fmu)
        assert spec.stop_time == 600.0 and spec.ceiling == (label == "ceiling")
    assert fmus["PP"] == fmus["baseline"] == fmus["ceiling"] == (
        "PolePlacementController",) * 2
    assert fmus["LQG"] == ("LQGController",) * 2 and fmus["SM"] == ("SlidingModeController",) * 2
    baseline = scenario_for(load_campaign("learning-baseline"),
                            plan_runs(load_campaign("learning-baseline"))[0])
    assert baseline.components["controller_depth"].parameters["feedforward"] is False
    assert baseline.components["estimator_depth"].parameters["q_forward_error"] == 0.0
    lqg = scenario_for(load_campaign("learning-lqg"), plan_runs(load_campaign("learning-lqg"))[0])
    heading = lqg.components["controller_heading"].parameters
    assert heading["q1"] == pytest.approx(4.0 / 120 ** 2)  # the depth design in heading units


def test_a_stop_time_override_changes_only_the_stop_time():
    spec = learning_spec("learning-pp", stop_time=30.0)
    assert spec.stop_time == 30.0
    assert plan_runs(spec) == plan_runs(load_campaign("learning-pp"))
    assert spec.fingerprint() != load_campaign("learning-pp").fingerprint()


def _row(run, depth_met, depth_steps, learned, envelope, heading_met=4, error=""):
    return {"run": str(run), "depth.late_steps": str(depth_steps),
            "depth.late_steps_in_spec": str(depth_met),
            "depth.late_all_in_spec": repr(float(depth_met == depth_steps)),
            "depth.learned_by": repr(learned), "depth.envelope_exceedance": repr(envelope),
            "heading.late_steps": "4", "heading.late_steps_in_spec": str(heading_met),
            "heading.late_all_in_spec": repr(float(heading_met == 4)),
            "heading.learned_by": "230.0", "heading.envelope_exceedance": "0.0",
            "non_finite_values": "0", "depth.thrust_held_std_late": "0.2",
            "depth.thrust_actual_std_late": "0.1", "error": error}


def test_row_summary_counts_steps_and_vehicles():
    rows = [_row(0, 5, 5, 200.2, 0.0), _row(1, 3, 5, 380.2, 0.7, heading_met=3),
            _row(2, 4, 5, math.nan, 0.1),
            {"run": "3", "error": "SimulationError: boom"}]
    summary = row_summary("PP", "learning-pp", rows)
    assert summary["runs"] == 4 and summary["failed"] == 1
    depth = summary["depth"]
    assert depth["steps"] == 15 and depth["steps_in_spec"] == 12
    assert depth["step_share"] == pytest.approx(0.8)
    assert depth["vehicle_share"] == pytest.approx(0.25)  # the failed run counts as failing
    assert depth["envelope_max"] == pytest.approx(0.7)
    assert depth["envelope_over_share"] == pytest.approx(0.25)
    assert summary["heading"]["step_share"] == pytest.approx(11 / 12)
    assert summary["thrust_held_std_median"] == pytest.approx(0.2)
    assert np.isnan(depth["learned_by"]).sum() == 2
    # Split by step size: of runs 0-2's 15 steps, 6 are of 1 ft and 3 of those meet it.
    for row, (unit, unit_met) in zip(rows, ((2, 2), (2, 0), (2, 1))):
        row["depth.late_unit_steps"], row["depth.late_unit_steps_in_spec"] = str(unit), str(unit_met)
    depth = row_summary("PP", "learning-pp", rows)["depth"]
    assert depth["unit_steps"] == 6 and depth["unit_step_share"] == pytest.approx(0.5)
    assert depth["larger_step_share"] == pytest.approx((12 - 3) / 9)
    # By drawn vehicle property: runs 0 and 1 hold at the dead band's edge, run 2 forward.
    for row, buoyancy in zip(rows, ("0.0", "0.1", "0.3", "0.4")):
        row["plant.net_buoyancy"] = buoyancy
    by_buoyancy = row_summary("PP", "learning-pp", rows)["by_vehicle"]["plant.net_buoyancy"]
    assert by_buoyancy[0][0] == 0 and math.isnan(by_buoyancy[0][1])
    assert by_buoyancy[1] == (2, 0.5) and by_buoyancy[2] == (2, 0.0)
    # Binned by the draws when given: the ideal-sensor row records noise 0 for every
    # vehicle, but bins them by the noise drawn for them, as the other rows do.
    for row in rows:
        row["plant.depth_noise_std"] = "0.0"
    draws = {k: {"plant.depth_noise_std": noise} for k, noise in enumerate((0.01, 0.04, 0.04, 0.03))}
    by_noise = row_summary("ideal sensor", "learning-ideal-sensor", rows,
                           draws=draws)["by_vehicle"]["plant.depth_noise_std"]
    assert [count for count, _ in by_noise] == [1, 1, 2]
    assert by_noise[0][1] == 1.0 and by_noise[2] == (2, 0.0)
    assert [c for c, _ in row_summary("PP", "learning-pp", rows)["by_vehicle"][
        "plant.depth_noise_std"]] == [4, 0, 0]
    ceiling = row_summary("ceiling", "learning-ceiling", [
        {**rows[0], "identification.depth.late_steps": "4",
         "identification.depth.late_steps_in_spec": "4",
         "identification.depth.late_all_in_spec": "1.0"},
        {**rows[1], "identification.depth.late_steps": "4",
         "identification.depth.late_steps_in_spec": "2",
         "identification.depth.late_all_in_spec": "0.0"}])
    assert ceiling["identification"] == {"step_share": 0.75, "vehicle_share": 0.5}
    quiet = row_summary("PP", "learning-pp", [{"run": "0", "depth.late_steps": "0",
                                               "depth.late_all_in_spec": "nan"}])
    assert math.isnan(quiet["depth"]["vehicle_share"])  # no late step: no verdict


def test_report_names_its_run_count_and_the_targets(tmp_path):
    rows = [_row(k, 5, 5, 200.2 + 60 * k, 0.0) for k in range(3)]
    summaries = [row_summary(label, name, rows) for label, name in ROWS]
    path = write_report(summaries, tmp_path)
    text = path.read_text()
    assert path == tmp_path / "learning.md"
    assert "**3 vehicle(s) per row**" in text and "small run" in text
    assert "figures/learning-learned-by.png" in text
    assert (tmp_path / "figures" / "learning-learned-by.png").stat().st_size > 10_000
    assert "depth steps 100.0 % (>= 90 %: met)" in text
    for label, _ in ROWS:
        assert f"| {label} |" in text
    # The same data give the same report, byte for byte.
    first = (path.read_bytes(), (tmp_path / "figures" / "learning-learned-by.png").read_bytes())
    write_report(summaries, tmp_path)
    assert (path.read_bytes(),
            (tmp_path / "figures" / "learning-learned-by.png").read_bytes()) == first


def test_a_segmented_row_sums_each_segment_and_its_vehicles():
    from seasquirt.studies.learning_report import segment_summary

    def row(run, cells, error=""):
        out = {"run": str(run), "error": error}
        for k, (depth_met, depth_steps) in enumerate(cells, start=1):
            out.update({f"segment{k}.depth.late_steps": str(depth_steps),
                        f"segment{k}.depth.late_steps_in_spec": str(depth_met),
                        f"segment{k}.heading.late_steps": "4",
                        f"segment{k}.heading.late_steps_in_spec": "4"})
        return out
    rows = [row(0, [(4, 4), (1, 4)]), row(1, [(3, 4), (4, 4)]), row(2, [(4, 4), (0, 0)]),
            {"run": "3", "error": "FMU error", **{f"segment{k}.{c}.{m}": "" for k in (1, 2)
                                                  for c in ("depth", "heading")
                                                  for m in ("late_steps", "late_steps_in_spec")}}]
    first, second = segment_summary(rows)
    assert (first["depth"]["steps"], first["depth"]["steps_in_spec"]) == (12, 11)
    assert first["depth"]["step_share"] == pytest.approx(11 / 12)
    assert first["depth"]["vehicle_share"] == pytest.approx(2 / 4)  # the failed run counts
    # a vehicle without a late step in the segment does not meet every one of them
    assert second["depth"]["vehicle_share"] == pytest.approx(1 / 4)
    assert second["heading"]["steps"] == 12 and second["heading"]["vehicle_share"] == 0.75
    assert "segments" not in row_summary("PP", "learning-pp", [_row(0, 4, 4, 230.0, 0.0)])
