"""Named loops, declared once: the parameters each FMU takes over its defaults.

A profile maps an FMU's model name to the parameters it sets (for the
estimator: its depth channel's instance only; the heading estimator keeps its
defaults in every profile). Studies, tests and scenarios take them from here:

- ``thesis``: the loop as the thesis had it (Section 4.1's Q and its fixed R, no
  thrust map, FBI on every quiet window, eq. 2.2.2 without the pitch term; eq. 3.2.5
  without feedforward or the hold trim; the robust law without its bias term);
- ``default``: every FMU at its defaults (the ``autonomous`` scenario);
- ``accelerometer``: the recommended vehicle, the defaults with the vertical
  accelerometer aiding the depth the laws feed back (the
  ``autonomous-accelerometer`` scenario, which also connects the sensor).
"""

from ..estimator.ekf_model import THESIS_Q_DEPTH

__all__ = ["THESIS_DEPTH_ESTIMATOR", "THESIS_CONTROLLER", "RECOMMENDED_DEPTH_ESTIMATOR",
           "PROFILES", "profile"]

# The depth estimator as the thesis had it: parameters to pass over the defaults,
# for the replication studies and the baseline row of the learning campaign.
THESIS_DEPTH_ESTIMATOR = dict(zip(("q_b1", "q_a1", "q_a2", "q_b2", "q_c", "q_d", "q_w"),
                                  THESIS_Q_DEPTH),
                              q_forward_error=0.0, fbi_thrust_spread_limit=1000.0,
                              pitch_speed=0.0, r_noise_reference=0.0)
# The laws as the thesis had them: each controller's parameters that the learning
# work (feedforward, the robust law's bias term, the hold trim) changed.
THESIS_CONTROLLER = {
    "PolePlacementController": {"feedforward": False, "robust_bias": False,
                                "hold_integral_time": 0.0},
    "LQGController": {"feedforward": False, "robust_bias": False, "hold_integral_time": 0.0},
    "SlidingModeController": {"robust_bias": False, "hold_integral_time": 0.0},
    "RobustController": {"robust_bias": False}}
# The recommended vehicle's depth estimator: told the accelerometer's noise [ft/s^2]
RECOMMENDED_DEPTH_ESTIMATOR = {"accelerometer_noise": 0.003}

PROFILES = {
    "thesis": {"SeaSquirtEstimator": THESIS_DEPTH_ESTIMATOR, **THESIS_CONTROLLER},
    "default": {},
    "accelerometer": {"SeaSquirtEstimator": RECOMMENDED_DEPTH_ESTIMATOR},
}


def profile(name: str) -> dict:
    """{FMU model name: {parameter: value}} of profile ``name`` (a copy).

    Raises
    ------
    KeyError
        Naming the profile and the ones there are.
    """
    if name not in PROFILES:
        raise KeyError(f"no profile {name!r}; the profiles are {', '.join(PROFILES)}")
    return {fmu: dict(parameters) for fmu, parameters in PROFILES[name].items()}
