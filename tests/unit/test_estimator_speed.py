"""Speed as a scheduled variable (parts/speed_schedule.py).

The plant is the tests' own (tests/support.py): eq. 2.2.2's heave whose parameters move with the
forward speed (the thrust effectiveness b2 doubles from 2 to 1 ft/s in this
made-up vehicle), flown under a +-1 lbf square wave of thrust with a known
speed schedule; the estimator is told the mission's forward thrust offset per
thruster, F = 0.42 u^2 lbf (eq. 6.2.3).
"""

import math

import numpy as np
import pytest

from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor
from tests.support import T, oracle_reduced_step

CRUISE_DRAG = 0.42  # [lbf/(ft/s)^2] eq. 6.2.3: 1.68 lbf per thruster at 2 ft/s
B1, A1, A2, C = 0.002, 0.9, -0.1, -0.3  # eq. 2.2.2 depth parameters (Section 3.2)
B2 = {2.0: 0.02, 1.0: 0.04}  # [ft/s/lbf] at each speed
NOISE = 0.01  # [ft]
SWITCH = 1500  # the sample at which the speed drops from 2 to 1 ft/s
SAMPLES = 2400


def _offset(speed):
    return CRUISE_DRAG * speed * speed  # [lbf]


def _fly(seed=5):
    """Per sample: (measurement, thrust held over the last interval, speed offset [lbf])."""
    rng = np.random.default_rng(seed)
    d, w, held = 10.0, 0.0, 0.0
    rows = []
    for n in range(SAMPLES):
        speed = 2.0 if n < SWITCH else 1.0
        rows.append((d + NOISE * rng.standard_normal(), held, _offset(speed)))
        thrust = 1.0 if (n // 40) % 2 == 0 else -1.0  # [lbf] square wave, 16 s period
        forcing = thrust + C
        d, w = oracle_reduced_step(d, w, forcing, b1=B1, a1=A1, a2=A2, b2=B2[speed])
        held = thrust
    return rows


def _supervisor(schedule, **changes):
    config = dict(channel="depth", q_forward_error=0.0, fbi_enable=False,
                  speed_schedule=schedule)
    config.update(changes)
    return EstimatorSupervisor(EstimatorConfig(**config))


def _b2_after_the_switch(schedule):
    supervisor = _supervisor(schedule)
    trace = []
    for n, (measurement, held, offset) in enumerate(_fly()):
        supervisor.sample(measurement, held, 10.0, speed_command=offset)
        trace.append(supervisor.b2)
    return np.array(trace), supervisor


def test_the_told_speed_is_the_cruise_thrust_inverted():
    supervisor = _supervisor("relearn")
    supervisor.sample(10.0, 0.0, 10.0, speed_command=1.68)
    assert supervisor.part("speed_schedule").told_speed == pytest.approx(2.0, rel=1e-12)
    supervisor.sample(10.0, 0.0, 10.0, speed_command=_offset(2.2))  # within speed_change
    assert supervisor.part("speed_schedule").told_speed == pytest.approx(2.0, rel=1e-12)


def test_relearning_follows_the_vehicle_the_new_speed_made():
    relearned, supervisor = _b2_after_the_switch("relearn")
    frozen, _ = _b2_after_the_switch("off")
    before = slice(SWITCH - 100, SWITCH)
    assert np.median(relearned[before]) == pytest.approx(B2[2.0], rel=0.2)
    # one hold time (20 s) after the switch: re-learned, against the frozen model's
    # old b2 (measured 0.037 and 0.021; the frozen one gets there only ~40 s later,
    # once its residual has grown enough for Table 5.1 to excite it)
    held = SWITCH + int(round(20.0 / T))
    assert abs(relearned[held] - B2[1.0]) < 0.15 * B2[1.0]
    assert abs(frozen[held] - B2[1.0]) > 0.4 * B2[1.0]
    assert any("told speed 2 -> 1 ft/s: re-learning (relearn)" in text
               for _, text in supervisor.drain_messages())


def test_a_change_resets_the_covariance_and_adapts_for_the_hold_time():
    supervisor = _supervisor("relearn")
    for n in range(400):
        supervisor.sample(10.0, -C, 10.0, speed_command=_offset(2.0))
    assert not supervisor.adapting  # learned and quiet: frozen (Table 5.1)
    supervisor.sample(10.0, -C, 10.0, speed_command=_offset(1.0))
    np.testing.assert_array_equal(supervisor.identifier.P_prior[:5, :5],
                                  supervisor.identifier.P0[:5, :5] + np.diag(
                                      supervisor.identifier.Q[:5]))
    hold = int(round(supervisor.config.hold_time / T))
    adapting = []
    for n in range(hold + 5):
        supervisor.sample(10.0, -C, 10.0, speed_command=_offset(1.0))
        adapting.append(supervisor.adapting)
    assert all(adapting[:hold - 1]) and not adapting[-1]


def test_recall_starts_from_what_was_learned_at_that_speed():
    supervisor = _supervisor("recall")
    rows = _fly()
    for measurement, held, offset in rows:
        supervisor.sample(measurement, held, 10.0, speed_command=offset)
    learned_at_one = supervisor.parameters
    supervisor.sample(rows[-1][0], 0.0, 10.0, speed_command=_offset(2.0))
    learned_at = supervisor.part("speed_schedule").learned_at
    filed = learned_at[round(2.0 / supervisor.config.speed_change)]
    assert supervisor.parameters[3] == pytest.approx(filed[3], rel=1e-12)
    assert filed[3] == pytest.approx(B2[2.0], rel=0.2)
    assert supervisor.part("speed_schedule").learned_at[round(1.0 / 0.25)] == learned_at_one


def test_the_pitch_term_takes_the_told_speed():
    rng = np.random.default_rng(2)
    told = _supervisor("pitch", pitch_speed=2.0)
    fixed = _supervisor("off", pitch_speed=1.0)
    for n in range(300):
        pitch = 3.0 * math.sin(2 * math.pi * n * T / 8.0)
        measurement = 10.0 + NOISE * rng.standard_normal()
        told.sample(measurement, -C, 10.0, pitch=pitch, speed_command=_offset(1.0))
        fixed.sample(measurement, -C, 10.0, pitch=pitch)
        assert told.state_estimate == pytest.approx(fixed.state_estimate, rel=1e-12, abs=1e-12)


def test_off_ignores_the_speed_input_bit_for_bit():
    rows = _fly()[:600]
    traces = []
    for scale in (1.0, 0.0):
        supervisor = _supervisor("off")
        trace = []
        for measurement, held, offset in rows:
            supervisor.sample(measurement, held, 10.0, speed_command=scale * offset)
            trace.append((supervisor.state_estimate, supervisor.b2, supervisor.adapting))
        traces.append(trace)
    assert traces[0] == traces[1]


def test_an_unconnected_speed_is_warned_about():
    supervisor = _supervisor("relearn")
    supervisor.sample(10.0, 0.0, 10.0)
    assert any("is mission.speed_command connected?" in text
               for level, text in supervisor.drain_messages() if level == "warning")


@pytest.mark.parametrize("changes, message", [
    (dict(speed_schedule="relearn", method="rls"), "speed_schedule = 'relearn' needs method"),
    (dict(speed_schedule="sometimes"), "speed_schedule = 'sometimes' is not one of"),
    (dict(cruise_drag=0.0), "cruise_drag = 0.0 must be > 0"),
])
def test_bad_speed_parameters_are_refused_by_name(changes, message):
    with pytest.raises(ValueError, match=message):
        EstimatorConfig(channel="depth", **changes).resolved()
