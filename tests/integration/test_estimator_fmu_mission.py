"""The estimator FMUs in the six-dof autonomous mission (Section 6.2.2), shortened.

Three runs through the orchestrator and the built FMUs (about 15-25 s of wall time):

* the ``autonomous`` scenario itself (480 s, poor initial estimates): the
  heading estimate hc settles near the injected 0.5 lbf thruster deficit and the
  depth estimator's forcing offset past the dead band, c - e_f (thrust map,
  common/thrust_map.py), takes up the 2.05 lbf of buoyancy and set-point error,
  without excitation chatter;
* a test-local mission at a constant 5 ft (two heading turns, the "arrows" of
  Fig. 6.11) started from good estimates: Table 5.1 never excites;
* the same with ``corruption_time = 70`` (the thesis's estimate change at 150 s,
  moved earlier to keep the run short): excitation starts, the estimates are
  re-learnt (c by fast buoyancy identification), excitation stops.

Tolerances come from the measurements reported in the estimator readme
("Six-dof findings"): the six-dof plant's effective buoyancy varies between about
1.2 and 2.0 lbf with the manoeuvre (pitch trim at 2 ft/s), so c - e_f is asserted
to +-0.35 lbf of -2.05, the band the mission's acceptance uses; hc to +-0.15 lbf.
"""

from pathlib import Path

import numpy as np
import pytest

from tests.support import T, fly

pytestmark = pytest.mark.integration

SEED = 2  # the scenario seed these numbers were measured with

# Good initial estimates (Section 6.2.2: "initialized to good initial values
# obtained from previous tests"): an autonomous run's learned values (seed 1, the
# depth model with the pitch term the scenario turns on: its a1 and b2 are those
# of the heave without the pitch-driven depth rate, 0.923 and 0.062 against
# 0.975 and 0.029 for eq. 2.2.2 alone).
SHORT_MISSION = """
extends = "autonomous"
name = "estimator-mission-short"
[experiment]
stop_time = 240.0
seed = {seed}
[components.mission.parameters]
schedule = "0 5 0 1.68; 40 5 30 1.68; 160 5 0 1.68"
[components.estimator_depth.parameters]
b1_initial = 0.0049
a1_initial = 0.923
a2_initial = -0.16
b2_initial = 0.062
c_initial = -0.2
forward_setpoint_error_initial = 1.8
corruption_time = {corruption}
[components.estimator_heading.parameters]
b1_initial = 0.237
a1_initial = 0.917
a2_initial = -0.0051
b2_initial = 1.78
c_initial = 0.51
"""


def _run(built_fmus, reference):
    return fly(reference, fmu_dir=Path(built_fmus["SeaSquirtEstimator"]).parent)


def _short(built_fmus, tmp_path, corruption):
    path = tmp_path / f"short_{corruption:g}.toml"
    path.write_text(SHORT_MISSION.format(seed=SEED, corruption=corruption))
    return _run(built_fmus, path)


def _edges(flag):
    flag = np.asarray(flag) > 0.5
    rising = np.nonzero(~flag[:-1] & flag[1:])[0] + 1
    falling = np.nonzero(flag[:-1] & ~flag[1:])[0] + 1
    return rising, falling


def test_autonomous_mission_learns_hc_and_c_without_chatter(built_fmus):
    result = _run(built_fmus, "autonomous")
    hc = result["estimator_heading.c"][-1]
    c = result["estimator_depth.c"][-1] - result["estimator_depth.forward_setpoint_error"][-1]
    exciting = result["estimator_depth.exciting"]
    starts, _ = _edges(exciting)
    print(f"autonomous: hc {hc:.3f} lbf, depth c - e_f {c:.3f} lbf, depth exciting "
          f"{100 * np.mean(exciting):.1f}% in {len(starts)} episode(s), heading exciting "
          f"{100 * np.mean(result['estimator_heading.exciting']):.1f}%")
    assert abs(hc - 0.5) < 0.15
    assert abs(c + 2.05) < 0.35
    # No chatter: measured 1 episode (183-200 s) with seed 1, none with seeds 2 and 3.
    assert len(starts) <= 2 and np.mean(exciting) < 0.1
    assert result["estimator_depth.safety_net_active"].mean() < 0.05


def test_good_estimates_at_constant_depth_never_excite(built_fmus, tmp_path):
    result = _short(built_fmus, tmp_path, -1.0)
    for channel, limit in (("depth", 0.05), ("heading", 0.9)):
        average = np.abs(result[f"estimator_{channel}.residual_average"][200:])  # from 40 s
        print(f"{channel}: max |residual average| from 40 s {average.max():.4f}, limit {limit}")
        assert not result[f"estimator_{channel}.exciting"].any()
        assert average.max() < 0.5 * limit  # measured .009 ft and .18 deg
    assert result["estimator_depth.buoyancy_identifications"][-1] == 0


def test_corrupted_depth_estimates_start_excitation_relearn_and_stop(built_fmus, tmp_path):
    result = _short(built_fmus, tmp_path, 70.0)
    time = result.time
    corrupt = int(round(70.0 / T))
    exciting = result["estimator_depth.exciting"] > 0.5
    c = result["estimator_depth.c"]
    assert c[corrupt] == pytest.approx(-1.0, abs=0.05)
    offset = c - result["estimator_depth.forward_setpoint_error"]
    assert not exciting[:corrupt].any()
    starts, stops = _edges(exciting)
    fbi = time[1:][np.diff(result["estimator_depth.buoyancy_identifications"]) > 0]
    depth = result["plant.depth"]
    tail = time >= time[-1] - 40.0
    print(f"corrupted at 70 s; excitation on {time[starts]} off {time[stops]}; FBI at {fbi}; "
          f"final c - e_f {offset[-1]:.3f}; last 40 s depth mean {depth[tail].mean():.3f} ft, "
          f"std {depth[tail].std():.4f} ft")
    # Measured (seed 2): excitation 106.4-127.8 s, FBI 149.6 s, c -1.94.
    assert len(starts) == 1 and len(stops) == 1
    assert time[starts[0]] - 70.0 < 45.0  # the average needs ~20 s to build, plus margin
    assert time[stops[0]] - time[starts[0]] >= 20.0 - T  # kept at least t
    assert not exciting[stops[0]:].any()
    assert len(fbi) >= 1 and fbi[0] > 70.0
    assert abs(offset[-1] + 2.05) < 0.35
    assert not (result["estimator_depth.adapting"][tail] > 0.5).any()
    assert abs(depth[tail].mean() - 5.0) < 0.1 and depth[tail].std() < 0.1
