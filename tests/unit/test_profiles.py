"""The named loops (fmus/common/profiles.py), declared once."""

import pytest

from seasquirt_fmus.common.profiles import PROFILES, THESIS_DEPTH_ESTIMATOR, profile
from seasquirt_fmus.estimator.config import EstimatorConfig
from seasquirt_fmus.estimator.ekf_model import THESIS_Q_DEPTH
from seasquirt_fmus.estimator.supervisor import EstimatorSupervisor

from seasquirt.scenario import load_scenario


def test_the_thesis_estimator_has_section_41s_q_and_no_thrust_map_or_pitch():
    resolved = EstimatorConfig(**profile("thesis")["SeaSquirtEstimator"]).resolved()
    q = (resolved.q_b1, resolved.q_a1, resolved.q_a2, resolved.q_b2, resolved.q_c,
         resolved.q_d, resolved.q_w)
    assert q == THESIS_Q_DEPTH == (0.01, 1.0, 0.5, 0.1, 1.0, 1.0, 1.0)  # Section 4.1
    assert resolved.q_forward_error == 0.0 and resolved.pitch_speed == 0.0
    assert EstimatorSupervisor(resolved).parts == ()


def test_the_recommended_vehicle_is_what_its_scenario_sets():
    scenario = load_scenario("autonomous-accelerometer")
    estimator = scenario.components["estimator_depth"].parameters
    for name, value in profile("accelerometer")["SeaSquirtEstimator"].items():
        assert estimator[name] == value
    config = EstimatorConfig(**profile("accelerometer")["SeaSquirtEstimator"])
    # with the accelerometer the EKF keeps its set R (the laws take the aided state)
    assert [part.name for part in EstimatorSupervisor(config).parts] == ["accelerometer"]
    assert config.resolved().r_noise_reference == 0.0


def test_a_profile_is_a_copy_and_an_unknown_one_names_the_known():
    profile("thesis")["SeaSquirtEstimator"]["q_b1"] = 5.0
    assert THESIS_DEPTH_ESTIMATOR["q_b1"] == 0.01 and profile("default") == {}
    with pytest.raises(KeyError, match="no profile 'fast'; the profiles are thesis, default"):
        profile("fast")
    assert list(PROFILES) == ["thesis", "default", "accelerometer"]
