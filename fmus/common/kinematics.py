"""Euler-angle kinematics of Appendix 1 (Fossen's zyx convention), rotation helpers.

Frames: the inertial frame is North-East-Down (X north, Y east, Z down = depth);
the body frame has x forward, y starboard, z down (SNAME). The body attitude is
the zyx Euler sequence (yaw psi, pitch theta, roll phi), so a body vector v_b
maps to NED by ``R = Rz(psi) Ry(theta) Rx(phi)``.

Notes
-----
Appendix 1 of the thesis reprints these relations with transcription errors:
its pitch rate reads ``theta_dot = phi_dot cos(phi) + r sin(phi)``; the correct
relation is ``theta_dot = q cos(phi) - r sin(phi)``. Its Y_dot has
``cos(phi) cos(psi) + cos(phi) sin(theta) sin(psi)`` where the second term must be
``sin(phi) sin(theta) sin(psi)``, and its w-term of Y_dot is garbled likewise.
Its ``phi_dot = p + psi_dot sin(theta)`` and Z_dot are correct. The functions
here implement the standard relations (Fossen 2011, eqs. 2.18 and 2.28-2.29);
the tests check them against an orthonormality / finite-difference reference.

References
----------
Clauberg (1991), Appendix 1. T. I. Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, Wiley 2011, Section 2.2.1.
"""

import math

__all__ = ["rotation_matrix", "body_to_ned", "down_rate", "ned_to_body", "euler_rates",
           "attitude_kinematics", "kinematics_from_trig"]


def rotation_matrix(phi: float, theta: float, psi: float) -> tuple:
    """Body-to-NED rotation matrix R(phi, theta, psi) as a 3x3 tuple of tuples [-]."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return (
        (cpsi * cth, cpsi * sth * sphi - spsi * cphi, cpsi * sth * cphi + spsi * sphi),
        (spsi * cth, spsi * sth * sphi + cpsi * cphi, spsi * sth * cphi - cpsi * sphi),
        (-sth, cth * sphi, cth * cphi),
    )


def body_to_ned(u: float, v: float, w: float, phi: float, theta: float,
                psi: float) -> tuple:
    """NED velocity (X_dot, Y_dot, Z_dot) of body velocity (u, v, w) [same unit]."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    north = (cpsi * cth * u + (cpsi * sth * sphi - spsi * cphi) * v
             + (cpsi * sth * cphi + spsi * sphi) * w)
    east = (spsi * cth * u + (spsi * sth * sphi + cpsi * cphi) * v
            + (spsi * sth * cphi - cpsi * sphi) * w)
    down = -sth * u + cth * sphi * v + cth * cphi * w
    return north, east, down


def down_rate(u: float, v: float, w: float, phi: float, theta: float) -> float:
    """Z_dot, the depth rate, of body velocity (u, v, w): :func:`body_to_ned`'s third row."""
    cth = math.cos(theta)
    return -math.sin(theta) * u + cth * math.sin(phi) * v + cth * math.cos(phi) * w


def ned_to_body(north: float, east: float, down: float, phi: float, theta: float,
                psi: float) -> tuple:
    """Body components (x, y, z) of an NED vector: R^T times the vector."""
    rot = rotation_matrix(phi, theta, psi)
    return tuple(rot[0][i] * north + rot[1][i] * east + rot[2][i] * down
                 for i in range(3))


def euler_rates(p: float, q: float, r: float, phi: float, theta: float) -> tuple:
    """Euler-angle rates (phi_dot, theta_dot, psi_dot) [rad/s] of body rates (p, q, r).

    Singular at theta = +-90 deg, which the passively stable Sea Squirt never
    approaches (its pitch stays within a few degrees).
    """
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth = math.cos(theta)
    yaw_term = (q * sphi + r * cphi) / cth
    return p + yaw_term * math.sin(theta), q * cphi - r * sphi, yaw_term


def attitude_kinematics(u: float, v: float, w: float, p: float, q: float, r: float,
                        phi: float, theta: float, psi: float) -> tuple:
    """All six kinematic rates (X_dot, Y_dot, Z_dot, phi_dot, theta_dot, psi_dot)."""
    return body_to_ned(u, v, w, phi, theta, psi) + euler_rates(p, q, r, phi, theta)


def kinematics_from_trig(u: float, v: float, w: float, p: float, q: float, r: float,
                         sphi: float, cphi: float, sth: float, cth: float,
                         spsi: float, cpsi: float) -> tuple:
    """:func:`attitude_kinematics` from precomputed sines and cosines (the hot path).

    The equations-of-motion right-hand side already needs sin/cos of the Euler
    angles for the restoring forces; passing them in saves six trig calls per
    evaluation.
    """
    yaw_term = (q * sphi + r * cphi) / cth
    return (cpsi * cth * u + (cpsi * sth * sphi - spsi * cphi) * v
            + (cpsi * sth * cphi + spsi * sphi) * w,
            spsi * cth * u + (spsi * sth * sphi + cpsi * cphi) * v
            + (spsi * sth * cphi - cpsi * sphi) * w,
            -sth * u + cth * sphi * v + cth * cphi * w,
            p + yaw_term * sth,
            q * cphi - r * sphi,
            yaw_term)
