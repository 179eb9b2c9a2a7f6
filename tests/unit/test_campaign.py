"""Campaign specs, plans and tables, in-process (no FMUs, no cluster)."""

import csv
import math
import textwrap

import numpy as np
import pytest

from seasquirt.campaign import (METRIC_COLUMNS, CampaignError, builtin_campaigns, derived_seed,
                                load_campaign, plan_runs, read_rows, run_metrics, scenario_for)
from seasquirt.campaign.runner import Table
from seasquirt.scenario import builtin_scenarios, load_scenario
from seasquirt_fmus.plant.sixdof import TABLE_A2_1, parse_overrides


def _spec(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


MC = """\
    name = "mc"
    scenario = "autonomous"
    runs = 6
    seed = 11
    stop_time = 30.0
    [parameters]
    "plant.net_buoyancy" = { uniform = [0.0, 0.5] }
    "plant.depth_noise_std" = { values = [0.0, 0.02] }
    [coefficients]
    Z_ww = { uniform = [0.5, 1.5] }
    M_uw = { uniform = [0.5, 1.5] }
"""


def test_builtin_campaigns_load_and_are_not_scenarios():
    specs = builtin_campaigns()
    assert {"autonomous-mc", "buoyancy-grid"} <= set(specs)
    for name in specs:
        load_campaign(name)
    # The scenario listing must not pick the campaign specs up.
    assert not set(specs) & set(builtin_scenarios())


def test_issue_campaign_varies_every_hydrodynamic_coefficient_by_half():
    spec = load_campaign("autonomous-mc")
    runs = plan_runs(spec)
    assert len(runs) == 1000 and spec.stop_time == 600.0
    factors = np.array([[v for k, v in r["values"].items() if k.startswith("coefficient.")]
                        for r in runs])
    assert factors.min() >= 0.5 and factors.max() <= 1.5
    names = [k.split(".", 1)[1] for k in runs[0]["values"] if k.startswith("coefficient.")]
    assert "Z_ww" in names and "N_uv" in names and "Y_T" not in names and "mass" not in names


@pytest.mark.parametrize("text, key", [
    ('name = "x"\nscenario = "autonomous"\nrunz = 3\n', "'runz'"),
    ('scenario = "autonomous"\n[parameters]\n"plant.net_buoyancy" = { uniforn = [0, 1] }\n',
     "'uniforn'"),
    ('scenario = "autonomous"\n[coefficients]\nZ_wq = { uniform = [0.5, 1.5] }\n', "'Z_wq'"),
    ('scenario = "autonomous"\n[parameters]\n"plantt.net_buoyancy" = { values = [0] }\n',
     "'plantt'"),
])
def test_misspelt_key_fails_naming_it(tmp_path, text, key):
    with pytest.raises(CampaignError) as error:
        load_campaign(str(_spec(tmp_path, text)))
    message = str(error.value)
    assert key in message and "spec.toml" in message


def test_misspelt_key_suggests_the_right_one(tmp_path):
    with pytest.raises(CampaignError, match="did you mean 'runs'"):
        load_campaign(str(_spec(tmp_path, 'scenario = "autonomous"\nrunz = 3\n')))


def test_grid_needs_values_and_is_a_product(tmp_path):
    with pytest.raises(CampaignError, match="a grid needs `values`"):
        load_campaign(str(_spec(tmp_path, """\
            scenario = "depth-step"
            method = "grid"
            [parameters]
            "plant.depth_c" = { uniform = [0, 1] }
            """)))
    spec = load_campaign(str(_spec(tmp_path, """\
        scenario = "depth-step"
        method = "grid"
        repeats = 2
        [parameters]
        "plant.depth_c" = { values = [-0.5, 0.0, 0.5] }
        "plant.depth_noise_std" = { values = [0.0, 0.05] }
        """, "grid.toml")))
    runs = plan_runs(spec)
    assert len(runs) == 3 * 2 * 2
    points = {(r["values"]["plant.depth_c"], r["values"]["plant.depth_noise_std"]) for r in runs}
    assert len(points) == 6
    assert len({r["seed"] for r in runs}) == 12  # repeats differ by seed only


def test_plan_is_deterministic_and_per_run(tmp_path):
    spec = load_campaign(str(_spec(tmp_path, MC)))
    first, second = plan_runs(spec), plan_runs(spec)
    assert first == second
    assert [r["seed"] for r in first] == [derived_seed(11, k) for k in range(6)]
    # Run k's draws depend on (seed, k) only: a longer campaign shares its prefix.
    longer = load_campaign(str(_spec(tmp_path, MC.replace("runs = 6", "runs = 9"), "b.toml")))
    assert plan_runs(longer)[:6] == first
    other = load_campaign(str(_spec(tmp_path, MC.replace("seed = 11", "seed = 12"), "c.toml")))
    assert plan_runs(other)[0]["values"] != first[0]["values"]


def test_coefficient_factors_scale_the_scenarios_own_nominal(tmp_path):
    spec = load_campaign(str(_spec(tmp_path, MC)))
    run = plan_runs(spec)[0]
    scenario = scenario_for(spec, run)
    overrides = parse_overrides(scenario.components["plant"].parameters["coefficient_overrides"])
    # autonomous.toml sets M_uw = 0.29 and N_uv = -0.05: M_uw scales 0.29, not Table A2.1's.
    assert overrides["M_uw"] == pytest.approx(0.29 * run["values"]["coefficient.M_uw"])
    assert overrides["Z_ww"] == pytest.approx(TABLE_A2_1.Z_ww * run["values"]["coefficient.Z_ww"])
    assert overrides["N_uv"] == -0.05  # kept from the scenario
    assert scenario.components["plant"].parameters["net_buoyancy"] == \
        run["values"]["plant.net_buoyancy"]
    assert scenario.experiment.seed == run["seed"] and scenario.experiment.stop_time == 30.0


@pytest.mark.parametrize("plant_parameters, m_uw", [
    ("", 0.29),  # the plant's default set: calibrated, the vehicle the thesis flew
    ('coefficient_set = "table_a2_1"', 1.57),  # Table A2.1 as printed, when asked for
    ("coefficient_set = 2", 1.57),  # the same set by its item's value
    ('coefficient_set = "table_a2_1"\ncoefficient_overrides = "M_uw=0.5"', 0.5)])
def test_factors_scale_the_coefficient_set_the_plant_flies(tmp_path, plant_parameters, m_uw):
    scenario = _spec(tmp_path, f"""\
        name = "bare"
        extends = "depth-step"
        [components.plant.parameters]
        dynamics = "sixdof"
        {plant_parameters}
        """, name="bare.toml")
    spec = load_campaign(str(_spec(tmp_path, f"""\
        scenario = "{scenario.name}"
        runs = 2
        [coefficients]
        M_uw = {{ values = [2.0] }}
        """)))
    plant = scenario_for(spec, plan_runs(spec)[0]).components["plant"].parameters
    assert parse_overrides(plant["coefficient_overrides"])["M_uw"] == pytest.approx(2.0 * m_uw)


def test_factors_on_overrides_in_the_numeric_form_ask_for_the_text(tmp_path):
    # the factors become a coefficient_overrides text, which would replace these rows whole
    scenario = _spec(tmp_path, """\
        name = "numeric"
        extends = "autonomous"
        [components.plant]
        unset = ["coefficient_overrides"]
        [components.plant.parameters]
        coefficient_overrides_rows = 1
        "coefficient_overrides_name[1]" = "M_uw"
        "coefficient_overrides_value[1]" = 0.29
        """, name="numeric.toml")
    spec = load_campaign(str(_spec(tmp_path, f"""\
        scenario = "{scenario.name}"
        runs = 1
        [coefficients]
        M_uw = {{ values = [2.0] }}
        """)))
    with pytest.raises(CampaignError, match=r"numeric form \(coefficient_overrides_rows\).*"
                                            "needs them as text"):
        plan_runs(spec)


def test_run_metrics_flatten_a_summary():
    step = dict(settling_time=4.0, overshoot_percent=3.0, steady_state_error=-0.1, iae=2.0,
                output_variance=0.01, control_variance=0.2)
    summary = {"metrics": {"channels": {"depth": [step, {**step, "settling_time": None,
                                                          "overshoot_percent": 7.0}]},
                           "supervisors": {"estimator_depth": {"buoyancy_identifications": 2,
                                                               "adapting_share": 0.25}},
                           "non_finite_values": 0},
               "steps_completed": 150, "wall_time_s": 0.1, "real_time_factor": 300.0}
    row = run_metrics(summary)
    assert list(row) == list(METRIC_COLUMNS)
    assert row["depth.steps"] == 2 and row["depth.settled_share"] == 0.5
    assert row["depth.mean_settling_time"] == 4.0 and row["depth.max_overshoot_percent"] == 7.0
    assert row["depth.iae"] == 4.0 and row["depth.mean_abs_steady_state_error"] == 0.1
    assert row["estimator_depth.buoyancy_identifications"] == 2
    assert math.isnan(row["heading.iae"]) and math.isnan(row["estimator_depth.exciting_share"])


def test_table_keeps_complete_rows_and_drops_a_cut_line(tmp_path):
    path = tmp_path / "runs.csv"
    table = Table(path, ["run", "x"])
    table.append({"run": 0, "x": 0.5})
    table.append({"run": 1, "x": 1.5})
    table.close()
    with open(path, "a") as stream:  # a crash in the middle of writing run 2
        stream.write("2,2.")
    assert [r["run"] for r in read_rows(path)] == ["0", "1"]
    table = Table(path, ["run", "x"])  # reopening repairs the file before appending
    table.append({"run": 2, "x": 2.5})
    table.close()
    with open(path, newline="") as stream:
        assert list(csv.reader(stream)) == [["run", "x"], ["0", "0.5"], ["1", "1.5"],
                                            ["2", "2.5"]]
    with pytest.raises(CampaignError, match="columns differ"):
        Table(path, ["run", "y"])


def test_progress_bar_counts_failures_and_ends_the_line():
    import io

    from seasquirt.campaign import ProgressBar

    stream = io.StringIO()
    bar = ProgressBar(4, stream=stream, width=8)
    bar.update()
    bar.update(failed=True)
    assert stream.getvalue().rsplit("\r", 1)[-1].startswith("[####----] 2/4 runs, 1 failed")
    bar.update()
    bar.update()
    assert stream.getvalue().endswith("\n") and "[########] 4/4 runs, 1 failed" in stream.getvalue()


def test_scenario_path_is_relative_to_the_spec_and_survives_the_worker_payload(tmp_path):
    from seasquirt.campaign import campaign_from_data

    (tmp_path / "mine.toml").write_text('extends = "depth-step"\nname = "mine"\n')
    spec = load_campaign(str(_spec(tmp_path, """\
        scenario = "mine.toml"
        runs = 2
        [parameters]
        "plant.depth_c" = { uniform = [-0.5, 0.5] }
        """)))
    assert spec.scenario == str((tmp_path / "mine.toml").resolve())
    # What run_campaign ships to a worker: the parsed TOML, not the file.
    again = campaign_from_data(spec.raw, spec.source, tmp_path)
    assert plan_runs(again) == plan_runs(spec) and again.fingerprint() == spec.fingerprint()
    assert scenario_for(again, plan_runs(again)[1]).name == "mine"


def test_ceiling_option_is_checked(tmp_path):
    with pytest.raises(CampaignError, match="'cieling'.*did you mean 'ceiling'"):
        load_campaign(str(_spec(tmp_path, 'scenario = "autonomous"\ncieling = true\n')))
    with pytest.raises(CampaignError, match="ceiling = 'yes' must be true or false"):
        load_campaign(str(_spec(tmp_path, 'scenario = "autonomous"\nceiling = "yes"\n')))
    with pytest.raises(CampaignError, match="ceiling = true needs components"):
        load_campaign(str(_spec(tmp_path, 'scenario = "depth-step"\nceiling = true\n')))
    spec = load_campaign(str(_spec(tmp_path, 'scenario = "autonomous"\nceiling = true\n')))
    assert spec.ceiling and not load_campaign("autonomous-mc").ceiling


def test_learning_columns_come_from_the_result_with_the_scenarios_envelope():
    from seasquirt.campaign import safety_net_limits
    from seasquirt.metrics import LEARNING_COLUMNS
    from seasquirt.results import Result

    assert set(LEARNING_COLUMNS) <= set(METRIC_COLUMNS)
    time = np.round(np.arange(0.0, 300.0, 0.2), 10)
    command = np.where(time >= 250.0, 6.0, 5.0)
    desired = np.where(time >= 250.0, 6.0, 5.0)
    depth = desired + np.where((time > 100.0) & (time < 101.0), 1.25, 0.0)  # 1.25 ft off
    columns = {"plant.depth": depth, "mission.depth_command": command,
               "estimator_depth.desired": desired}
    result = Result(time, list(columns), [""] * 3, np.column_stack(list(columns.values())))
    limits = safety_net_limits(load_scenario("autonomous"))
    assert limits == {"depth": 1.0, "heading": 18.0}  # the estimators' defaults
    row = run_metrics({}, result, limits)
    assert list(row) == list(METRIC_COLUMNS)
    assert row["depth.late_steps"] == 1 and row["depth.late_all_in_spec"] == 1.0
    assert row["depth.learned_by"] == 250.0
    assert row["depth.envelope_exceedance"] == pytest.approx(0.25)
    assert run_metrics({}, result, {"depth": 2.0})["depth.envelope_exceedance"] == 0.0
    assert math.isnan(row["heading.late_steps"]) and math.isnan(row["depth.thrust_held_std_late"])


def test_the_split_package_keeps_every_name_of_the_old_module():
    """campaign.py became campaign/{spec,plan,runner,report,command}.py: the names stay.

    The run time limit added two (the default limit and the hash columns' prefix).
    """
    import seasquirt.campaign as campaign
    from seasquirt.campaign import command, isolation, plan, report, runner, spec, task

    before = ["ALL_COEFFICIENTS", "COEFFICIENT_COMPONENT_KEY", "CampaignError", "CampaignSpec",
              "DISTRIBUTIONS", "Distribution", "HYDRODYNAMIC_PREFIXES", "METHODS",
              "METRIC_COLUMNS", "NOT_HYDRODYNAMIC", "PLOT_FILE", "ProgressBar", "ROWS_FILE",
              "SPEC_FILE", "SPEC_KEYS", "builtin_campaigns", "campaign_from_data",
              "cmd_campaign", "derived_seed", "load_campaign", "plan_runs", "plot_summary",
              "read_rows", "register", "run_campaign", "run_metrics", "run_task",
              "safety_net_limits", "scenario_for", "start_client"]
    assert sorted(campaign.__all__) == sorted(before + ["DEFAULT_RUN_TIMEOUT", "HASH_PREFIX"])
    homes = {}
    for module in (spec, plan, task, runner, report, command, isolation):
        for name in module.__all__:
            homes.setdefault(name, module)
    for name in before:
        assert getattr(campaign, name) is getattr(homes[name], name), name


def test_fixed_values_hold_one_thing_on_the_same_vehicles(tmp_path):
    drawn = load_campaign(str(_spec(tmp_path, MC)))
    held = load_campaign(str(_spec(tmp_path, MC.replace(
        "[coefficients]", '[fixed]\n    "plant.depth_noise_std" = 0.0\n'
        '    "plant.depth_quantization" = 1e-6\n    [coefficients]'), name="held.toml")))
    assert plan_runs(held) == plan_runs(drawn)  # the same draws: the same vehicles
    noisy = [run for run in plan_runs(drawn) if run["values"]["plant.depth_noise_std"] > 0][0]
    plant = scenario_for(held, noisy).components["plant"].parameters
    assert plant["depth_noise_std"] == 0.0 and plant["depth_quantization"] == 1e-6
    assert plant["net_buoyancy"] == noisy["values"]["plant.net_buoyancy"]
    assert scenario_for(drawn, noisy).components["plant"].parameters["depth_noise_std"] == 0.02
    from seasquirt.campaign.plan import recorded_values
    assert recorded_values(held, noisy)["plant.depth_noise_std"] == 0.0  # the table tells the truth


@pytest.mark.parametrize("table, message", [
    ('"plnt.depth_noise_std" = 0.0', "fixed.'plnt.depth_noise_std'.*no component 'plnt'"),
    ('"plant.depth_noise_std" = { uniform = [0, 1] }', "must be one value"),
    ('"experiment.stop_time" = 10.0', "fixed.'experiment.stop_time'"),
    ('depth_noise_std = 0.0', "fixed key 'depth_noise_std' must be 'component.parameter'"),
])
def test_a_bad_fixed_value_fails_naming_it(tmp_path, table, message):
    with pytest.raises(CampaignError, match=message):
        load_campaign(str(_spec(tmp_path, f'scenario = "autonomous"\n[fixed]\n{table}\n')))


def test_a_spec_extends_another_and_states_only_what_differs(tmp_path):
    _spec(tmp_path, MC)
    derived = load_campaign(str(_spec(tmp_path, """\
        name = "derived"
        extends = "spec.toml"
        runs = 3
        [parameters]
        "plant.depth_noise_std" = { uniform = [0.0, 0.05] }
        [fixed]
        "controller_depth.hold_integral_time" = 0.0
    """, name="derived.toml")))
    base = load_campaign(str(tmp_path / "spec.toml"))
    assert derived.name == "derived" and derived.description == ""  # not inherited
    assert (derived.scenario, derived.seed, derived.stop_time) == ("autonomous", 11, 30.0)
    assert derived.runs == 3  # replaced
    # tables merge key by key: the buoyancy draw and both coefficients are the base's
    assert derived.parameters["plant.net_buoyancy"] == base.parameters["plant.net_buoyancy"]
    assert derived.parameters["plant.depth_noise_std"].arguments == (0.0, 0.05)
    assert set(derived.coefficients) == {"Z_ww", "M_uw"}
    assert derived.fixed == {"controller_depth.hold_integral_time": 0.0}
    # every learning row extends learning-pp and so draws its vehicles (test_learning)
    assert load_campaign("learning-lqg").parameters == load_campaign("learning-pp").parameters


@pytest.mark.parametrize("text, message", [
    ('extends = "no-such-spec"\n', "extends = 'no-such-spec' is not a file beside it"),
    ('extends = "learnng-pp"\n', "did you mean 'learning-pp'"),
    ('extends = "spec.toml"\n', "'extends' loops back on itself"),
])
def test_a_bad_extends_fails_naming_it(tmp_path, text, message):
    with pytest.raises(CampaignError, match=message):
        load_campaign(str(_spec(tmp_path, text)))


def test_an_extended_specs_scenario_path_stays_beside_it(tmp_path):
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "mine.toml").write_text('extends = "depth-step"\nname = "mine"\n')
    _spec(tmp_path / "base", 'scenario = "mine.toml"\n', name="base.toml")
    derived = load_campaign(str(_spec(tmp_path, 'extends = "base/base.toml"\n')))
    assert derived.scenario == str((tmp_path / "base" / "mine.toml").resolve())


