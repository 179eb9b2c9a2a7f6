"""A foreign FMU in a built-in scenario: the master says what it does not fit, and where."""

import pytest

from seasquirt.cli import main
from seasquirt.master import Master
from seasquirt.scenario import ScenarioError, builtin_scenarios, load_scenario

pytestmark = pytest.mark.integration


def test_an_inherited_parameter_the_fmu_lacks_names_its_base_and_the_unset(tmp_path,
                                                                          built_fmus):
    # MissionSchedule has no `channel`; autonomous sets one for controller_depth.
    path = tmp_path / "swap.toml"
    path.write_text('extends = "autonomous"\n[components.controller_depth]\n'
                    'fmu = "MissionSchedule"\n')
    with pytest.raises(ScenarioError) as error:
        Master(load_scenario(str(path)))
    assert str(error.value) == (
        f"{path}: component 'controller_depth' (MissionSchedule.fmu) has no parameter "
        "'channel'; its parameters and inputs: sample_time, schedule; 'channel' is inherited from "
        f"{builtin_scenarios()['autonomous']}: drop it with unset = [\"channel\"] in "
        "[components.controller_depth]")
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 2
