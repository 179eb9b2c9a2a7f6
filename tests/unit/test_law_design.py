"""The depth law's design study: same vehicles as the learning study, choice by its judge."""

import math

import pytest

from seasquirt.campaign.plan import plan_runs
from seasquirt.campaign.spec import load_campaign
from seasquirt.studies.law_design import _ablation, choose, design_spec, report
from seasquirt.studies.law_designs import (AS_FLOWN, FIXED_PD, LAWS, LQG_DESIGNS, PAIRS,
                                           SM_DESIGNS, additions)


def _summary(label, depth_share, vehicles, heading=1.0, thrust=0.2, envelope=0.0):
    return {"label": label, "runs": 200, "non_finite": 0, "thrust_holds_std_median": thrust,
            "thrust_actual_std_median": 2 * thrust,
            "heading": {"step_share": heading},
            "depth": {"step_share": depth_share, "vehicle_share": vehicles, "steps": 800,
                      "steps_in_spec": int(800 * depth_share), "envelope_max": envelope}}


def test_every_design_flies_the_learning_vehicles_with_only_its_fixed_values_changed():
    reference = plan_runs(load_campaign("learning-pp"))
    for design in PAIRS + additions(PAIRS[3]) + LQG_DESIGNS + SM_DESIGNS + (FIXED_PD,):
        spec = design_spec(design)
        assert [run["values"] for run in plan_runs(spec)] == [r["values"] for r in reference]
        for key, value in design.fixed.items():
            assert spec.fixed[key] == value
        # the heading law and the gate stay as flown whatever the FMUs' defaults become
        for key, value in AS_FLOWN[design.base].items():
            assert spec.fixed[key] == value
    assert "autonomous-fixed-pd" in design_spec(FIXED_PD).scenario
    assert "autonomous-lqg" in design_spec(LQG_DESIGNS[0]).scenario


def test_each_laws_first_design_is_the_thesiss_and_the_names_are_unique():
    assert PAIRS[0].fixed == {"controller_depth.pole_1": 0.7, "controller_depth.pole_2": 0.8}
    assert LQG_DESIGNS[0].fixed == {"controller_depth.q1": 4.0, "controller_depth.q2": 1.0,
                                    "controller_depth.r": 0.15}
    assert SM_DESIGNS[0].fixed == {"controller_depth.lambda_slope": 1.0,
                                   "controller_depth.mu": 0.9}
    names = [d.name for law in LAWS.values() for d in law.designs]
    assert len(set(names)) == len(names)


def test_the_lqg_weights_place_the_poles_their_labels_say_on_the_identified_model():
    """The discrete Riccati equation (scipy) on eq. 3.2.4 at a1 = .9, b1 = .002, b2 = .02."""
    import numpy as np
    import scipy.linalg

    a = np.array([[1.0, 0.2], [0.0, 0.9]])
    b = np.array([[0.002], [0.02]])
    poles = {}
    for design in LQG_DESIGNS:
        q1, q2, r = (design.fixed[f"controller_depth.{k}"] for k in ("q1", "q2", "r"))
        p = scipy.linalg.solve_discrete_are(a, b, np.diag([q1, q2]), np.array([[r]]))
        k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
        poles[design.name] = sorted(abs(np.linalg.eigvals(a - b @ k)))
    assert np.allclose(poles["design-lqg-250-500"], [0.32, 0.86], atol=0.02)
    assert np.allclose(poles["design-lqg-160-320"], [0.40, 0.86], atol=0.02)
    assert np.allclose(poles["design-lqg-80-160"], [0.52, 0.86], atol=0.02)
    assert np.allclose(poles["design-lqg-40-80"], [0.63, 0.86], atol=0.02)


def test_the_sm_designs_place_the_surface_and_layer_poles_their_labels_say():
    from seasquirt_fmus.controller.sliding_mode import boundary_layer_pole

    expected = {"design-sm-80-70": (0.8, 0.7), "design-sm-86-50": (0.86, 0.5),
                "design-sm-86-40": (0.86, 0.4), "design-sm-86-30": (0.86, 0.3),
                "design-sm-80-30": (0.8, 0.3)}
    for design in SM_DESIGNS:
        surface = 1.0 - design.fixed["controller_depth.lambda_slope"] * 0.2
        layer = boundary_layer_pole(design.fixed["controller_depth.mu"], 0.1, 0.5)
        assert (surface, layer) == pytest.approx(expected[design.name], abs=0.005)