def test_segment_length_is_checked_and_adds_each_segments_columns(tmp_path):
    from seasquirt.campaign.runner import _columns, segment_count
    with pytest.raises(CampaignError, match="'segment_lenght'.*did you mean 'segment_length'"):
        load_campaign(str(_spec(tmp_path, 'scenario = "autonomous"\nsegment_lenght = 60.0\n')))
    for bad in ("0.0", "-5", '"480"', "true"):
        with pytest.raises(CampaignError, match="segment_length = .* must be a number > 0"):
            load_campaign(str(_spec(tmp_path, f'scenario = "autonomous"\nsegment_length = {bad}\n')))
    spec = load_campaign(str(_spec(tmp_path, "segment_length = 12.0\n" + MC)))
    assert spec.segment_length == 12.0 and segment_count(spec) == 3  # 30 s: 12 + 12 + 6
    columns = _columns(plan_runs(spec), spec)
    segments = [c for c in columns if c.startswith("segment")]
    assert segments[:4] == ["segment1.depth.late_steps", "segment1.depth.late_steps_in_spec",
                            "segment1.heading.late_steps", "segment1.heading.late_steps_in_spec"]
    assert len(segments) == 12 and columns[-1] == "error"
    unsegmented = load_campaign(str(_spec(tmp_path, MC, name="plain.toml")))
    assert segment_count(unsegmented) == 0
    assert not [c for c in _columns(plan_runs(unsegmented), unsegmented)
                if c.startswith("segment")]


