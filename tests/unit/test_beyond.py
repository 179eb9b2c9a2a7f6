"""docs/beyond.md's sections: the gyro's nominal and Monte Carlo rows fly the same gyro; the
turn conditions fly the mission they say; each section's claims read its rows."""

import math

import pytest

from seasquirt.studies.beyond.settings import GYRO_MISSIONS, GYRO_ROWS, gyro_on, gyro_plant
from seasquirt.studies.beyond.turns import at_speed, conditions_note
from seasquirt.campaign import load_campaign
from seasquirt.scenario import apply_overrides, builtin_scenarios, load_scenario


def _pairs(overrides):
    return {key: float(value) for key, value in (o.split("=") for o in overrides)}


def test_the_gyro_campaigns_fix_the_nominal_rows_gyro():
    off, on = (load_campaign(name) for _, name in GYRO_ROWS)
    assert {k: float(v) for k, v in off.fixed.items()} == _pairs(gyro_plant())
    assert {k: float(v) for k, v in on.fixed.items()} == {**_pairs(gyro_plant()),
                                                          **_pairs(gyro_on())}


def test_the_gyro_missions_are_built_in():
    assert {scenario for scenario, _ in GYRO_MISSIONS} <= set(builtin_scenarios())


def test_at_speed_flies_every_row_at_the_cruise_thrust_of_eq_6_2_3():
    flown = apply_overrides(load_scenario("autonomous"), list(at_speed(3.0, {"M_uw": 0.435})))
    base = load_scenario("autonomous").components["mission"].parameters["schedule"]
    rows = [r.split() for r in flown.components["mission"].parameters["schedule"].split(";")]
    base_rows = [r.split() for r in base.split(";") if r.strip()]
    assert [r[:3] for r in rows] == [r[:3] for r in base_rows]
    # 1.68 lbf per thruster at 2 ft/s scales with u^2: 3.78 lbf at 3 ft/s
    assert all(float(r[3]) == pytest.approx(1.68 * (3.0 / 2.0) ** 2) for r in rows)
    assert flown.components["estimator_depth"].parameters["pitch_speed"] == 3.0
    assert flown.components["plant"].parameters["coefficient_overrides"] == \
        "M_uw=0.435; N_uv=-0.05"


def test_at_2_ft_s_the_schedule_is_autonomous_own():
    flown = apply_overrides(load_scenario("autonomous"), list(at_speed(2.0)))
    rows = flown.components["mission"].parameters["schedule"].split(";")
    assert all(float(r.split()[3]) == pytest.approx(1.68) for r in rows)


def test_the_conditions_note_names_the_condition_where_turns_add_most():
    quiet = dict(label="2 ft/s", excursions=[(0.03, 0.03), (0.04, 0.03)], steps=4, in_spec=4,
                 calm_steps=1, calm_in_spec=1)
    fast = dict(label="3 ft/s", excursions=[(0.2, 0.02), (0.15, 0.03)], steps=4, in_spec=0,
                calm_steps=1, calm_in_spec=0)
    note = conditions_note([quiet, fast])
    assert note.startswith("A turn adds most to the hold's own wander at 3 ft/s: 0.15 ft")
    assert "2 of its 2 turns leave a 2 ft step's band, and 0 of its 4" in note
    assert "(0 of the 1 whose hold has no turn)" in note
    assert note.endswith("so the depth loop itself flies that condition worse (below: both, "
                         "and what removes them).")
    fast.update(calm_in_spec=1)
    assert conditions_note([quiet, fast]).endswith("as the hold does without one.")


def test_the_lag_campaigns_fix_the_nominal_rows_lag():
    from seasquirt.studies.beyond.lag import lag_overrides
    from seasquirt.studies.beyond.settings import LAG_ROWS, lag_campaign_time_constant
    for (_, name), mode in zip(LAG_ROWS[1:], ("ignored", "known", "identified")):
        fixed = {k: str(v).lower() for k, v in load_campaign(name).fixed.items()}
        wanted = dict(o.split("=") for o in lag_overrides(lag_campaign_time_constant(), mode))
        assert {k: float(v) if v != "true" else v for k, v in fixed.items()} == \
            {k: float(v) if v != "true" else v for k, v in wanted.items()}
    assert LAG_ROWS[0][1] == "learning-pp"  # the same vehicles without a lag
    with pytest.raises(ValueError, match="lag mode 'told'"):
        lag_overrides(0.5, "told")


