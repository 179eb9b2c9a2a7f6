"""What the beyond-the-thesis study flies: its loops, cases and campaign rows.

The values a nominal row shares with a Monte Carlo row (the drifting gyro, the
thruster lag, the options of the fast rows and of the speed schedule) are read
from the campaign's ``[fixed]`` table in ``orchestrator/campaigns/``, so the two
rows fly the same vehicle change by construction. They are read when first
asked for (:func:`campaign_overrides`), not when the CLI imports this module.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from seasquirt_fmus.plant.sixdof import CALIBRATED

from ...campaign import load_campaign

__all__ = ["NOMINAL_SEEDS", "DEFAULT_RUNS", "TURN_WINDOW", "HOLD_MARGIN", "SHARE_MARGIN",
           "Loop", "loops", "loop_rows", "campaign_overrides", "GYRO_MISSIONS", "GYRO_ROWS",
           "GYRO_OFF", "gyro_plant", "gyro_on", "LAG_TIME_CONSTANTS", "LAG_MODES", "LAG_ROWS",
           "LAG_SCENARIOS", "lag_campaign_time_constant", "lag_guess", "speed_priority",
           "pitch_rate", "SPEED_SCENARIO", "SPEED_SEGMENT", "SPEED_MODES", "SPEED_IMPROVED",
           "SPEED_ROWS", "speed_improved_overrides", "CRUISE_DRAG", "CALIBRATED_MOMENTS",
           "TURN_CONDITIONS", "SLOW_PITCH_RATE_SPEEDS", "FAST_SPEED", "FAST_ROWS", "TRIM_STEP",
           "TRIM_SETTLE", "TRIM_SPEEDS"]

NOMINAL_SEEDS = (1, 2, 3, 4, 5)
DEFAULT_RUNS = 200  # [vehicles] per Monte Carlo row: a share to about +-3 points
TURN_WINDOW = 15.0  # [s] after a heading command change, inside a depth hold
HOLD_MARGIN = 10.0  # [s] the depth command constant this long before the turn
SHARE_MARGIN = 0.02  # a Monte Carlo share must move by more than 2 points to count


@functools.cache
def campaign_overrides(name: str, base: str | None = None) -> tuple:
    """The ``[fixed]`` table of campaign ``name`` as ``component.parameter=value`` overrides.

    Without the keys campaign ``base`` fixes to the same values (what ``name``
    adds to it). Numbers are written as ``%g``, booleans as TOML's ``true`` /
    ``false``, strings bare (:func:`seasquirt.scenario.apply_overrides` reads
    each back as the value the campaign sets).
    """
    fixed = load_campaign(name).fixed
    inherited = load_campaign(base).fixed if base else {}
    return tuple(f"{key}={_override_text(value)}" for key, value in fixed.items()
                 if key not in inherited or inherited[key] != value)


def _override_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def _fixed_value(name: str, key: str):
    fixed = load_campaign(name).fixed
    if key not in fixed:
        raise ValueError(f"campaign {name!r} fixes no {key!r}: the beyond study reads it there")
    return fixed[key]


@dataclass(frozen=True)
class Loop:
    """One compared loop: its label, scenario and overrides, and its learning campaign."""

    label: str
    scenario: str
    overrides: tuple
    campaign: str


def loops() -> tuple:
    """The thesis's loop, the FMUs' defaults (`autonomous`, no pitch term), the pitch term."""
    return (Loop("thesis's loop", "autonomous-baseline", (), "learning-baseline"),
            Loop("FMUs' defaults", "autonomous",
                 campaign_overrides("learning-no-pitch", "learning-pp"), "learning-no-pitch"),
            Loop("+ pitch term", "autonomous", (), "learning-pp"))


def loop_rows() -> tuple:
    """(label, campaign) of :func:`loops`, the pitch section's Monte Carlo rows."""
    return tuple((loop.label, loop.campaign) for loop in loops())


# The gyro-aided heading: a gyro with errors to estimate (the plant's default gyro is
# ideal) and the aided heading's weights for it, as the Monte Carlo rows fly them.
GYRO_ROWS = (("thesis's heading EKF", "learning-gyro-off"),
             ("gyro-aided heading", "learning-gyro"))
GYRO_OFF = ("estimator_heading.gyro_noise=0",)
# (scenario, fault window [s] or None): the compass calm, bursting, held through a turn
GYRO_MISSIONS = (("autonomous", None), ("fault-compass-noise", (60.0, 80.0)),
                 ("fault-compass-dropout", (108.0, 133.0)))


def gyro_plant() -> tuple:
    """The drifting gyro's plant overrides (``learning-gyro-off``'s [fixed])."""
    return campaign_overrides(GYRO_ROWS[0][1], "learning-pp")