def test_the_choice_takes_the_most_depth_steps_among_designs_meeting_the_other_targets():
    found = [_summary("a", 0.80, 0.45), _summary("b", 0.92, 0.70, thrust=0.35),
             _summary("c", 0.88, 0.60), _summary("d", 0.88, 0.65),
             _summary("e", 0.95, 0.90, heading=0.90), _summary("f", 0.97, 0.9, envelope=0.6)]
    # b is too rough in the holds, e loses heading steps, f leaves the envelope;
    # c and d tie on depth steps, d has more vehicles on every step
    assert choose(found)["label"] == "d"
    assert choose([_summary("x", 0.5, 0.1, thrust=1.0)])["label"] == "x"  # none eligible
    assert math.isclose(choose(found)["depth"]["step_share"], 0.88)


def test_the_ablation_undoes_one_change_at_a_time_toward_the_thesiss_design():
    bare = additions(PAIRS[3])[2]
    assert bare.name == "design-pp-86-30-bare"
    steps = _ablation(bare.label, PAIRS + additions(PAIRS[3]))
    assert [s.name for s in steps] == ["design-pp-86-30-bare", "design-pp-86-30-notrim",
                                       "design-pp-86-30", "design-pp-70-80", "design-fixed-pd"]
    for before, after in zip(steps, steps[1:-1]):
        assert len(set(before.fixed.items()) - set(after.fixed.items())) >= 1


def test_the_choice_flies_the_nominal_mission_best_first_and_takes_the_first_that_passes():
    found = [_summary("a", 0.80, 0.45), _summary("b", 0.82, 0.50), _summary("c", 0.81, 0.5)]
    tried = []

    def nominal_of(summary):
        tried.append(summary["label"])
        return {"passes": summary["label"] == "a"}

    assert choose(found, nominal_of)["label"] == "a"
    assert tried == ["b", "c", "a"]

    def none_passes(summary):  # b fails a fault, a misses one step, c two
        steps = {"a": 59, "b": 53, "c": 58}[summary["label"]]
        return {"passes": False, "depth_in_spec": steps, "thrust_holds_max": 0.2}

    assert choose(found, none_passes)["label"] == "a"


def test_the_report_says_when_no_design_met_the_other_targets():
    rough = [_summary("a", 0.80, 0.45, thrust=0.5), _summary("b", 0.82, 0.50, thrust=0.6),
             _summary("fixed PD", 0.77, 0.40, thrust=0.5)]
    text = "\n".join(report("PP", rough, choose(rough[:-1]), None, 200))
    assert "Chosen: **b**: no design meets the other targets" in text
    smooth = [_summary("a", 0.80, 0.45), _summary("b", 0.82, 0.50, thrust=0.6),
              _summary("fixed PD", 0.77, 0.40)]
    assert "Chosen: **a**: 1 of 2 designs meet the other targets." in "\n".join(report(
        "PP", smooth, choose(smooth[:-1]), None, 200))


def test_the_additions_take_out_the_feedforward_and_the_trim_on_the_pair_alone():
    pair = PAIRS[5]
    no_feedforward, no_trim, neither = additions(pair)
    assert no_feedforward.fixed == {**pair.fixed, "controller_depth.feedforward": False}
    assert no_trim.fixed == {**pair.fixed, "controller_depth.hold_integral_time": 0.0}
    assert neither.fixed == {**no_feedforward.fixed, **no_trim.fixed}
    assert additions(PAIRS[0])[0].label == "PP, the thesis's poles .7 / .8, no feedforward"
    assert len({d.name for d in PAIRS}) == len(PAIRS)


def test_a_fault_is_flown_with_each_laws_loop_by_layering_the_scenarios():
    from seasquirt.studies.law_design import _layered

    for key, fmu in (("lqg", "LQGController"), ("sm", "SlidingModeController")):
        fault = LAWS[key].nominal_scenarios[-1]
        scenario = _layered(fault)
        assert scenario.components["controller_depth"].fmu == fmu
        assert scenario.components["controller_heading"].fmu == fmu
        assert scenario.components["plant"].parameters["buoyancy_events"] == "100:-2"
    assert _layered("fault-buoyancy-jump").components["controller_depth"].fmu == \
        "PolePlacementController"