def test_the_lag_claims_say_what_the_rows_measured():
    from seasquirt.studies.beyond.lag import lag_claims, lag_note
    from seasquirt.studies.beyond.settings import LAG_SCENARIOS

    def row(tau, mode, met, fitted=(float("nan"), float("nan"))):
        return dict(loop=LAG_SCENARIOS[1][0], time_constant=tau, mode=mode,
                    depth_met=met, depth_steps=20, fitted_depth=fitted[0],
                    fitted_heading=fitted[1])
    lags = [row(0.0, "ignored", 19), row(0.5, "ignored", 10), row(0.5, "known", 18),
            row(0.5, "identified", 4, (1.6, 0.23)), row(0.0, "identified", 4, (0.54, 0.73))]
    claims = lag_claims(lags, [])
    assert [verdict for _, _, verdict in claims] == ["yes", "yes", "no: worse", "no"]
    assert claims[1][1] == "10/20 -> 18/20"
    assert "depth 1.6 s, heading 0.23 s; truth 0.5 s" == claims[3][1]
    assert lag_note(lags).startswith("Late depth steps in spec (of 20), the lag ignored -> "
                                      "fitted: 0.5 s: 10 -> 4. On the nominal vehicle with no "
                                      "lag at all the fit holds 0.54 s (depth) and 0.73 s")


def test_the_speed_claims_and_note_read_the_segments():
    from seasquirt.studies.beyond.speeds import speed_claims, speed_note

    def summary(mode, met):
        return dict(mode=mode, segments=[dict(speed=u, depth_met=m, depth_steps=20,
                                              heading_met=20, heading_steps=20)
                                         for u, m in zip((2.0, 1.0, 3.0, 2.0), met)])
    speeds = [summary("off", (19, 11, 1, 18)), summary("pitch", (19, 17, 0, 18)),
              summary("relearn", (19, 17, 0, 19)), summary("recall", (19, 17, 0, 20))]
    claims = speed_claims(speeds)
    assert [verdict for _, _, verdict in claims] == ["yes", "no: worse", "yes", "yes"]
    assert claims[0][1] == "11/20 -> 17/20 (pitch term told only: 17/20, `relearn`: 17/20)"
    assert claims[-1][1] == "54 -> 55 (`recall` 56)"
    constant = dict(label="1 ft/s", in_spec=19, steps=20)
    assert speed_note(speeds, [constant]).startswith(
        "Flown at 1 ft/s from the start the loop meets 19 of 20 late depth steps (the "
        "turn-induced transients' table); arriving there from 2 ft/s with the 2 ft/s model it "
        "meets 11 of 20, and with only the pitch term told the speed 17")
    assert speed_claims(speeds[:2]) == []


def test_the_speed_campaigns_fly_learning_pps_vehicles_on_the_speed_mission():
    from seasquirt.studies.beyond.settings import SPEED_ROWS, SPEED_SCENARIO, SPEED_SEGMENT
    from seasquirt.studies.beyond.speeds import segment_speeds
    from seasquirt.campaign import plan_runs, scenario_for
    base = plan_runs(load_campaign("learning-pp"))
    for (_, name), mode in zip(SPEED_ROWS, ("off", "recall")):
        spec = load_campaign(name)
        assert plan_runs(spec) == base, name  # the same 1000 vehicles
        assert spec.scenario == SPEED_SCENARIO and spec.segment_length == SPEED_SEGMENT
        flown = scenario_for(spec, plan_runs(spec)[0])
        assert flown.experiment.stop_time == 4 * SPEED_SEGMENT
        for channel in ("depth", "heading"):
            assert flown.components[f"estimator_{channel}"].parameters["speed_schedule"] == mode
    assert segment_speeds() == pytest.approx([2.0, 1.0, 3.0, 2.0], rel=1e-3)


def test_the_speed_campaign_claims_compare_recall_with_off_per_segment():
    from seasquirt.studies.beyond.settings import SPEED_ROWS
    from seasquirt.studies.beyond.speeds import speed_campaign_claims, speed_campaign_table

    def row(name, shares, vehicles):
        return dict(label=name, spec=name, runs=200, failed=0, segments=[
            dict(depth=dict(steps=800, steps_in_spec=round(800 * share), step_share=share,
                            vehicle_share=vehicle),
                 heading=dict(steps=800, steps_in_spec=800, step_share=1.0, vehicle_share=1.0))
            for share, vehicle in zip(shares, vehicles)])
    (_, off), (_, recall) = SPEED_ROWS
    rows = [row(off, (0.80, 0.44, 0.09, 0.79), (0.45, 0.1, 0.0, 0.4)),
            row(recall, (0.80, 0.70, 0.04, 0.80), (0.45, 0.4, 0.0, 0.48))]
    claims = speed_campaign_claims(rows)
    assert [verdict for _, _, verdict in claims] == ["yes", "no: worse", "no change"]
    assert "segment 2 (1 ft/s)" in claims[0][0]
    assert claims[0][1].startswith("44.0 % -> 70.0 % (+-1.6); vehicles meeting every one "
                                   "10.0 % -> 40.0 %")
    table = speed_campaign_table(rows)
    assert "| Monte Carlo, 200 vehicles | segment 1: 2 ft/s" in table
    assert "| 352/800 (44.0 %) / 10.0 % |" in table and table.endswith("| 3200/3200 | 0 |")
    assert speed_campaign_claims(rows[:1]) == [] and speed_campaign_table([]) == "Not measured."


