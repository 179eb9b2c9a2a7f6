"""SeaSquirtPlant as a slave: parameters, errors, sensor outputs, timing, determinism, state."""

import math

import numpy as np
import pytest

from seasquirt_fmus.common.ports import PLANT_INPUTS, PLANT_OUTPUTS
from seasquirt_fmus.plant.sixdof import CALIBRATED, TABLE_A2_1
from seasquirt_fmus.plant.slave import PARAMETERS, SeaSquirtPlant
from tests.support import T

STEP = 60.0 / 1023.0  # [ft] 10-bit depth A/D


def make_plant(**parameters):
    plant = SeaSquirtPlant(instance_name="plant")
    plant.setup_experiment(0.0)
    for name, value in parameters.items():
        setattr(plant, name, value)
    plant.exit_initialization_mode()
    return plant


def drive(plant, steps, start=0, step_size=T, thrusts=lambda n: (1.0, 2.0, 1.5)):
    outputs = []
    for n in range(start, start + steps):
        plant.thrust_vertical, plant.thrust_port, plant.thrust_starboard = thrusts(n)
        assert plant.do_step(n * step_size, step_size)
        outputs.append(tuple(getattr(plant, p.name) for p in PLANT_OUTPUTS))
    return np.array(outputs)


def test_default_model_is_sixdof_and_every_port_exists():
    plant = make_plant()
    assert plant._failed is None
    assert plant.dynamics == "sixdof"
    names = {v.name for v in plant.vars.values()}
    assert {p.name for p in PLANT_INPUTS + PLANT_OUTPUTS} <= names
    assert {p.name for p in PARAMETERS} <= names


def test_the_default_vehicle_is_the_calibrated_one_and_the_table_one_value_away():
    """The default six-dof vehicle is the one the thesis flew; Table A2.1
    as printed is coefficient_set = 'table_a2_1'; the overrides still apply on top."""
    default = make_plant().vehicle.coefficients
    assert (default.M_uw, default.N_uv) == (0.29, -0.05) and default == CALIBRATED
    assert make_plant(coefficient_set="table_a2_1").vehicle.coefficients == TABLE_A2_1
    on_top = make_plant(coefficient_set="table_a2_1", coefficient_overrides="M_uw=0.29; N_uv=-0.05")
    assert on_top.vehicle.coefficients == CALIBRATED
    # the scenarios' explicit "M_uw=0.29; N_uv=-0.05" on the new default is redundant: same run
    turning = lambda n: (2.0 * math.sin(n / 7), 1.68 + 0.5 * math.sin(n / 20), 1.68)  # noqa: E731
    runs = [drive(make_plant(**kwargs), 300, thrusts=turning) for kwargs in (
        {}, {"coefficient_overrides": "M_uw=0.29; N_uv=-0.05"},
        {"coefficient_set": "table_a2_1", "coefficient_overrides": "M_uw=0.29; N_uv=-0.05"})]
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
    table = drive(make_plant(coefficient_set="table_a2_1"), 300, thrusts=turning)
    assert not np.array_equal(runs[0], table)


@pytest.mark.parametrize("name, value, text", [
    ("mass", float("nan"), "mass"),
    ("mass", 0.0, "mass"),
    ("depth_quantization", 0.0, "depth_quantization"),
    ("reduced_depth_quantization", -0.05, "reduced_depth_quantization"),
    ("depth_gauge_range", -60.0, "depth_gauge_range"),
    ("internal_step", 0.0, "internal_step"),
    ("depth_noise_std", -0.1, "depth_noise_std"),
    ("sample_time", float("inf"), "sample_time"),
    ("buoyancy_events", "10:x", "buoyancy_events"),
    ("coefficient_overrides", "Z_foo=1", "coefficient_overrides"),
    ("coefficient_overrides", "I_yy=-2.3", "I_yy"),
    ("dynamics", "fivedof", "dynamics"),
    ("coefficient_set", "table_a2_2", "coefficient_set"),
    ("weight", -80.0, "weight"),
])
def test_bad_parameters_fail_at_initialization_naming_parameter_and_value(name, value, text):
    plant = make_plant(**{name: value})
    assert plant._failed is not None and text in plant._failed
    if isinstance(value, str):
        assert repr(value) in plant._failed or value in plant._failed
    assert plant.do_step(0.0, T) is False


