"""The estimator's options as parts (parts/*.py): declarations, switches, checks, hooks."""

from dataclasses import fields

import pytest

from seasquirt_fmus.estimator.config import CoreParameters, EstimatorConfig
from seasquirt_fmus.estimator.declarations import declared_fields
from seasquirt_fmus.estimator.parts import PARTS
from seasquirt_fmus.estimator.supervisor import EstimatorSupervisor

# one setting per part that switches it on, on a channel and method it applies to
ON = {
    "pitch": dict(pitch_speed=2.0),
    "gauge_noise": dict(r_noise_reference=0.05),
    "gyro": dict(channel="heading", gyro_noise=0.1),
    "accelerometer": dict(accelerometer_noise=0.01),
    "thrust_lag": dict(thrust_time_constant_initial=0.5),
    "speed_schedule": dict(speed_schedule="relearn"),
}


def test_every_part_has_a_switching_setting_here():
    assert [part.name for part in PARTS] == list(ON)


def test_the_config_is_the_core_then_each_parts_declarations_in_order():
    expected = [spec.name for spec in fields(CoreParameters)]
    for part in PARTS:
        expected += [spec.name for spec in declared_fields(part.config_class)]
    assert [spec.name for spec in fields(EstimatorConfig)] == expected
    # the switch is the sub-config's, not an FMU parameter
    assert "enabled" not in expected


# the one part a default estimator has: the depth EKF's R follows the gauge's noise
OFF = dict(r_noise_reference=0.0)


def test_the_default_depth_ekf_is_the_core_with_r_from_the_gauge_noise_alone():
    assert [p.name for p in EstimatorSupervisor(EstimatorConfig()).parts] == ["gauge_noise"]
    assert EstimatorConfig().resolved().r_noise_reference == 0.01  # [ft]
    for changes in (dict(channel="heading"), dict(method="rls"), dict(method="nlms"),
                    dict(method="oem"), OFF):  # (the accelerometer: test_profiles.py)
        config = EstimatorConfig(**changes)
        assert config.resolved().r_noise_reference == 0.0
        assert EstimatorSupervisor(config).parts == ()
        for part in PARTS:
            assert part.config_class.from_config(config.resolved()).enabled is False


@pytest.mark.parametrize("part", PARTS, ids=lambda part: part.name)
def test_a_parts_setting_switches_it_on_and_only_it(part):
    config = EstimatorConfig(**{**OFF, **ON[part.name]}).resolved()
    settings = part.config_class.from_config(config)
    assert settings.enabled is True
    for name, value in ON[part.name].items():
        if name != "channel":
            assert getattr(settings, name) == value
    supervisor = EstimatorSupervisor(config)
    assert [p.name for p in supervisor.parts] == [part.name]
    assert supervisor.part(part.name) is supervisor.parts[0]


@pytest.mark.parametrize("changes, message", [
    (dict(pitch_speed=2.0, method="rls"), "parameter pitch_speed = 2.0 needs channel 'depth'"),
    (dict(r_noise_reference=0.05, channel="heading"), "parameter r_noise_reference = 0.05 "),
    (dict(gyro_noise=0.1), "parameter gyro_noise = 0.1 needs channel 'heading'"),
    (dict(accelerometer_noise=0.01, channel="heading"), "parameter accelerometer_noise = "),
    (dict(thrust_time_constant_initial=0.5, method="nlms"), "needs method 'ekf'"),
    (dict(speed_schedule="recall", method="oem"), "parameter speed_schedule = 'recall' needs"),
])
def test_each_parts_own_check_names_its_parameter(changes, message):
    with pytest.raises(ValueError, match=message):
        EstimatorConfig(**changes).resolved()


def test_the_lag_adds_its_state_to_the_filter_and_the_pitch_term_moves_the_position():
    lagged = EstimatorSupervisor(EstimatorConfig(**ON["thrust_lag"]))
    unlagged = EstimatorSupervisor(EstimatorConfig()).identifier.n  # z with e_f: 8
    assert lagged.identifier.n == unlagged + 1 and lagged.thrust_time_constant == 0.5  # + F
    pitched = EstimatorSupervisor(EstimatorConfig(**ON["pitch"]))
    pitched.sample(10.0, 0.0, 10.0, pitch=0.0)
    pitched.sample(10.0, 0.0, 10.0, pitch=5.7)  # [deg]: a pitch-up at 2 ft/s
    pitch_rate = pitched.part("pitch").rate  # -u (sin theta - trim), trim the mean so far
    assert pitch_rate < 0.0
    # the prediction moved d by T (0 + pitch_rate) / 2 beyond eq. 2.2.2's own step
    plain = EstimatorSupervisor(EstimatorConfig())
    plain.sample(10.0, 0.0, 10.0)
    plain.identifier.predict(0.0)
    pitched_prior = pitched.identifier.x_prior[5]
    assert pitched_prior == pytest.approx(plain.identifier.x[5] + 0.5 * 0.2 * pitch_rate,
                                          abs=1e-12)