def test_autonomous_fast_is_autonomous_at_3_ft_s():
    fast = load_scenario("autonomous-fast")
    flown = apply_overrides(load_scenario("autonomous"), list(at_speed(3.0)))
    for component in ("mission", "estimator_depth", "plant", "controller_heading"):
        wanted = dict(flown.components[component].parameters)
        got = dict(fast.components[component].parameters)
        if component == "mission":  # the same rows, written over lines
            got["schedule"] = " ".join(got["schedule"].split())
            wanted["schedule"] = " ".join(wanted["schedule"].split())
        assert got == wanted, component
    assert fast.experiment == flown.experiment


def test_the_fast_campaigns_fly_learning_pps_vehicles_with_one_option_more_each():
    from seasquirt.campaign import plan_runs
    from seasquirt.studies.beyond.settings import FAST_ROWS
    base = plan_runs(load_campaign("learning-pp"))
    fixed = [load_campaign(name).fixed for _, name in FAST_ROWS]
    for _, name in FAST_ROWS:
        spec = load_campaign(name)
        assert spec.scenario == "autonomous-fast" and plan_runs(spec) == base, name
    assert fixed[0] == {}
    assert fixed[1] == {"controller_heading.mixing_priority": "speed"}
    assert fixed[2] == {**fixed[1], "estimator_depth.pitch_rate_feedback": 1.0}


def test_trim_at_rest_is_the_closed_form_of_buoyancy_and_heave_drag():
    from seasquirt.studies.beyond.settings import TRIM_STEP
    from seasquirt.studies.beyond.turns import trim_at_speed
    from seasquirt_fmus.plant.sixdof import CALIBRATED
    buoyancy = load_scenario("autonomous").components["plant"].parameters["net_buoyancy"]
    trim = trim_at_speed(0.0)
    # at rest the thruster holds B - W, and 1 lbf more sinks the vehicle at the speed
    # where the heave drag Z_w|w| w^2 takes it: sqrt(1 / 3.49) (to 0.5 %: the step's
    # moment about the c.g. pitches the hull by a fraction of a degree)
    assert trim["hold"] == pytest.approx(buoyancy, abs=1e-4)
    assert trim["rate"] == pytest.approx(math.sqrt(TRIM_STEP / -CALIBRATED.Z_ww) / TRIM_STEP,
                                         rel=5e-3)


def test_the_fast_claims_read_the_cases_and_rows():
    from seasquirt.studies.beyond.fast import fast_claims, fast_table
    from seasquirt.studies.beyond.settings import FAST_ROWS

    def case(speed, mixing, rate, met, turns, slowest=2.9):
        return dict(speed=speed, mixing=mixing, rate=rate, depth_met=met, depth_steps=20,
                    heading_met=20, heading_steps=20, excursions=turns, slowest=slowest)
    fast = [case(3.0, "heading (the thesis's)", "w (`autonomous-fast`)", 0, [0.2, 0.25], 2.2),
            case(3.0, "speed", "w", 10, [0.02, 0.01]),
            case(3.0, "speed", "w + pitch rate", 19, [0.02]),
            case(2.0, "heading (the thesis's)", "w", 19, []),
            case(2.0, "heading (the thesis's)", "w + pitch rate", 16, [])]

    def row(name, share):
        return dict(label=name, spec=name, runs=200, failed=0,
                    depth=dict(steps=800, steps_in_spec=round(800 * share), step_share=share,
                               vehicle_share=0.1),
                    heading=dict(steps=800, steps_in_spec=800, step_share=1.0,
                                 vehicle_share=1.0))
    rows = [row(name, share) for (_, name), share in zip(FAST_ROWS, (0.05, 0.4, 0.7))]
    claims = fast_claims(fast, rows)
    assert [verdict for _, _, verdict in claims] == ["yes", "yes", "yes", "yes", "no: worse"]
    assert claims[0][1] == "0.225 -> 0.015 ft; lowest surge speed 2.2 -> 2.9 ft/s"
    assert claims[2][1] == "0/20 -> 10/20 -> 19/20"
    assert claims[3][1] == "5.0 % -> 40.0 % -> 70.0 % (+-1.6)"
    assert claims[4][0].endswith("at 2 ft/s too (nominal)") and claims[4][1] == "19/20 -> 16/20"
    table = fast_table(fast, rows)
    assert "| 3 | speed | w + pitch rate | 19/20 | 20/20 | 0.02 / 0.02 | 2.9 |" in table
    assert "| Monte Carlo at 3 ft/s, 200 vehicles |" in table


def test_the_nominal_flights_come_back_in_order_from_the_worker_processes():
    from seasquirt.studies.beyond.pool import run_jobs
    jobs = [(pow, (2, k), {}) for k in range(6)] + [(round, (2.567,), {"ndigits": 1})]
    assert run_jobs(jobs, 2) == run_jobs(jobs, 1) == [1, 2, 4, 8, 16, 32, 2.6]
