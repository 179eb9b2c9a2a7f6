"""The depth law's design study: same vehicles as the learning study, choice by its judge."""

import math

from seasquirt.campaign.plan import plan_runs
from seasquirt.campaign.spec import load_campaign
from seasquirt.studies.law_design import (FIXED_PD, PAIRS, _ablation, additions, choose,
                                          design_spec, report)


def _summary(label, depth_share, vehicles, heading=1.0, thrust=0.2, envelope=0.0):
    return {"label": label, "runs": 200, "non_finite": 0, "thrust_holds_std_median": thrust,
            "thrust_actual_std_median": 2 * thrust,
            "heading": {"step_share": heading},
            "depth": {"step_share": depth_share, "vehicle_share": vehicles, "steps": 800,
                      "steps_in_spec": int(800 * depth_share), "envelope_max": envelope}}


def test_every_design_flies_the_learning_vehicles_with_only_its_fixed_values_changed():
    reference = plan_runs(load_campaign("learning-pp"))
    for design in PAIRS + additions(PAIRS[3]) + (FIXED_PD,):
        spec = design_spec(design)
        assert [run["values"] for run in plan_runs(spec)] == [r["values"] for r in reference]
        for key, value in design.fixed.items():
            assert spec.fixed[key] == value
    assert "autonomous-fixed-pd" in design_spec(FIXED_PD).scenario


def test_the_choice_takes_the_most_depth_steps_among_designs_meeting_the_other_targets():
    found = [_summary("a", 0.80, 0.45), _summary("b", 0.92, 0.70, thrust=0.35),
             _summary("c", 0.88, 0.60), _summary("d", 0.88, 0.65),
             _summary("e", 0.95, 0.90, heading=0.90), _summary("f", 0.97, 0.9, envelope=0.6)]
    # b is too rough in the holds, e loses heading steps, f leaves the envelope;
    # c and d tie on depth steps, d has more vehicles on every step
    assert choose(found)["label"] == "d"
    assert choose([_summary("x", 0.5, 0.1, thrust=1.0)])["label"] == "x"  # none eligible
    assert math.isclose(choose(found)["depth"]["step_share"], 0.88)


def test_the_ablation_undoes_one_change_at_a_time_toward_the_default():
    bare = additions(PAIRS[3])[2]
    assert bare.name == "design-pp-86-30-bare"
    steps = _ablation(bare.label)
    assert [s.name for s in steps] == ["design-pp-86-30-bare", "design-pp-86-30-notrim",
                                       "design-pp-86-30", "design-pp-default", "design-fixed-pd"]
    for before, after in zip(steps, steps[1:-1]):
        assert len(set(before.fixed.items()) - set(after.fixed.items())) >= 1


def test_the_report_says_when_no_design_met_the_other_targets():
    rough = [_summary("a", 0.80, 0.45, thrust=0.5), _summary("b", 0.82, 0.50, thrust=0.6),
             _summary("fixed PD", 0.77, 0.40, thrust=0.5)]
    text = report(rough, choose(rough[:-1]), None, 200)
    assert "Chosen: **b**: no design meets the other targets" in text
    smooth = [_summary("a", 0.80, 0.45), _summary("b", 0.82, 0.50, thrust=0.6),
              _summary("fixed PD", 0.77, 0.40)]
    assert "Chosen: **a**: 1 of 2 designs meet the other targets." in report(
        smooth, choose(smooth[:-1]), None, 200)


def test_the_additions_take_out_the_feedforward_and_the_trim_on_the_pair_alone():
    pair = PAIRS[5]
    no_feedforward, no_trim, neither = additions(pair)
    assert no_feedforward.fixed == {**pair.fixed, "controller_depth.feedforward": False}
    assert no_trim.fixed == {**pair.fixed, "controller_depth.hold_integral_time": 0.0}
    assert neither.fixed == {**no_feedforward.fixed, **no_trim.fixed}
    assert additions(PAIRS[0])[0].label == "PP as it is, no feedforward"
    assert len({d.name for d in PAIRS}) == len(PAIRS)
