"""Study computations: closed forms, tables, CSV backing; fast, no FMUs."""

import argparse
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import lfilter

from seasquirt.results import Result
from seasquirt.scenario import load_scenario
from seasquirt.studies import STUDIES, register, write_replication, run_study
from seasquirt.studies.chapter3 import (NO_BUOYANCY, bang_bang, linear_bang_bang_closed_form,
                                        minimum_time_move, pp_step_response)
from seasquirt.studies.safety_net_limits import TABLE_6_1, safety_net_segment_metrics
from seasquirt.studies.common import (Claim, first_time_within, read_columns, variant,
                                      write_columns)
from seasquirt.studies.identification import (LINEAR_TRUE, LinearKalmanIdentifier,
                                              linear_plant, prbs)
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED


# -- response-bound ---------------------------------------------------------------------
def test_bang_bang_matches_the_linear_closed_form():
    linear = replace(NO_BUOYANCY, a2=0.0)
    for n_up, n_down in ((12, 6), (11, 3), (5, 0)):
        d, w = bang_bang([5.0] * n_up + [-5.0] * n_down, linear)
        d_closed, w_closed = linear_bang_bang_closed_form(n_up, n_down, 0.9, 0.002, 0.02)
        assert d[-1] == pytest.approx(d_closed, rel=1e-12)
        assert w[-1] == pytest.approx(w_closed, rel=1e-12, abs=1e-15)


def test_thesis_schedule_reaches_one_foot_at_3_6_s_but_not_at_rest():
    # Section 3.2: 2.4 s at +5 lbf then 1.2 s at -5 lbf = 3.6 s
    d, w = bang_bang([5.0] * 12 + [-5.0] * 6)
    assert len(d) - 1 == round(3.6 / 0.2)
    assert abs(d[-1] - 1.0) < 0.05  # within the 5 % band at 3.6 s
    assert w[-1] < -0.2  # ... but moving back up at ~0.25 ft/s
    # terminal rate of eq. 2.2.2 at +5 lbf: b2 u / (1 - a1) for small a2 effect bound
    _, w_long = bang_bang([5.0] * 200)
    a1, a2, b2 = DEPTH_IDENTIFIED.a1, DEPTH_IDENTIFIED.a2, DEPTH_IDENTIFIED.b2
    # fixed point w = a1 w + a2 w^2 + 5 b2  ->  a2 w^2 - (1 - a1) w + 5 b2 = 0
    expected = ((1 - a1) - math.sqrt((1 - a1) ** 2 - 4 * a2 * 5 * b2)) / (2 * a2)
    assert w_long[-1] == pytest.approx(expected, rel=1e-9)


def test_minimum_time_move_is_rest_to_rest_and_minimal():
    n, u = minimum_time_move()
    d, w = bang_bang(u)
    assert n == 15  # 3.0 s, below the thesis's 3.6 s
    assert np.all(np.abs(u) <= 5.0 + 1e-9)
    assert d[-1] == pytest.approx(1.0, abs=1e-4)
    assert abs(0.2 * w[-1]) < 1e-4
    # one sample fewer cannot end at rest at 1 ft even with the best two-phase guess
    best = min(abs(bang_bang([5.0] * k + [-5.0] * (14 - k))[0][-1] - 1.0)
               + abs(bang_bang([5.0] * k + [-5.0] * (14 - k))[1][-1]) for k in range(15))
    assert best > 1e-3


# -- pole-placement-step ------------------------------------------------------------------
def test_pole_placement_step_has_the_requested_poles_and_no_overshoot():
    depth, _, (k1, k2) = pp_step_response()
    assert (k1, k2) == pytest.approx((14.2857, 18.5714), rel=1e-4)
    a = np.array([[1.0, 0.2], [0.0, 0.9]]) - np.outer([0.002, 0.02], [k1, k2])
    assert sorted(np.linalg.eigvals(a).real) == pytest.approx([0.7, 0.8])
    assert depth.max() <= 1.0 + 1e-12
    assert depth[-1] == pytest.approx(1.0, abs=1e-6)
    # response to a pole pair .7, .8: error ~ 0.8^n, within 5 % after ~3.6 s
    assert first_time_within(np.arange(len(depth)) * 0.2, depth, 1.0, 0.05) == \
        pytest.approx(3.6, abs=0.21)


# -- identification ----------------------------------------------------------------------
def test_linear_plant_is_eq_4_1_1():
    rng = np.random.default_rng(0)
    u = prbs(rng, 300)
    assert set(np.unique(u)) == {-1.0, 1.0}
    # y(N) - 1.5 y(N-1) + .7 y(N-2) = u(N-1) + .5 u(N-2)
    expected = lfilter([0.0, 1.0, 0.5], [1.0, -1.5, 0.7], u)
    assert linear_plant(u) == pytest.approx(expected, abs=1e-9)


def test_linear_kalman_identifier_finds_the_plant_without_noise():
    rng = np.random.default_rng(1)
    u = prbs(rng, 500)
    y = linear_plant(u)
    kf = LinearKalmanIdentifier(r=1e-4)
    for k in range(1, len(y)):
        theta = kf.step(y[k], u[k - 1], u[k - 2] if k >= 2 else 0.0)
    assert np.linalg.norm(theta - LINEAR_TRUE) < 1e-2


