"""The beyond study's renderer on a synthetic result (tests/beyond_results.py): every
section, every claim with its measured number, one figure per improvement, the report
written again from the stored results; and the settings read from the campaign TOMLs."""

import json
import math
import re
from pathlib import Path

import pytest

from seasquirt.campaign import load_campaign
from seasquirt.scenario import apply_overrides, load_scenario
from seasquirt.studies.beyond import figures, settings
from seasquirt.studies.beyond.claims import VERDICTS
from seasquirt.studies.beyond.report import (TEMPLATE_FILE, load_results, render_stored,
                                             results_path, save_results, write_report)
from tests.beyond_results import claim_table_rows, report_sections, synthetic_results

TEMPLATE = Path(settings.__file__).with_name(TEMPLATE_FILE)
HEADINGS = re.findall(r"^## (.+)$", TEMPLATE.read_text(), flags=re.MULTILINE)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    docs = tmp_path_factory.mktemp("docs")
    return docs, write_report(synthetic_results(), docs).read_text()


def test_every_section_is_written_with_its_claims_measured(rendered):
    _, report = rendered
    sections = report_sections(report)
    assert list(sections) == HEADINGS
    assert not re.search(r"\{[a-z_]+\}", report), "a template field left unfilled"
    for heading, text in sections.items():
        claims = claim_table_rows(text)
        assert claims, f"{heading}: no claim"
        for claim, measured, verdict in claims:
            assert verdict in VERDICTS, claim
            assert re.search(r"\d", measured), f"{claim}: {measured!r}"


def test_the_report_names_things_not_tracker_entries(rendered):
    _, report = rendered
    assert not re.search(r"\b(issue|item)s? \d", report, flags=re.IGNORECASE)
    assert "| thesis's loop | " in report and "| FMUs' defaults | " in report


def test_each_improvement_has_its_own_figure(rendered):
    docs, report = rendered
    for heading, text in report_sections(report).items():
        drawn = re.findall(r"!\[[^\]]+\]\((figures/[^)]+\.png)\)", text)
        assert len(drawn) == 1, heading
        assert (docs / drawn[0]).read_bytes()[:8] == PNG_SIGNATURE
    assert sorted(path.name for path in (docs / "figures").iterdir()) == \
        sorted(name for name, _ in figures.FIGURES.values())


def test_a_section_that_measured_nothing_gets_no_figure(tmp_path):
    results = dict(synthetic_results(), gyro=[], lags=[])
    report = write_report(results, tmp_path).read_text()
    assert "beyond-gyro.png" not in report and "beyond-lag.png" not in report
    assert not (tmp_path / "figures" / "beyond-gyro.png").exists()
    assert "beyond-speeds.png" in report
    for plot in (figures.plot_gyro, figures.plot_lag, figures.plot_speeds):
        assert plot([], tmp_path / "none.png") is None
    assert figures.plot_turns([], [], tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()


def test_the_stored_results_write_the_same_report(tmp_path):
    results = synthetic_results(seed=3)
    direct = write_report(results, tmp_path / "direct").read_text()
    save_results(results, results_path(tmp_path / "runs"))
    stored = load_results(results_path(tmp_path / "runs"))
    assert math.isnan(stored["gyro"][0]["window_max"])  # the calm mission has no window
    assert render_stored(tmp_path / "runs", tmp_path / "again").read_text() == direct


def test_no_stored_results_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"results\.json: no stored beyond results; "
                                                r"`seasquirt beyond` writes them"):
        render_stored(tmp_path, tmp_path)
    path = results_path(tmp_path)
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"runs": 2, "seeds": [1], "nominal": []}))
    with pytest.raises(ValueError, match="lack campaigns, gyro, gyro_campaigns"):
        load_results(path)


def test_the_nominal_rows_fly_what_the_campaigns_fix():
    # the exact overrides the nominal rows flew when they were copies kept beside the
    # campaigns: the same text, so the same parameter values and the same flights
    assert settings.gyro_plant() == ("plant.yaw_rate_noise_std=0.1", "plant.yaw_rate_bias=0.5",
                                     "plant.yaw_rate_drift=0.01")
    assert settings.gyro_on() == ("estimator_heading.gyro_noise=0.12",
                                  "estimator_heading.gyro_bias_drift=0.01",
                                  "estimator_heading.compass_noise=0.25")
    assert settings.speed_priority() == ("controller_heading.mixing_priority=speed",)
    assert settings.pitch_rate() == ("estimator_depth.pitch_rate_feedback=1",)
    assert set(settings.speed_improved_overrides()) == {
        *settings.speed_priority(), *settings.pitch_rate(),
        "estimator_depth.pitch_feedback_speed=2.5"}
    assert settings.loops()[1].overrides == ("estimator_depth.pitch_speed=0",)
    assert (settings.lag_campaign_time_constant(), settings.lag_guess()) == (0.5, 0.2)


@pytest.mark.parametrize("name, base", [("learning-gyro", "learning-pp"),
                                        ("learning-lag-identified", "learning-pp"),
                                        ("learning-fast-pitch-rate", "learning-fast"),
                                        ("learning-speeds-improved", "learning-speeds-off")])
def test_campaign_overrides_set_the_campaigns_values(name, base):
    fixed = load_campaign(name).fixed
    flown = apply_overrides(load_scenario("autonomous"),
                            list(settings.campaign_overrides(name, base)))
    overrides = settings.campaign_overrides(name, base)
    assert overrides
    for override in overrides:
        key = override.split("=")[0]
        component, parameter = key.split(".", 1)
        assert flown.components[component].parameters[parameter] == fixed[key], key


def test_a_campaign_without_the_setting_names_it(monkeypatch):
    class Unfixed:
        fixed = {}
    monkeypatch.setattr(settings, "load_campaign", lambda name: Unfixed())
    with pytest.raises(ValueError, match="campaign 'learning-lag-ignored' fixes no "
                                         "'plant.thrust_time_constant'"):
        settings.lag_campaign_time_constant()


def test_a_mission_without_a_fault_window_draws_on_a_linear_axis(tmp_path):
    calm = [s for s in synthetic_results()["gyro"] if s["scenario"] == "autonomous"]
    assert all(math.isnan(s["window_max"]) for s in calm)
    path = figures.plot_gyro(calm, tmp_path / "calm.png")
    assert path.read_bytes()[:8] == PNG_SIGNATURE
