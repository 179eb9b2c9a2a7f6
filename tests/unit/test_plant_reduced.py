"""The reduced model inside SeaSquirtPlant: eq. 2.2.2 / 6.2.1 exactly, timing, echo."""

import math

import pytest

from seasquirt_fmus.common.ports import PLANT_INPUTS, PLANT_OUTPUTS
from seasquirt_fmus.common.reduced_model import (DEPTH_IDENTIFIED, HEADING_NOMINAL,
                                                 reduced_step)
from seasquirt_fmus.plant.slave import SeaSquirtPlant
from tests.support import T


def make_plant(**parameters):
    plant = SeaSquirtPlant(instance_name="plant")
    plant.setup_experiment(0.0)
    plant.dynamics = "reduced"
    for name, value in parameters.items():
        setattr(plant, name, value)
    plant.exit_initialization_mode()
    assert plant._failed is None, plant._failed
    return plant


def test_every_port_of_the_contract_is_registered():
    names = {v.name for v in SeaSquirtPlant(instance_name="p").vars.values()}
    for port in PLANT_INPUTS + PLANT_OUTPUTS:
        assert port.name in names


def test_reduced_plant_follows_eq_2_2_2_and_6_2_1_exactly():
    plant = make_plant(initial_depth=5.0, initial_heading=170.0)
    depth, rate, yaw, yaw_rate = 5.0, 0.0, 170.0, 0.0
    for n in range(50):
        t_v, t_p, t_s = 2.0 * math.sin(0.3 * n), 1.0 + 0.5 * math.cos(0.2 * n), 1.0
        plant.thrust_vertical, plant.thrust_port, plant.thrust_starboard = t_v, t_p, t_s
        assert plant.do_step(n * T, T)
        depth, rate = reduced_step(depth, rate, t_v, DEPTH_IDENTIFIED, T)
        yaw, yaw_rate = reduced_step(yaw, yaw_rate, t_p - t_s, HEADING_NOMINAL, T)
        assert plant.depth == pytest.approx(depth, abs=1e-12)
        assert plant.depth_rate == pytest.approx(rate, abs=1e-12)
        assert plant.yaw_rate == pytest.approx(yaw_rate, abs=1e-12)
        assert plant.heading == pytest.approx(((yaw + 180.0) % 360.0) - 180.0, abs=1e-9)
        assert -180.0 < plant.heading <= 180.0
        assert plant.thrust_vertical_held == t_v
        assert plant.thrust_differential_held == pytest.approx(t_p - t_s)
        # 0.05 ft quantization of Section 4.1, no noise by default
        assert plant.depth_measured == pytest.approx(round(depth / 0.05) * 0.05, abs=1e-9)


def test_communication_step_of_T_over_4_gives_the_same_samples():
    coarse = make_plant()
    fine = make_plant()
    for n in range(40):
        previous_depth = coarse.depth
        coarse.thrust_vertical = fine.thrust_vertical = 3.0 * math.sin(0.4 * n)
        coarse.do_step(n * T, T)
        for j in range(4):
            fine.do_step(n * T + j * T / 4, T / 4)
            if j < 3:  # discrete model: x(n) holds until (n+1) T
                assert fine.depth == previous_depth
        assert fine.depth == coarse.depth
        assert fine.depth_measured == coarse.depth_measured
        assert fine.thrust_vertical_held == coarse.thrust_vertical_held


def test_unknown_dynamics_is_rejected_naming_the_parameter():
    plant = SeaSquirtPlant(instance_name="p")
    plant.setup_experiment(0.0)
    plant.dynamics = "bogus"  # bypasses the checked setter: initialize() must catch it
    plant.exit_initialization_mode()
    assert "dynamics" in plant._failed and "bogus" in plant._failed
    assert plant.do_step(0.0, T) is False


def test_buoyancy_events_and_cross_flow_torque_shift_the_reduced_biases():
    plain = make_plant()
    shifted = make_plant(buoyancy_events="1.0:0.5", yaw_torque_disturbance=0.056)
    for n in range(10):
        plain.do_step(n * T, T)
        shifted.do_step(n * T, T)
    # from t = 1 s on, c = W - B is 0.5 lbf lower: 4 samples of b1 (u + c) less depth ...
    assert shifted.depth_rate < plain.depth_rate
    depth, rate = 5.0, 0.0
    for n in range(10):
        forcing = -0.5 if n * T >= 1.0 - 1e-9 else 0.0
        depth, rate = reduced_step(depth, rate, forcing, DEPTH_IDENTIFIED, T)
    assert shifted.depth == pytest.approx(depth, abs=1e-12)
    # ... and 0.056 ft lbf of torque is 0.1 lbf of differential thrust (Y_T = 0.56 ft)
    yaw, yaw_rate = 0.0, 0.0
    for n in range(10):
        yaw, yaw_rate = reduced_step(yaw, yaw_rate, 0.1, HEADING_NOMINAL, T)
    assert shifted.heading == pytest.approx(yaw, abs=1e-9)