def test_the_fmi_setter_rejects_nan_and_unknown_dynamics_with_the_name():
    plant = SeaSquirtPlant(instance_name="plant")
    plant.setup_experiment(0.0)
    plant._checked_set("mass", float("nan"))
    plant.exit_initialization_mode()
    assert "mass" in plant._failed and "nan" in plant._failed
    plant = SeaSquirtPlant(instance_name="plant")
    plant._checked_set("dynamics", 3)  # the Enumeration has items 1 and 2
    plant.exit_initialization_mode()
    assert "dynamics" in plant._failed and "3" in plant._failed


def test_quantized_depth_moves_in_a_d_steps():
    plant = make_plant(initial_depth=10.0)
    out = drive(plant, 100, thrusts=lambda n: (3.0, 0.0, 0.0))
    measured = out[:, 0]
    true = out[:, 5]
    codes = measured / STEP
    assert np.allclose(codes, np.round(codes), atol=1e-9)
    assert np.all(np.abs(measured - true) <= STEP / 2 + 1e-12)
    jumps = np.diff(measured)
    assert set(np.round(jumps[jumps != 0] / STEP).astype(int)) <= {1, 2, 3, 4, 5, 6}
    assert len(set(np.round(codes).astype(int))) > 50  # it descended through many codes


def test_same_seed_is_bit_identical_and_another_seed_differs():
    noisy = dict(depth_noise_std=0.1, heading_noise_std=1.0, yaw_rate_drift=0.01,
                 pitch_noise_std=0.2, thrust_disturbance_amplitude=1.0)
    first = drive(make_plant(seed=7, **noisy), 50)
    second = drive(make_plant(seed=7, **noisy), 50)
    other = drive(make_plant(seed=8, **noisy), 50)
    assert np.array_equal(first, second)
    assert not np.array_equal(first[:, 0], other[:, 0])


def test_fmu_state_restores_bit_identically():
    plant = make_plant(seed=3, depth_noise_std=0.1)
    drive(plant, 20)
    saved = plant._get_fmu_state()
    after = drive(plant, 20, start=20)
    plant._set_fmu_state(saved)
    again = drive(plant, 20, start=20)
    assert np.array_equal(after, again)


@pytest.mark.parametrize("model", ["sixdof", "reduced"])
def test_a_communication_step_of_T_over_2_gives_the_same_samples(model):
    coarse = make_plant(dynamics=model, depth_noise_std=0.05, seed=1)
    fine = make_plant(dynamics=model, depth_noise_std=0.05, seed=1)
    a = drive(coarse, 30, thrusts=lambda n: (2.0 * math.sin(n / 5), 1.0, 0.5))
    b = drive(fine, 60, step_size=T / 2,
              thrusts=lambda n: (2.0 * math.sin((n // 2) / 5), 1.0, 0.5))
    assert np.allclose(a, b[1::2], rtol=0, atol=1e-9)


def test_echo_outputs_hold_the_commands_of_the_last_step():
    plant = make_plant()
    drive(plant, 1, thrusts=lambda n: (1.25, 3.0, 0.5))
    assert plant.thrust_vertical_held == 1.25 and plant.thrust_differential_held == 2.5
    assert plant.thrust_port_actual == pytest.approx(3.0)


def test_scenario_set_point_errors_reach_the_actual_thrusts():
    plant = make_plant(vertical_forward_setpoint_error=1.8, port_forward_setpoint_error=0.5)
    drive(plant, 1, thrusts=lambda n: (2.0, 1.5, 1.5))
    assert plant.thrust_vertical_actual == pytest.approx(0.2)
    assert plant.thrust_port_actual - plant.thrust_starboard_actual == pytest.approx(-0.5)
    assert plant.thrust_vertical_held == 2.0  # the echo is the command, not the thrust


def test_reduced_model_outputs_it_cannot_compute_are_zero():
    plant = make_plant(dynamics="reduced")
    drive(plant, 10)
    assert (plant.pitch, plant.roll, plant.surge_speed, plant.north, plant.east) == (0, 0, 0, 0, 0)
