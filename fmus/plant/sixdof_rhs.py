"""The six-dof right-hand side as source code: the template both cores are generated from.

The Python core compiles :func:`rhs_source` once per vehicle, with the
coefficients bound as the function's globals and every term whose coefficient
is exactly 0 left out (:func:`make_rhs`). The compiled core (:mod:`.sixdof_c`)
translates the same template with every term kept to C, its coefficients read
from an array (:func:`rhs_values`). Each left-out term is a +-0 added to a
finite sum, so both give the same floats. The equations are documented in
:mod:`.sixdof`.
"""

import math
import re

import numpy as np

from ..common.kinematics import kinematics_from_trig

__all__ = ["SPEED_SMOOTHING", "rhs_source", "rhs_values", "make_rhs", "FULL_FOLD"]

SPEED_SMOOTHING = 0.1  # [ft/s] |u| ~ u tanh(u / 0.1): exact to 1e-8 above 1 ft/s


# The right-hand side f(nu_r, eta, tau) of M nu_r_dot = f, eta_dot = J(eta) nu_r + v_c
# (Appendix 2; Fossen 2011, eqs. 7.190 and 2.40 in its notation), as source code.
# A term written [[name: term]] is left out of this vehicle's function when
# ``name`` is exactly 0.0 for it (Table A2.1: Y_g = Y_b = Z_b = 0, M_w|w| = 0,
# the vertical thruster at x = 0, no current, the (u, w, q) / (v, p, r) blocks
# of M^-1 decoupled). Every such term is a +-0.0 added to a finite sum, so the
# folded function gives the same floats as the full one.
_RHS_TEMPLATE = """\
def rhs(u, v, w, p, q, r, depth, phi, theta, psi, t_v, t_p, t_s, buoyancy, yaw_torque):
    sphi = sin(phi)
    cphi = cos(phi)
    sth = sin(theta)
    cth = cos(theta)
    spsi = sin(psi)
    cpsi = cos(psi)
    if depth < 0.0:  # partly out of the water: buoyancy falls with emersion
        x = 1.0 + depth * inv_hull  # [-] 1 at the surface, 0 fully out
        # C2 "smootherstep" 6x^5 - 15x^4 + 10x^3, so RK4 keeps its order at crossings
        buoyancy *= x * x * x * (10.0 + x * (6.0 * x - 15.0)) if x > 0.0 else 0.0
    # weight W at r_g, buoyancy B at r_b; (gx, gy, gz) = body components of "down"
    gx = -sth
    gy = cth * sphi
    gz = cth * cphi
    net = weight - buoyancy  # [lbf] W - B
    [[wx: wx = weight * xg - buoyancy * xb]]  # [ft lbf] X_g W - X_b B
    [[wy: wy = weight * yg - buoyancy * yb]]  # [ft lbf] Y_g W - Y_b B
    [[wz: wz = weight * zg[[zb: - buoyancy * zb]]]]  # [ft lbf] Z_g W - Z_b B
    # rigid-body Coriolis / centripetal terms of the Appendix 2 left-hand sides [ft/s^2]
    ax = -v * r + w * q[[xg: - xg * (q * q + r * r)]][[yg: + yg * p * q]][[zg: + zg * p * r]]
    ay = -w * p + u * r[[yg: - yg * (r * r + p * p)]][[zg: + zg * q * r]][[xg: + xg * q * p]]
    az = -u * q + v * p[[zg: - zg * (p * p + q * q)]][[xg: + xg * r * p]][[yg: + yg * r * q]]
    # |u| for the damping-type terms (they must damp astern too), smoothed as
    # u tanh(u / u_s) so the right-hand side stays smooth through u = 0
    speed = u * tanh(u * inv_smooth)  # [ft/s]
    # axial force X [lbf] (Appendix 2, with the table's X_u|u| for the printed X_uq)
    f_x = (x_uu * u * abs(u) + net * gx + t_p + t_s - m * ax)
    # lateral force Y [lbf]
    f_y = (y_vv * v * abs(v) + y_ur * u * r + y_uv * speed * v + net * gy - m * ay)
    # vertical force Z [lbf]
    f_z = (z_ww * w * abs(w) + z_uw * speed * w + z_uq * u * q + net * gz + t_v - m * az)
    # rolling moment K [ft lbf]
    f_k = (k_pp * p * abs(p)[[wy: + wy * gz]][[wz: - wz * gy]]
           - izz_iyy * q * r[[yg: - m_yg * az]][[zg: + m_zg * ay]])
    # pitching moment M [ft lbf]
    f_m = (m_uw * u * w + m_uq * speed * q + m_qq * q * abs(q)[[m_ww: + m_ww * w * abs(w)]]
           [[wz: + wz * gx]][[wx: - wx * gz]][[x_v: - x_v * t_v]][[z_h: + z_h * (t_p + t_s)]]
           - ixx_izz * r * p[[zg: - m_zg * ax]][[xg: + m_xg * az]])
    # yawing moment N [ft lbf]
    f_n = (n_ur * speed * r + n_uv * u * v + n_rr * r * abs(r)[[wx: + wx * gy]][[wy: - wy * gx]]
           + lever * (t_p - t_s) + yaw_torque
           - iyy_ixx * p * q[[xg: - m_xg * ay]][[yg: + m_yg * ax]])
    # Appendix 1 kinematics in their correct form (Fossen 2011, eqs. 2.18, 2.28-2.29)
    n_dot, e_dot, d_dot, phi_dot, theta_dot, psi_dot = kinematics_from_trig(
        u, v, w, p, q, r, sphi, cphi, sth, cth, spsi, cpsi)
    # nu_r_dot = M^-1 (X, Y, Z, K, M, N)
    return (MASS_INVERSE_ROWS,
            n_dot[[current_north: + current_north]], e_dot[[current_east: + current_east]],
            d_dot, phi_dot, theta_dot, psi_dot)
"""
_FOLD = re.compile(r"\[\[(\w+): ((?:[^\[\]]|\[\[\w+: [^\[\]]*\]\])*)\]\]")
_FORCES = ("f_x", "f_y", "f_z", "f_k", "f_m", "f_n")
_RHS_CODE = {}  # the set of left-out terms -> compiled code, shared by vehicles


