"""Helpers shared by the control laws: saturation, design checks, the channel's error.

Every adaptive law (pole placement, LQG, sliding mode) designs its gains from
the estimator's parameter estimates at every sample. Early in adaptation those
estimates can be anything (the thesis starts from b2 = 0, Section 4.2.3), so a
law first asks :func:`design_is_usable`; when it says no, the law returns
``None`` and the caller applies the fixed-gain robust law of
:mod:`.robust` for that sample and raises ``robust_active``. A law therefore
never produces a non-finite or unlimited thrust.
"""

import math

from ..common.angles import wrap_period
from ..common.reduced_model import reduced_model_step

__all__ = ["saturate", "controllability_margin", "design_is_usable",
           "all_finite", "position_error", "validate_limit", "validate_pole",
           "reference_feedforward", "state_feedback"]


def saturate(value: float, limit: float) -> float:
    """Clip ``value`` to [-limit, limit] (the +-5 lbf thrust limit of Section 3.2.1)."""
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


def controllability_margin(a1: float, b1: float, b2: float, sample_time: float) -> float:
    """``b1 (1 - a1) + T b2``: zero exactly when (A, B) of eq. 3.2.4 is uncontrollable.

    Notes
    -----
    With :math:`A = [[1, T], [0, a_1]]` and :math:`B = [b_1, b_2]^T` the
    controllability matrix :math:`[B, AB]` has determinant
    :math:`-b_2 (b_1 (1 - a_1) + T b_2)`, so the pair is controllable iff
    :math:`b_2 \\ne 0` and this margin is non-zero. For a physical vehicle
    (b1, b2 > 0, a1 < 1) it is positive.
    """
    return b1 * (1.0 - a1) + sample_time * b2


def all_finite(*values: float) -> bool:
    """True when every value is a finite float."""
    for value in values:
        if not math.isfinite(value):
            return False
    return True


def design_is_usable(a1: float, b1: float, b2: float, sample_time: float,
                     min_b2: float) -> bool:
    """Whether estimates (a1, b1, b2) give a trustworthy linear design.

    The design is refused when any estimate is not finite, when ``b2 < min_b2``
    (no or wrong-signed thrust effectiveness: the gains would blow up or push
    the wrong way), or when the controllability margin is below
    ``min_b2 * T`` (the same threshold expressed on the T b2 term, so the
    pole-placement and LQG gains stay bounded by about the nominal gains
    divided by the threshold fraction).
    """
    isfinite = math.isfinite  # spelled out, not all_finite(*...): this runs every sample
    if not (isfinite(a1) and isfinite(b1) and isfinite(b2)):
        return False
    if not b2 >= min_b2:
        return False
    return controllability_margin(a1, b1, b2, sample_time) >= min_b2 * sample_time


def position_error(target: float, position: float, wrap: bool) -> float:
    """``target - position``, wrapped to (-180, 180] deg on the heading channel.

    Section 6.2.1: the vehicle turns the short way, so from 170 deg to
    -170 deg the error is +20 deg (clockwise).
    """
    error = target - position
    if wrap and math.isfinite(error):  # a non-finite error is left for the caller to refuse
        return wrap_period(error, 360.0)  # wrap_deg's, one call fewer
    return error


def validate_limit(name: str, value: float) -> float:
    """A thrust limit must be finite and positive; ValueError names it otherwise."""
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} = {value!r} must be finite and > 0")
    return float(value)


def validate_pole(name: str, value: float) -> float:
    """A discrete pole must be finite with |pole| < 1; ValueError names it otherwise."""
    if not (math.isfinite(value) and abs(value) < 1.0):
        raise ValueError(f"{name} = {value!r} must be finite with |{name}| < 1")
    return float(value)


def reference_feedforward(a1: float, a2: float, b2: float, c: float, desired_rate: float,
                          desired_rate_next: float) -> float:
    r"""Thrust [lbf] that moves the identified model's rate along the reference model's.

    Notes
    -----
    Eq. 2.2.2b on the desired trajectory, solved for the thrust:

    .. math::

        w_d(N+1) = a_1 w_d + a_2 w_d |w_d| + b_2 (u_{ff} + c)
        \quad\Rightarrow\quad
        u_{ff} = \frac{w_d(N+1) - a_1 w_d - a_2 w_d |w_d|}{b_2} - c

    With it a state-feedback law acts on the tracking error x_d - x only
    (:func:`tracking_feedback`): with correct estimates and no saturation
    the vehicle follows the reference model exactly and the error decays
    with the law's own poles, instead of the law's step response having to
    match the reference model's (it does only up to the plant zero that b1
    puts in it, and not at all once the step saturates the thrust).
    At rest at the target (w_d = 0) it is -c, the bias term of eq. 3.2.5.

    References
    ----------
    Clauberg (1991), eqs. 2.2.2, 3.2.5; the reference model of Fig. 5.1.
    """
    # the model's free response (f = 0): the one eq. 2.2.2 of common/reduced_model.py
    _, free_rate, _ = reduced_model_step(0.0, desired_rate, 0.0, b1=0.0, a1=a1, a2=a2, b2=b2,
                                         sample_time=0.0)
    return (desired_rate_next - free_rate) / b2 - c


def state_feedback(k1: float, k2: float, *, state: float, rate: float, c: float,
                   reference: float, wrap: bool, feedforward: bool = False, a1: float = 0.0,
                   a2: float = 0.0, b2: float = 1.0, desired: float = 0.0,
                   desired_rate: float = 0.0, desired_rate_next: float = 0.0) -> float:
    """The unsaturated thrust [lbf] of a state-feedback law with gains (K1, K2).

    Without feedforward, eq. 3.2.5's structure, a regulator about the
    reference: ``K1 (ref - d) - K2 w - c``. With it, model following:
    :func:`reference_feedforward` plus ``K1 (d_d - d) + K2 (w_d - w)`` on the
    tracking error of the reference model's trajectory. The position error is
    wrapped on the heading channel.
    """
    if feedforward:
        return (reference_feedforward(a1, a2, b2, c, desired_rate, desired_rate_next)
                + k1 * position_error(desired, state, wrap) + k2 * (desired_rate - rate))
    return k1 * position_error(reference, state, wrap) - k2 * rate - c
