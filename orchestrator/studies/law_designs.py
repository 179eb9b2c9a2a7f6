"""The designs the law-design study flies: per law, its base campaign and its design sweep.

Every design sets its law's parameters explicitly (``[fixed]`` values of the
depth controller over the law's learning-study campaign), so a campaign flies
the same loop whatever the FMUs' defaults become. The first design of each
law is the thesis's (Section 3.2); the pairs are chosen so that, on the
identified depth model (a1 = .9, b1 = .002, b2 = .02), they span from it to a
slow position pole with a fast rate pole (.86 / .3).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Design", "Law", "AS_FLOWN", "PAIRS", "LQG_DESIGNS", "SM_DESIGNS", "FIXED_PD",
           "BUOYANCY_JUMP", "LAWS", "additions"]


@dataclass(frozen=True)
class Design:
    """One design: a label and the ``[fixed]`` values it sets over its base campaign."""

    label: str
    name: str  # the campaign's name (its folder)
    fixed: dict = field(default_factory=dict)
    scenario: str | None = None  # another scenario than the base's (the fixed PD)
    base: str = "learning-pp"  # the vehicles, the mission, the estimator and the judge


@dataclass(frozen=True)
class Law:
    """A law's sweep: the designs, whether the additions are flown on the pair chosen,
    and the nominal missions a choice must fly: the default vehicle, the accelerometer
    vehicle and the buoyancy jump (each a scenario or a tuple of layered scenarios)."""

    key: str
    title: str
    designs: tuple
    with_additions: bool
    nominal_scenarios: tuple


def _poles(first, second):
    return {"controller_depth.pole_1": first, "controller_depth.pole_2": second}


def _lqg(q1, q2, r=0.15):
    return {"controller_depth.q1": q1, "controller_depth.q2": q2, "controller_depth.r": r}


def _sm(lambda_slope, mu):
    return {"controller_depth.lambda_slope": lambda_slope, "controller_depth.mu": mu}


# What every design flies besides its own values, set explicitly as the sweep was
# first flown (the FMUs' defaults then), so a design changes the depth law alone
# whatever the defaults become: the heading law at the thesis's design, Table
# 5.1's gate without the residual's RMS and the depth EKF's R fixed.
_GATE_AS_FLOWN = {"estimator_depth.residual_rms_limit": 0.0,
                  "estimator_depth.r_noise_reference": 0.0}
AS_FLOWN = {
    "learning-pp": {"controller_heading.pole_1": 0.7, "controller_heading.pole_2": 0.8,
                    **_GATE_AS_FLOWN},
    "learning-lqg": {"controller_heading.q1": 4.0, "controller_heading.q2": 1.0,
                     "controller_heading.r": 0.15, **_GATE_AS_FLOWN},
    "learning-sm": {"controller_heading.lambda_slope": 1.0, "controller_heading.mu": 0.9,
                    **_GATE_AS_FLOWN},
}
NO_FEEDFORWARD = {"controller_depth.feedforward": False}
NO_TRIM = {"controller_depth.hold_integral_time": 0.0}
# The pole pair of the depth law: the thesis's (.7 / .8), the fast rate pole a first
# measurement pointed at (.86 / .2, as a fixed PD's), and pairs between them.
# The holds' thrust std grows about as 2 - pole_1 - pole_2 (the loop's gain on the
# gauge's noise), so pairs summing to more than about 1.15 may meet its target.
PAIRS = (
    Design("PP, the thesis's poles .7 / .8", "design-pp-70-80", _poles(0.7, 0.8)),
    Design("PP, poles .86 / .2", "design-pp-86-20", _poles(0.86, 0.2)),
    Design("PP, poles .8 / .2", "design-pp-80-20", _poles(0.8, 0.2)),
    Design("PP, poles .86 / .3", "design-pp-86-30", _poles(0.86, 0.3)),
    Design("PP, poles .9 / .3", "design-pp-90-30", _poles(0.9, 0.3)),
    Design("PP, poles .8 / .4", "design-pp-80-40", _poles(0.8, 0.4)),
    Design("PP, poles .86 / .4", "design-pp-86-40", _poles(0.86, 0.4)),
    Design("PP, poles .86 / .5", "design-pp-86-50", _poles(0.86, 0.5)),
    Design("PP, poles .9 / .5", "design-pp-90-50", _poles(0.9, 0.5)),
)
# LQG's weights (eq. 3.2.7, R = .15): the thesis's Q = diag(4, 1) places .881 +- .079j
# on the identified model, diag(16, 1) .842 +- .118j; with the rate weighted twice the
# position, diag(40, 80), (80, 160), (160, 320) and (250, 500) place about .86 / .63,
# .86 / .5, .86 / .4 and .86 / .32 (the discrete Riccati equation, lqg.py).
LQG_DESIGNS = tuple(
    Design(label, name, _lqg(q1, q2), base="learning-lqg") for label, name, q1, q2 in (
        ("LQG, the thesis's Q = diag(4, 1)", "design-lqg-4-1", 4.0, 1.0),
        ("LQG, Q = diag(16, 1)", "design-lqg-16-1", 16.0, 1.0),
        ("LQG, Q = diag(40, 80): about .86 / .63", "design-lqg-40-80", 40.0, 80.0),
        ("LQG, Q = diag(80, 160): about .86 / .5", "design-lqg-80-160", 80.0, 160.0),
        ("LQG, Q = diag(160, 320): about .86 / .4", "design-lqg-160-320", 160.0, 320.0),
        ("LQG, Q = diag(250, 500): about .86 / .3", "design-lqg-250-500", 250.0, 500.0)))
# Sliding mode's surface pole 1 - lambda T and boundary-layer pole mu - eta / Phi
# (eta = .1, Phi = .5): the thesis's lambda = 1, mu = .9 place .8 / .7.
SM_DESIGNS = tuple(
    Design(label, name, _sm(slope, mu), base="learning-sm") for label, name, slope, mu in (
        ("SM, the thesis's surface and layer poles .8 / .7", "design-sm-80-70", 1.0, 0.9),
        ("SM, poles .86 / .5", "design-sm-86-50", 0.7, 0.7),
        ("SM, poles .86 / .4", "design-sm-86-40", 0.7, 0.6),
        ("SM, poles .86 / .3", "design-sm-86-30", 0.7, 0.5),
        ("SM, poles .8 / .3", "design-sm-80-30", 1.0, 0.5)))

FIXED_PD = Design("fixed PD, 8 lbf/ft and 12 lbf s/ft", "design-fixed-pd",
                  scenario="autonomous-fixed-pd")

# A design that meets the learning vehicles' steps may still fail a fault the
# supervisor is built for: at poles .86 / .3 the 2 lbf buoyancy loss of
# fault-buoyancy-jump leaves the holds' thrust std at 0.4-1 lbf (the thesis's
# poles 0.1 lbf), so a choice flies it too.
BUOYANCY_JUMP = "fault-buoyancy-jump"
LAWS = {
    "pp": Law("pp", "Pole placement", PAIRS, True,
              ("autonomous", "autonomous-accelerometer", BUOYANCY_JUMP)),
    "lqg": Law("lqg", "LQG", LQG_DESIGNS, False,
               ("autonomous-lqg", "autonomous-lqg-accelerometer",
                (BUOYANCY_JUMP, "autonomous-lqg"))),
    "sm": Law("sm", "Sliding mode", SM_DESIGNS, False,
              ("autonomous-sm", "autonomous-sm-accelerometer", (BUOYANCY_JUMP, "autonomous-sm"))),
}


def additions(pair: Design) -> tuple:
    """``pair`` without the feedforward, without the hold trim, and without both."""
    return (Design(f"{pair.label}, no feedforward", f"{pair.name}-noff",
                   {**pair.fixed, **NO_FEEDFORWARD}, base=pair.base),
            Design(f"{pair.label}, no hold trim", f"{pair.name}-notrim",
                   {**pair.fixed, **NO_TRIM}, base=pair.base),
            Design(f"{pair.label}, neither", f"{pair.name}-bare",
                   {**pair.fixed, **NO_FEEDFORWARD, **NO_TRIM}, base=pair.base))