def rhs_source(values: dict) -> str:
    """The right-hand side's source with every [[name: term]] of a zero ``name`` left out."""
    rows = []
    for i in range(6):
        terms = [f"i{i}{j} * {force}" for j, force in enumerate(_FORCES)
                 if values[f"i{i}{j}"] != 0.0]
        rows.append(" + ".join(terms))
    source = _RHS_TEMPLATE.replace("MASS_INVERSE_ROWS", ",\n            ".join(rows))

    def fold(match):
        return fold_all(match.group(2)) if values[match.group(1)] != 0.0 else ""

    def fold_all(text):
        return _FOLD.sub(fold, text)

    lines = []
    for line in source.split("\n"):
        folded = fold_all(line)
        # a statement left out entirely would leave its comment behind: drop the line
        if not (line.lstrip().startswith("[[") and folded.lstrip()[:1] in ("", "#")):
            lines.append(folded)
    return "\n".join(lines)


def rhs_values(c, current: tuple) -> dict:
    """The names the right-hand side template reads, with their values for one vehicle.

    Parameters
    ----------
    c : SixDofCoefficients
    current : tuple
        [ft/s] (north, east) of the current.

    Returns
    -------
    dict
        Coefficients (mass, the inverse mass matrix ``iij``, the hydrodynamic
        terms, ...) and the fold flags ``wx``, ``wy``, ``wz`` (non-zero when a
        restoring-moment arm is).
    """
    inverse = np.linalg.inv(c.mass_matrix())  # [1/slug, 1/(slug ft), 1/(slug ft^2)]
    values = {
        "m": c.mass, "weight": c.weight,  # [slug], [lbf]
        "xg": c.x_g, "yg": c.y_g, "zg": c.z_g, "xb": c.x_b, "yb": c.y_b, "zb": c.z_b,  # [ft]
        "izz_iyy": c.I_zz - c.I_yy, "ixx_izz": c.I_xx - c.I_zz,  # [slug ft^2]
        "iyy_ixx": c.I_yy - c.I_xx,
        "m_xg": c.mass * c.x_g, "m_yg": c.mass * c.y_g, "m_zg": c.mass * c.z_g,  # [slug ft]
        "x_uu": c.X_uu, "y_vv": c.Y_vv, "y_ur": c.Y_ur, "y_uv": c.Y_uv,
        "z_ww": c.Z_ww, "z_uw": c.Z_uw, "z_uq": c.Z_uq, "k_pp": c.K_pp,
        "m_uw": c.M_uw, "m_uq": c.M_uq, "m_qq": c.M_qq, "m_ww": c.M_ww,
        "n_ur": c.N_ur, "n_uv": c.N_uv, "n_rr": c.N_rr,
        "lever": c.Y_T, "z_h": c.horizontal_thruster_z, "x_v": c.vertical_thruster_x,  # [ft]
        "inv_hull": 1.0 / c.hull_height,  # [1/ft]
        "inv_smooth": 1.0 / SPEED_SMOOTHING,  # [s/ft]
        "current_north": current[0], "current_east": current[1],  # [ft/s]
    }
    values.update({f"i{i}{j}": inverse[i, j].item() for i in range(6) for j in range(6)})
    # the restoring-moment arms: zero exactly when both of their lengths are
    values.update(wx=float(c.x_g != 0.0 or c.x_b != 0.0), wy=float(c.y_g != 0.0 or c.y_b != 0.0),
                  wz=float(c.z_g != 0.0 or c.z_b != 0.0))
    return values


class _EveryTermKept(dict):
    """Fold values under which :func:`rhs_source` keeps every term: the compiled core's."""

    def __missing__(self, name):
        return 1.0


FULL_FOLD = _EveryTermKept()


def make_rhs(c, current: tuple):
    """Build f(u, v, w, p, q, r, D, phi, theta, psi, T_v, T_p, T_s, B, N_ext) for one vehicle.

    Returns the 12 derivatives (nu_r_dot [ft/s^2, rad/s^2], N_dot, E_dot,
    D_dot [ft/s], Euler rates [rad/s]) as a tuple. The coefficients are bound
    once, as globals of the compiled function (the cheapest look-up in CPython
    after locals), and Table A2.1's zero terms are left out of its code.
    """
    values = rhs_values(c, current)
    key = tuple(name for name, value in values.items() if value == 0.0)
    code = _RHS_CODE.get(key)
    if code is None:
        code = _RHS_CODE[key] = compile(rhs_source(values), "<sixdof rhs>", "exec")
    namespace = dict(values, sin=math.sin, cos=math.cos, tanh=math.tanh,
                     kinematics_from_trig=kinematics_from_trig)
    exec(code, namespace)  # noqa: S102 - our own template, no outside input
    return namespace["rhs"]