def test_a_table_of_other_columns_says_which_and_what_to_do(tmp_path):
    path = tmp_path / "campaign" / "runs.csv"
    old = ["run", "seed", "depth.iae", "error"]  # an older layout: no FMU hashes
    table = Table(path, old)
    table.append({"run": 0, "seed": 1, "depth.iae": 2.0, "error": ""})
    table.close()
    new = ["run", "seed", "depth.iae", "fmu_sha256.plant", "fmu_sha256.mission", "error"]
    with pytest.raises(CampaignError) as error:
        Table(path, new)
    message = str(error.value)
    assert message.startswith(f"{path}: its columns differ from this campaign's (it lacks "
                              "fmu_sha256.plant, fmu_sha256.mission)")
    assert f"Move {path.parent} aside" in message and "another output directory" in message
    with pytest.raises(CampaignError, match=r"it has depth\.iae besides"):
        Table(path, ["run", "seed", "error"])
    with pytest.raises(CampaignError, match="in another order"):
        Table(path, ["seed", "run", "depth.iae", "error"])
    assert [r["run"] for r in read_rows(path)] == ["0"]  # the finished run is kept


def test_every_row_has_a_hash_column_per_component_before_the_error(tmp_path):
    from seasquirt.campaign.runner import _columns
    spec = load_campaign(str(_spec(tmp_path, MC)))
    columns = _columns(plan_runs(spec), spec)
    hashes = [c for c in columns if c.startswith("fmu_sha256.")]
    assert hashes == [f"fmu_sha256.{name}" for name in load_scenario("autonomous").components]
    assert columns[-len(hashes) - 1:] == hashes + ["error"]


