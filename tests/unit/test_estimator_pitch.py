"""The pitch term of the depth model (parts/pitch.py).

The plant is the tests' own (tests/support.py): eq. 2.2.2's heave with known parameters, and the
depth moved by the kinematic term -u sin(theta) of a measured pitch motion,
integrated finely over each interval (the estimator only sees the pitch at the
sample instants).
"""

import math

import numpy as np
import pytest

from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor
from tests.support import T, oracle_reduced_step

B1, A1, A2, B2, C = 0.002, 0.9, -0.1, 0.02, -0.3  # eq. 2.2.2 depth parameters (Section 3.2)
SPEED = 2.0  # [ft/s] forward speed u
PITCH_AMPLITUDE = 3.0  # [deg] a turn-sized pitch swing
PITCH_PERIOD = 8.0  # [s]
NOISE = 0.01  # [ft] depth gauge noise standard deviation
SAMPLES = 1500


def _pitch_deg(t):
    return PITCH_AMPLITUDE * math.sin(2.0 * math.pi * t / PITCH_PERIOD)


def _fly(speed, seed=3):
    """Truth and sensor per sample: (depth, measurement, control u(N-1), pitch) lists."""
    rng = np.random.default_rng(seed)
    d, w, held = 10.0, 0.0, 0.0
    rows = []
    substeps = 20
    for n in range(SAMPLES):
        t = n * T
        rows.append((d, d + NOISE * rng.standard_normal(), held, _pitch_deg(t)))
        thrust = 1.0 if (t // 10.0) % 2 == 0 else -1.0  # [lbf] square wave, 20 s period
        forcing = thrust + C
        kinematic = sum(-speed * math.sin(math.radians(_pitch_deg(t + (k + 0.5) * T / substeps)))
                        for k in range(substeps)) * T / substeps
        d, w = oracle_reduced_step(d, w, forcing, b1=B1, a1=A1, a2=A2, b2=B2)
        d += kinematic
        held = thrust
    return rows


def _known_parameter_estimator(pitch_speed):
    return EstimatorSupervisor(EstimatorConfig(
        channel="depth", q_b1=0.0, q_a1=0.0, q_a2=0.0, q_b2=0.0, q_c=0.0,
        b1_initial=B1, a1_initial=A1, a2_initial=A2, b2_initial=B2, c_initial=C,
        q_forward_error=0.0, forward_setpoint_error_initial=0.0, fbi_enable=False,
        excitation_enable=False, pitch_speed=pitch_speed))


def _depth_error_rms(rows, pitch_speed):
    supervisor = _known_parameter_estimator(pitch_speed)
    errors = []
    for n, (depth, measurement, control, pitch) in enumerate(rows):
        supervisor.sample(measurement, control, 10.0, pitch=pitch)
        if n >= 100:
            errors.append(supervisor.state_estimate - depth)
    return float(np.sqrt(np.mean(np.square(errors))))


def test_the_pitch_term_explains_the_pitch_driven_depth():
    pitched, level = _fly(SPEED), _fly(0.0)
    without = _depth_error_rms(pitched, 0.0)
    with_term = _depth_error_rms(pitched, SPEED)
    floor = _depth_error_rms(level, 0.0)  # the same filter on a vehicle that does not pitch
    print(f"depth estimate error rms: thesis model {without:.4f} ft, with the pitch term "
          f"{with_term:.4f} ft, no pitch motion {floor:.4f} ft")
    # 3 deg at 2 ft/s moves the depth at up to 0.1 ft/s, which eq. 2.2.2 cannot predict
    assert without > 2.0 * floor
    # told the pitch, the filter is as good as on a vehicle that does not pitch
    assert with_term < 1.15 * floor


def test_a_wrong_speed_still_removes_most_of_it():
    pitched = _fly(SPEED)
    without = _depth_error_rms(pitched, 0.0)
    off_by_a_quarter = _depth_error_rms(pitched, 0.75 * SPEED)
    assert off_by_a_quarter < 0.5 * without


def test_off_ignores_the_pitch_input_bit_for_bit():
    rows = _fly(SPEED)
    outputs = []
    for pitch_scale in (1.0, 0.0):
        supervisor = EstimatorSupervisor(EstimatorConfig(channel="depth"))
        trace = []
        for _, measurement, control, pitch in rows[:400]:
            supervisor.sample(measurement, control, 10.0, pitch=pitch_scale * pitch)
            trace.append((supervisor.state_estimate, supervisor.rate_estimate, supervisor.b2,
                          supervisor.c, supervisor.forward_setpoint_error))
        outputs.append(trace)
    assert outputs[0] == outputs[1]


@pytest.mark.parametrize("setting", [dict(channel="heading"), dict(method="rls")])
def test_pitch_speed_needs_the_depth_ekf(setting):
    with pytest.raises(ValueError, match="pitch_speed"):
        EstimatorConfig(pitch_speed=2.0, **setting).resolved()


def test_pitch_speed_out_of_range_names_it():
    with pytest.raises(ValueError, match="pitch_speed = -1"):
        EstimatorConfig(pitch_speed=-1.0).resolved()


def _rates(rows, samples=400, **options):
    """(rate_estimate, the pitch term's rate) per sample of a default-tuned depth estimator."""
    supervisor = EstimatorSupervisor(EstimatorConfig(channel="depth", pitch_speed=SPEED,
                                                     **options))
    trace = []
    for _, measurement, control, pitch in rows[:samples]:
        supervisor.sample(measurement, control, 10.0, pitch=pitch)
        trace.append((supervisor.rate_estimate, supervisor.part("pitch").rate,
                      supervisor.state_estimate))
    return trace


def test_pitch_rate_feedback_adds_its_share_of_the_pitch_rate_to_the_rate_estimate():
    rows = _fly(SPEED)
    heave = _rates(rows)
    for share in (1.0, 0.5):
        fed = _rates(rows, pitch_rate_feedback=share)
        # the filter itself is untouched: the same depth estimate, bit for bit
        assert [s for _, _, s in fed] == [s for _, _, s in heave]
        for (rate, pitch_rate, _), (w, _, _) in zip(fed, heave):
            assert rate == pytest.approx(w + share * pitch_rate, abs=1e-15)
    assert max(abs(p) for _, p, _ in heave) > 0.05  # [ft/s] the swing is there to add


def test_pitch_rate_feedback_acts_only_from_its_speed_up():
    rows = _fly(SPEED)
    heave = _rates(rows)
    below = _rates(rows, pitch_rate_feedback=1.0, pitch_feedback_speed=2.5)  # told 2 ft/s
    assert below == heave
    at = _rates(rows, pitch_rate_feedback=1.0, pitch_feedback_speed=SPEED)
    assert at == _rates(rows, pitch_rate_feedback=1.0)


def test_pitch_rate_feedback_needs_the_pitch_term_and_a_share_in_0_1():
    with pytest.raises(ValueError, match="pitch_rate_feedback = 1.0 needs the pitch term"):
        EstimatorConfig(channel="depth", pitch_rate_feedback=1.0).resolved()
    with pytest.raises(ValueError, match="pitch_rate_feedback = 1.5"):
        EstimatorConfig(channel="depth", pitch_speed=2.0, pitch_rate_feedback=1.5).resolved()
    with pytest.raises(ValueError, match="pitch_feedback_speed = -1"):
        EstimatorConfig(channel="depth", pitch_feedback_speed=-1.0).resolved()