# -- common -----------------------------------------------------------------------------
def test_claim_text_is_formatted_from_its_values_and_holds_is_checked():
    claim = Claim("c", "Fig. 1", "{x:.2f} s", "yes", values={"x": 3.14159})
    assert claim.measured_text() == "3.14 s"
    with pytest.raises(ValueError, match="holds"):
        Claim("c", "w", "m", "maybe")


def test_columns_round_trip(tmp_path):
    path = write_columns(tmp_path / "a.csv", {"t": [0.0, 0.2], "name": ["PP", "SM"]})
    columns = read_columns(path)
    assert columns == {"t": [0.0, 0.2], "name": ["PP", "SM"]}
    with pytest.raises(ValueError, match="unequal"):
        write_columns(tmp_path / "b.csv", {"t": [0.0], "u": [1.0, 2.0]})


def test_variant_changes_parameters_fmus_and_rewires_an_input():
    base = load_scenario("tethered-pp")
    changed = variant(base, "x", stop_time=10.0, parameters={"plant": {"net_buoyancy": 1.0}},
                      fmus={"controller_depth": "LQGController"},
                      connections=[("plant.depth_measured", "controller_depth.state_estimate")])
    assert changed.experiment.stop_time == 10.0
    assert changed.components["plant"].parameters["net_buoyancy"] == 1.0
    assert base.components["plant"].parameters["net_buoyancy"] == 0.25  # base untouched
    assert changed.components["controller_depth"].fmu == "LQGController"
    targets = [c.target for c in changed.connections]
    assert targets.count("controller_depth.state_estimate") == 1
    dropped = variant(base, remove=("estimator_depth", "controller_depth"))
    assert set(dropped.order) == {"mission", "plant"}
    assert all("estimator" not in c.source + c.target for c in dropped.connections)


def test_tethered_scenarios_are_depth_only_with_the_three_laws():
    laws = {"tethered-pp": "PolePlacementController", "tethered-lqg": "LQGController",
            "tethered-sm": "SlidingModeController"}
    for name, fmu in laws.items():
        scenario = load_scenario(name)
        assert scenario.components["controller_depth"].fmu == fmu
        targets = {c.target for c in scenario.connections}
        assert "plant.thrust_port" not in targets and "plant.thrust_starboard" not in targets


def test_first_time_within():
    t = np.arange(10.0)
    y = np.array([0, 0.5, 0.97, 1.2, 0.99, 1.0, 1.0, 1.0, 1.0, 1.0])
    assert first_time_within(t, y, 1.0, 0.05) == 4.0
    assert first_time_within(t, y, 1.0, 0.05, stay=False) == 2.0
    assert math.isnan(first_time_within(t, np.zeros(10), 1.0, 0.05))


def test_safety_net_segment_metrics_on_a_synthetic_result():
    time = np.arange(5) * 0.2
    names = ["controller_heading.robust_active", "plant.heading", "mission.heading_command"]
    data = np.column_stack([[1, 1, 0, 0, 0], [179.0, -179.0, 10.0, 12.0, 10.0],
                            [-179.0, 179.0, 10.0, 10.0, 10.0]])
    m = safety_net_segment_metrics(Result(time, names, [""] * 3, data.astype(float)))
    assert m["robust_share"] == pytest.approx(0.4)
    assert m["mean_abs_error"] == pytest.approx((2 + 2 + 0 + 2 + 0) / 5)  # wrapped
    assert [row[2] for row in TABLE_6_1] == [0.05, 0.2, 3.0, 6.0, 10.0]  # Table 6.1


# -- the command and the report ------------------------------------------------------------
def test_study_command_is_registered():
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["study", "all", "--workers", "1", "--out", "x"])
    assert args.name == "all" and args.workers == 1
    assert callable(args.func)
    with pytest.raises(SystemExit):
        parser.parse_args(["study", "no-such-study"])


def test_in_process_studies_write_a_table_backed_by_their_csv(tmp_path):
    out, docs = tmp_path / "out", tmp_path / "docs"
    for name in ("response-bound", "pole-placement-step"):
        run_study(name, out, docs)
    path = write_replication(out, docs)
    text = path.read_text()
    claims = read_columns(out / "response-bound" / "response-bound-claims.csv")
    # the measured text of every row is in the document, formatted from the CSV values
    for measured in set(claims["measured"]):
        assert measured.replace("|", "\\|") in text
    values = dict(zip(claims["key"], claims["value"]))
    assert f"{values['t_min']:.1f} s" in text
    trajectories = read_columns(out / "response-bound" / "response-bound-trajectories.csv")
    assert trajectories["thesis_depth [ft]"][18] == pytest.approx(values["d_end"])
    assert "](figures/response-bound-moves.png)" in text
    assert (docs / "figures" / "response-bound-moves.png").stat().st_size < 200_000
    for name in STUDIES:
        assert f"[{name}]" in text  # the index lists every study, run or not


def test_thesis_loop_keeps_eq_2_2_2_alone_even_where_the_scenario_reads_the_pitch():
    from seasquirt.studies.common import thesis_loop
    scenario = load_scenario("autonomous")
    assert scenario.components["estimator_depth"].parameters["pitch_speed"] > 0.0
    thesis = thesis_loop(scenario)
    assert thesis.components["estimator_depth"].parameters["pitch_speed"] == 0.0
    assert "pitch_speed" not in thesis.components["estimator_heading"].parameters
    baseline = load_scenario("autonomous-baseline").components["estimator_depth"].parameters
    assert baseline["pitch_speed"] == 0.0
