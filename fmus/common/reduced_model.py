"""The reduced-order discrete-time depth and heading model, eqs. 2.2.2 and 6.2.1.

.. math::

    d(N+1) = d(N) + T w(N) + b_1 (u(N) + c)

    w(N+1) = a_1 w(N) + a_2 w(N) |w(N)| + b_2 (u(N) + c)

For depth, ``d`` is depth [ft], ``w`` depth rate [ft/s] and ``u`` the vertical
thrust T_v [lbf]; for heading, ``d`` is yaw [deg], ``w`` yaw rate [deg/s] and
``u`` the differential thrust T_p - T_s [lbf] (the thesis's hb1 ... hc).
"""

from dataclasses import dataclass, astuple
import math

__all__ = [
    "ReducedParameters",
    "DEPTH_IDENTIFIED",
    "HEADING_NOMINAL",
    "reduced_step",
    "reduced_model_step",
    "PARAMETER_NAMES",
]

PARAMETER_NAMES = ("b1", "a1", "a2", "b2", "c")


@dataclass(frozen=True)
class ReducedParameters:
    """Parameters of eq. 2.2.2 in the order of z (eq. 4.1.3): b1, a1, a2, b2, c."""

    b1: float  # [ft/lbf] or [deg/lbf]: position response to thrust within one step
    a1: float  # [-]: rate pole, in (0, 1) for a stable vehicle
    a2: float  # [s/ft] or [s/deg]: quadratic drag on the rate
    b2: float  # [ft/s/lbf] or [deg/s/lbf]: rate response to thrust
    c: float  # [lbf]: thrust bias (W - B for depth, thruster mismatch for heading)

    def as_tuple(self) -> tuple:
        return astuple(self)

    def validate(self, where: str = "parameters") -> None:
        """Raise ValueError naming the first non-finite parameter."""
        for name, value in zip(PARAMETER_NAMES, astuple(self)):
            if not math.isfinite(value):
                raise ValueError(f"{where}: {name} = {value!r} is not finite")


# Identified from in-water data with the EKF (Sections 3.2 and 4.1).
DEPTH_IDENTIFIED = ReducedParameters(b1=0.002, a1=0.9, a2=-0.2, b2=0.02, c=-0.5)

# The thesis gives no heading values. These follow from Table A2.1 at u = 2 ft/s:
# yaw inertia I_zz - N_r' = 2.68 slug ft^2, lever Y_T = 0.56 ft, so one lbf of
# T_p - T_s gives 0.209 rad/s^2 = 12.0 deg/s^2; over T = 0.2 s: hb2 = 2.4 deg/s/lbf,
# hb1 = 12.0 * T^2 / 2 = 0.24 deg/lbf; linear damping N_ur u = -0.64 ft lbf s gives
# ha1 = exp(-0.64 / 2.68 * 0.2) = 0.95; N_r|r| = -5.6 gives
# ha2 = -5.6 / 2.68 * (pi / 180) * 0.2 = -0.0073 s/deg. This is the directionally
# stable vehicle the thesis flew (a1 in (0, 1)); Table A2.1's N_uv = -1.57 as
# printed makes the six-dof yaw unstable at speed (fitted ha1 = 1.15 at 1.5 ft/s,
# see fmus/plant/readme.md), which is why the autonomous scenario calibrates it.
HEADING_NOMINAL = ReducedParameters(b1=0.24, a1=0.95, a2=-0.0073, b2=2.4, c=0.0)


def reduced_step(position: float, rate: float, control: float,
                 parameters: ReducedParameters, sample_time: float) -> tuple:
    """One step of eq. 2.2.2 (or 6.2.1): returns (position, rate) at N+1.

    Parameters
    ----------
    position, rate : float
        d(N) [ft] and w(N) [ft/s] (heading: [deg], [deg/s]).
    control : float
        u(N) [lbf], held over the step.
    parameters : ReducedParameters
        b1, a1, a2, b2, c.
    sample_time : float
        T [s].

    Returns
    -------
    (position, rate) : tuple of float
        d(N+1), w(N+1).

    Notes
    -----
    With :math:`f = u(N) + c`,

    .. math::

        d(N+1) = d(N) + T w(N) + b_1 f, \\qquad
        w(N+1) = a_1 w(N) + a_2 w(N) |w(N)| + b_2 f

    A constant thrust u drives the rate to the positive root of
    :math:`a_2 w^2 - (1 - a_1) w + b_2 (u + c) = 0` (for :math:`a_2 < 0`, w > 0).

    References
    ----------
    Clauberg (1991), eqs. 2.2.2 (depth) and 6.2.1 (heading).

    Examples
    --------
    The identified depth model (c = -.5 lbf: 0.5 lbf of buoyancy): a thrust of
    0.5 lbf down holds the vehicle still, 5 lbf starts it down.

    >>> from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
    >>> reduced_step(5.0, 0.0, 0.5, DEPTH_IDENTIFIED, 0.2)
    (5.0, 0.0)
    >>> d, w = reduced_step(5.0, 0.0, 5.0, DEPTH_IDENTIFIED, 0.2)
    >>> round(d, 6), round(w, 6)
    (5.009, 0.09)

    Held for 40 s, 5 lbf reaches the terminal rate of the quadratic drag,
    w = (-.1 + sqrt(.01 + .072)) / .4 = 0.466 ft/s:

    >>> for _ in range(200):
    ...     d, w = reduced_step(d, w, 5.0, DEPTH_IDENTIFIED, 0.2)
    >>> round(w, 3)
    0.466
    """
    next_position, next_rate, _ = reduced_model_step(
        position, rate, control + parameters.c, b1=parameters.b1, a1=parameters.a1,
        a2=parameters.a2, b2=parameters.b2, sample_time=sample_time)
    return next_position, next_rate


def reduced_model_step(position: float, rate: float, forcing: float, *, b1: float, a1: float,
                       a2: float, b2: float, sample_time: float) -> tuple:
    r"""Eq. 2.2.2 given the forcing f = F(u) + c: returns (d(N+1), w(N+1), drag_valid).

    The one implementation of the model, shared by the reduced plant
    (:func:`reduced_step`), the EKF's prediction and the supervisor's parallel
    model, so the three cannot disagree.

    Notes
    -----
    .. math::

        d(N+1) = d(N) + T w(N) + b_1 f, \qquad
        w(N+1) = a_1 w(N) + a_2 w(N) |w(N)| + b_2 f

    for :math:`-a_2 |w| \le a_1`. Eq. 2.2.2 is the small-|w| expansion of the
    drag (Appendix 3): beyond :math:`|w| = a_1 / |a_2|` the drag term would
    reverse the rate within one step and the map diverges (seen after a 10 deg
    compass noise burst on the heading estimate), so there drag stops the
    motion within the step, no more: :math:`w(N+1) = b_2 f`, and
    ``drag_valid`` is False (the EKF's Jacobian then has no w terms).

    Examples
    --------
    >>> reduced_model_step(0.0, 5.0, 0.0, b1=0.0, a1=0.9, a2=-0.2, b2=0.02, sample_time=0.2)
    (1.0, 0.0, False)
    >>> reduced_model_step(0.0, 1.0, 0.0, b1=0.0, a1=0.9, a2=-0.2, b2=0.02, sample_time=0.2)
    (0.2, 0.7, True)
    """
    abs_rate = abs(rate)
    next_position = position + sample_time * rate + b1 * forcing
    if -a2 * abs_rate <= a1:
        return next_position, a1 * rate + a2 * rate * abs_rate + b2 * forcing, True
    return next_position, b2 * forcing, False