def gyro_on() -> tuple:
    """The gyro-aided heading's overrides (what ``learning-gyro`` adds to the gyro)."""
    return campaign_overrides(GYRO_ROWS[1][1], GYRO_ROWS[0][1])


# The thruster lag: a lag the plant has and the loop ignores, is told (a bench test's
# value) or fits on line from a guess (estimator readme "Thruster lag").
LAG_TIME_CONSTANTS = (0.2, 0.5, 1.0)  # [s] the nominal sweep
LAG_MODES = ("ignored", "known", "identified")
LAG_ROWS = (("no lag (`learning-pp`)", "learning-pp"),
            ("0.5 s lag, ignored", "learning-lag-ignored"),
            ("0.5 s lag, known", "learning-lag-known"),
            ("0.5 s lag, identified", "learning-lag-identified"))
LAG_SCENARIOS = (("thesis's loop", "autonomous-baseline"),
                 ("FMUs' defaults + pitch term", "autonomous"))


def lag_campaign_time_constant() -> float:
    """[s] The Monte Carlo rows' thruster lag (``learning-lag-ignored``'s)."""
    return float(_fixed_value("learning-lag-ignored", "plant.thrust_time_constant"))


def lag_guess() -> float:
    """[s] Where the on-line fit starts (``learning-lag-identified``'s: one sample period)."""
    return float(_fixed_value("learning-lag-identified",
                              "estimator_depth.thrust_time_constant_initial"))


# The turn-induced transients' two options (controller readme "Mixing",
# SeaSquirtEstimator readme), as the fast Monte Carlo rows set them.
SLOW_PITCH_RATE_SPEEDS = (1.0, 2.0)  # [ft/s] where the pitch rate fed back is measured too
FAST_SPEED = 3.0  # [ft/s] autonomous-fast's
FAST_ROWS = (("heading priority (`learning-fast`)", "learning-fast"),
             ("speed priority", "learning-fast-speed-priority"),
             ("speed priority + pitch rate fed back", "learning-fast-pitch-rate"))


def speed_priority() -> tuple:
    """Speed priority in the heading mixing (``learning-fast-speed-priority``'s)."""
    return campaign_overrides(FAST_ROWS[1][1], FAST_ROWS[0][1])


def pitch_rate() -> tuple:
    """The pitch term's rate fed back (what ``learning-fast-pitch-rate`` adds)."""
    return campaign_overrides(FAST_ROWS[2][1], FAST_ROWS[1][1])


# Speed as a scheduled variable, on `autonomous-speeds` (autonomous's schedule at 2, 1,
# 3 and 2 ft/s, 480 s each), the estimators told the speed or not.
SPEED_SCENARIO = "autonomous-speeds"
SPEED_SEGMENT = 480.0  # [s]
SPEED_MODES = ("off", "pitch", "relearn", "recall")
SPEED_IMPROVED = "recall + speed priority + pitch rate"
SPEED_ROWS = (("`off` (the thesis's loop)", "learning-speeds-off"),
              ("`recall` (the scenario's)", "learning-speeds-recall"))


def speed_improved_overrides() -> tuple:
    """:data:`SPEED_IMPROVED`'s options on `recall`: speed priority, the pitch rate fed
    back from a told 2.5 ft/s up (what ``learning-speeds-improved`` adds)."""
    return campaign_overrides("learning-speeds-improved", SPEED_ROWS[1][1])


# Where turns move the depth: the nominal vehicle at the thesis's flight speeds (the
# whole `autonomous` mission at one speed, the pitch term told it) and at 2 ft/s with
# the Monte Carlo set's strongest couplings (+50 % on the calibrated Munk moment
# M_uw = 0.29 or sway-yaw moment N_uv = -0.05). Each of the two horizontal thrusters
# carries half the axial drag X_u|u| u^2 at a steady cruise (eq. 6.2.3: 1.68 lbf at 2 ft/s).
CRUISE_DRAG = -CALIBRATED.X_uu / 2.0  # [lbf/(ft/s)^2] forward thrust per thruster over u^2
CALIBRATED_MOMENTS = {"M_uw": CALIBRATED.M_uw, "N_uv": CALIBRATED.N_uv}  # the plant default's
TURN_CONDITIONS = (("1 ft/s", 1.0, {}), ("2 ft/s (`autonomous`)", 2.0, {}), ("3 ft/s", 3.0, {}),
                   ("2 ft/s, M_uw x 1.5", 2.0, {"M_uw": 1.5 * CALIBRATED.M_uw}),
                   ("2 ft/s, N_uv x 1.5", 2.0, {"N_uv": 1.5 * CALIBRATED.N_uv}))

TRIM_STEP = 1.0  # [lbf] the vertical thrust step of the open-loop response
TRIM_SETTLE = 60.0  # [s] flown before the step, and after it
TRIM_SPEEDS = (1.0, 2.0, 3.0)  # [ft/s]