def test_component_hashes_are_the_files_sha256_or_the_summarys(tmp_path):
    import hashlib

    from seasquirt.campaign.task import component_hashes
    scenario = load_scenario("depth-step")
    names = {c.fmu for c in scenario.components.values()}
    fmu_dir = tmp_path / "fmus"
    fmu_dir.mkdir()
    for name in sorted(names)[1:]:  # the first model is missing from this FMU folder
        (fmu_dir / f"{name}.fmu").write_bytes(name.encode() * 1000)
    hashes = component_hashes(scenario, fmu_dir)
    for component in scenario.components.values():
        expected = ("" if component.fmu == sorted(names)[0] else
                    hashlib.sha256(component.fmu.encode() * 1000).hexdigest())
        assert hashes[f"fmu_sha256.{component.name}"] == expected, component.name
    # A run that loaded the FMUs recorded their hashes in its summary: those win.
    summary = {"fmus": {name: {"sha256": f"{k:064x}"} for k, name in
                        enumerate(scenario.components)}}
    assert list(component_hashes(scenario, fmu_dir, summary).values()) == \
        [f"{k:064x}" for k in range(len(scenario.components))]


def test_run_timeout_option_has_the_documented_default_and_refuses_negatives(capsys):
    from seasquirt.campaign import DEFAULT_RUN_TIMEOUT
    from seasquirt.cli import build_parser
    parser = build_parser()
    assert DEFAULT_RUN_TIMEOUT == 600.0
    assert parser.parse_args(["campaign", "x"]).run_timeout == 600.0
    assert parser.parse_args(["campaign", "x", "--run-timeout", "0"]).run_timeout == 0.0
    for bad in ("-1", "nan", "soon"):
        with pytest.raises(SystemExit):
            parser.parse_args(["campaign", "x", "--run-timeout", bad])
        assert "must be a number of seconds >= 0" in capsys.readouterr().err


def test_a_reworded_description_resumes_the_folder_another_plan_does_not(tmp_path):
    from seasquirt.campaign.runner import _claim_out_dir, same_plan
    from seasquirt.campaign import campaign_from_data

    spec = load_campaign(str(_spec(tmp_path, """\
        scenario = "depth-step"
        runs = 2
        [parameters]
        "plant.depth_c" = { uniform = [-0.5, 0.5] }
        """)))
    out = tmp_path / "out"
    _claim_out_dir(spec, out, plan_runs(spec), [], resume=False)
    reworded = campaign_from_data(dict(spec.raw, description="said otherwise"), spec.source,
                                  tmp_path)
    assert reworded.fingerprint() != spec.fingerprint()
    assert same_plan(spec.raw, reworded.raw)
    _claim_out_dir(reworded, out, plan_runs(reworded), [], resume=True)  # accepted
    other = campaign_from_data(dict(reworded.raw, runs=3), spec.source, tmp_path)
    assert not same_plan(reworded.raw, other.raw)
    with pytest.raises(CampaignError, match="another plan"):
        _claim_out_dir(other, out, plan_runs(other), [], resume=True)
