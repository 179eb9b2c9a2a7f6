"""Port and starboard thrusts from the differential thrust, eq. 6.2.3, heading first.

.. math::

    T_p = \\Delta T / 2 + speed, \\qquad T_s = -\\Delta T / 2 + speed

Each thruster is limited to +-L_t (5 lbf, Section 6.2.1). When a thruster
would saturate, the thesis gives heading priority: "the speed offset of the
thrust command will be reduced as much as necessary to obtain the desired
Delta T". So Delta T is first limited to what two thrusters can produce
(|Delta T| <= 2 L_t; the control limit of 5 lbf normally binds first), then
the speed offset is shrunk toward zero until |Delta T| / 2 + |speed| <= L_t.
"""

import math

from .law_common import saturate

__all__ = ["mix_heading"]


def mix_heading(differential, speed, thruster_limit=5.0):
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

    Returns
    -------
    (applied, port, starboard) : tuple of float
        ``applied = port - starboard`` equals ``differential`` (to rounding)
        whenever |differential| <= 2 L_t; |port|, |starboard| <= L_t always.

    References
    ----------
    Clauberg (1991), eq. 6.2.3 and the heading-priority rule of Section 6.2.1.
    """
    if not math.isfinite(speed):
        speed = 0.0
    applied = saturate(differential, 2.0 * thruster_limit)
    half = 0.5 * applied
    room = thruster_limit - abs(half)  # the speed offset that still fits, >= 0
    offset = saturate(speed, room)
    # The final clips only remove rounding (|half| + room == limit up to 1 ulp),
    # so the per-thruster limit holds exactly; report what the thrusters get.
    port = saturate(half + offset, thruster_limit)
    starboard = saturate(-half + offset, thruster_limit)
    return port - starboard, port, starboard
