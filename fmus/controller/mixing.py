"""Port and starboard thrusts from the differential thrust, eq. 6.2.3, heading first.

.. math::

    T_p = \\Delta T / 2 + speed, \\qquad T_s = -\\Delta T / 2 + speed

Each thruster is limited to +-L_t (5 lbf, Section 6.2.1). When a thruster
would saturate, the thesis gives heading priority: "the speed offset of the
thrust command will be reduced as much as necessary to obtain the desired
Delta T". So Delta T is first limited to what two thrusters can produce
(|Delta T| <= 2 L_t; the control limit of 5 lbf normally binds first), then
the speed offset is shrunk toward zero until |Delta T| / 2 + |speed| <= L_t.

Speed priority (``priority="speed"``, an option) keeps the offset and limits
Delta T instead, leaving each thruster at least ``turn_reserve`` R of
differential:

.. math::

    s = \\operatorname{sat}(speed, L_t - R), \\qquad
    \\Delta T_a = 2 \\operatorname{sat}(\\Delta T / 2, L_t - |s|)

At 3 ft/s (3.78 lbf per thruster, eq. 6.2.3) heading priority takes a full
turn's Delta T = 5 lbf out of the forward thrust (3.78 -> 2.5 lbf each). The
nose-down moment of the thrust line (0.091 ft above the c.d.) drops with it and
the vehicle slows by a quarter: its pitch swings by 4-5 deg and its depth by
0.2-0.3 ft (docs/beyond.md, turns at speed). Speed priority turns slower and keeps the
forward thrust. Whenever |Delta T| / 2 + |speed| <= L_t and |speed| <= L_t - R
both rules give the same split.
"""

import math

from .law_common import saturate

__all__ = ["mix_heading", "PRIORITIES"]

PRIORITIES = ("heading", "speed")  # the thesis's rule first


def mix_heading(differential, speed, thruster_limit=5.0, *, priority="heading",
                turn_reserve=1.0):
    """Split Delta T and a forward offset into (Delta T applied, T_p, T_s) [lbf].

    Parameters
    ----------
    differential : float
        Delta T = T_p - T_s from the heading law [lbf], already within the
        control limit.
    speed : float
        Desired forward thrust offset per thruster [lbf] (eq. 6.2.3); a
        non-finite value counts as 0 (the FMU rejects it before it gets here).
    thruster_limit : float
        Per-thruster limit L_t [lbf], > 0.
    priority : {"heading", "speed"}
        Which yields when both do not fit: the speed offset (the thesis's rule)
        or Delta T.
    turn_reserve : float
        [lbf] speed priority: the half Delta T always left beside the offset,
        0 < R <= L_t.

    Returns
    -------
    (applied, port, starboard) : tuple of float
        ``applied = port - starboard``; |port|, |starboard| <= L_t always. With
        heading priority ``applied`` equals ``differential`` (to rounding)
        whenever |differential| <= 2 L_t; with speed priority the offset is
        kept whenever |speed| <= L_t - R.

    References
    ----------
    Clauberg (1991), eq. 6.2.3 and the heading-priority rule of Section 6.2.1.
    """
    if not math.isfinite(speed):
        speed = 0.0
    if priority == "speed":
        offset = saturate(speed, thruster_limit - turn_reserve)
        half = saturate(0.5 * differential, thruster_limit - abs(offset))
    else:
        half = 0.5 * saturate(differential, 2.0 * thruster_limit)
        room = thruster_limit - abs(half)  # the speed offset that still fits, >= 0
        offset = saturate(speed, room)
    # The final clips only remove rounding (|half| + room == limit up to 1 ulp),
    # so the per-thruster limit holds exactly; report what the thrusters get.
    # (saturate written out: this runs every sample)
    port = half + offset
    port = thruster_limit if port > thruster_limit else (
        -thruster_limit if port < -thruster_limit else port)
    starboard = -half + offset
    starboard = thruster_limit if starboard > thruster_limit else (
        -thruster_limit if starboard < -thruster_limit else starboard)
    return port - starboard, port, starboard
