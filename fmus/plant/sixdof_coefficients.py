"""Table A2.1 and the geometry of the six-dof model: coefficients, the two sets, overrides.

The equations these coefficients enter are documented in :mod:`.sixdof`; the
readme's table gives every field's role, and its "Findings" why the default
set is ``CALIBRATED`` rather than ``TABLE_A2_1`` as printed.
"""

from dataclasses import dataclass, fields, replace
import math

import numpy as np

__all__ = ["SixDofCoefficients", "TABLE_A2_1", "CALIBRATED", "COEFFICIENT_SETS",
           "DEFAULT_COEFFICIENT_SET", "GRAVITY", "OVERRIDE_LIMIT", "parse_overrides",
           "apply_overrides"]

GRAVITY = 32.174  # [ft/s^2] standard gravity


@dataclass(frozen=True)
class SixDofCoefficients:
    """Table A2.1 and the geometry; dimensional English units."""

    mass: float = 80.0 / GRAVITY  # [slug] W/g = 2.486 (Table A2.1 prints 1.97: readme)
    weight: float = 80.0  # [lbf] W
    net_buoyancy: float = 0.5  # [lbf] B - W (> 0: the vehicle surfaces without thrust)
    I_xx: float = 0.3  # [slug ft^2] roll inertia about the origin
    I_yy: float = 2.3  # [slug ft^2] pitch inertia
    I_zz: float = 2.3  # [slug ft^2] yaw inertia
    x_g: float = 0.12  # [ft] c.g. forward of the origin (X_g)
    y_g: float = 0.0  # [ft] c.g. to starboard (Y_g)
    z_g: float = 0.091  # [ft] c.g. BELOW the origin (Z_g): pendulum stability
    x_b: float = 0.12  # [ft] c.b. forward of the origin (X_b)
    y_b: float = 0.0  # [ft] (Y_b)
    z_b: float = 0.0  # [ft] c.b. below the origin (Z_b)
    X_udot: float = -0.35  # [slug] surge added mass X_u'
    X_uu: float = -0.84  # [lbf s^2/ft^2] axial drag X_u|u|
    Y_vdot: float = -1.48  # [slug] sway added mass Y_v'
    Y_pdot: float = 0.0079  # [slug ft] sway-roll added mass Y_p'
    Y_rdot: float = 0.0  # [slug ft] sway-yaw added mass Y_r'
    Y_vv: float = -3.00  # [lbf s^2/ft^2] cross-flow drag Y_v|v|
    Y_ur: float = 0.042  # [slug] sway force from u r
    Y_uv: float = -0.3  # [slug/ft] sway lift Y_uv
    Z_wdot: float = -1.32  # [slug] heave added mass Z_w'
    Z_qdot: float = -0.02  # [slug ft] heave-pitch added mass Z_q'
    Z_ww: float = -3.49  # [lbf s^2/ft^2] heave drag Z_w|w|
    Z_uw: float = -0.28  # [slug/ft] heave lift Z_uw
    Z_uq: float = -0.042  # [slug] heave force from u q
    K_pdot: float = -0.025  # [slug ft^2] roll added inertia K_p'
    K_vdot: float = 0.0079  # [slug ft] roll-sway added mass K_v'
    K_pp: float = -0.8  # [slug ft^2] quadratic roll damping K_p|p|
    M_qdot: float = -0.41  # [slug ft^2] pitch added inertia M_q'
    M_wdot: float = -0.02  # [slug ft] pitch-heave added mass M_w'
    M_uw: float = 1.57  # [slug] Munk moment M_uw (destabilizing, > 0)
    M_uq: float = -0.32  # [slug ft] pitch damping M_uq
    M_qq: float = -6.5  # [slug ft^2] quadratic pitch damping M_q|q|
    M_ww: float = 0.0  # [slug] M_w|w|
    N_rdot: float = -0.38  # [slug ft^2] yaw added inertia N_r'
    N_vdot: float = 0.0  # [slug ft] yaw-sway added mass N_v'
    N_ur: float = -0.32  # [slug ft] yaw damping N_ur
    N_uv: float = -1.57  # [slug] Munk moment N_uv (destabilizing, < 0)
    N_rr: float = -5.6  # [slug ft^2] quadratic yaw damping N_r|r|
    Y_T: float = 0.56  # [ft] horizontal thrusters' distance from the centre line
    horizontal_thruster_z: float = -0.091  # [ft] their z (negative = above the c.d.)
    vertical_thruster_x: float = 0.0  # [ft] vertical thruster's x (through the c.d.)
    hull_height: float = 0.5  # [ft] emersion over which buoyancy is lost at the surface

    def validate(self) -> None:
        """Raise ValueError naming the first bad coefficient and its value."""
        for field in fields(self):
            value = getattr(self, field.name)
            if not math.isfinite(value):
                raise ValueError(f"coefficient {field.name} = {value!r} is not finite")
        for name in ("mass", "weight", "I_xx", "I_yy", "I_zz", "hull_height"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"coefficient {name} = {getattr(self, name)!r} must be > 0")
        if self.weight + self.net_buoyancy <= 0.0:
            raise ValueError(f"net_buoyancy = {self.net_buoyancy!r} leaves no buoyancy")
        matrix = self.mass_matrix()
        eigenvalues = np.linalg.eigvalsh(0.5 * (matrix + matrix.T))
        if eigenvalues.min() <= 0.0:
            raise ValueError(f"mass matrix (rigid body plus added mass) is not positive "
                             f"definite: eigenvalues {eigenvalues.tolist()}")

    @property
    def buoyancy(self) -> float:
        """[lbf] B = W + (B - W)."""
        return self.weight + self.net_buoyancy

    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A [slug, slug ft, slug ft^2], rows (X, Y, Z, K, M, N)."""
        m, xg, yg, zg = self.mass, self.x_g, self.y_g, self.z_g
        rigid = np.array([
            [m, 0.0, 0.0, 0.0, m * zg, -m * yg],
            [0.0, m, 0.0, -m * zg, 0.0, m * xg],
            [0.0, 0.0, m, m * yg, -m * xg, 0.0],
            [0.0, -m * zg, m * yg, self.I_xx, 0.0, 0.0],
            [m * zg, 0.0, -m * xg, 0.0, self.I_yy, 0.0],
            [-m * yg, m * xg, 0.0, 0.0, 0.0, self.I_zz],
        ])
        added = -np.array([
            [self.X_udot, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, self.Y_vdot, 0.0, self.Y_pdot, 0.0, self.Y_rdot],
            [0.0, 0.0, self.Z_wdot, 0.0, self.Z_qdot, 0.0],
            [0.0, self.K_vdot, 0.0, self.K_pdot, 0.0, 0.0],
            [0.0, 0.0, self.M_wdot, 0.0, self.M_qdot, 0.0],
            [0.0, self.N_vdot, 0.0, 0.0, 0.0, self.N_rdot],
        ])
        return rigid + added


TABLE_A2_1 = SixDofCoefficients()  # Table A2.1 as printed (with mass = W/g, readme)
# The vehicle the thesis flew (readme, "Findings"): Table A2.1 with the Munk moments
# calibrated so that the depth response keeps its sign up to the 5 ft/s top speed
# (u* = sqrt(Z_g W / M_uw) = 5.0 ft/s) and straight flight is directionally stable
# (C = Y_uv (N_ur - m X_g) - N_uv (Y_ur - m) > 0 needs N_uv > -0.076).
CALIBRATED = replace(TABLE_A2_1, M_uw=0.29,  # [slug] Munk moment M_uw (table: 1.57)
                     N_uv=-0.05)  # [slug] Munk moment N_uv (table: -1.57)
COEFFICIENT_SETS = {"calibrated": CALIBRATED, "table_a2_1": TABLE_A2_1}
DEFAULT_COEFFICIENT_SET = "calibrated"  # the plant FMU's default (coefficient_set)
# Largest magnitude an override may take: every Table A2.1 entry is below 100 in
# its English unit; 1e4 leaves any study room and keeps products finite.
OVERRIDE_LIMIT = 1e4


def parse_overrides(text: str, parameter: str = "coefficient_overrides") -> dict:
    """Parse ``"Z_ww=-3.0; mass=1.97"`` into {field: value}; ValueError names bad entries."""
    known = {field.name for field in fields(SixDofCoefficients)}
    values = {}
    for entry in text.split(";"):
        entry = entry.strip()
        if not entry:
            continue
        name, separator, number = entry.partition("=")
        name = name.strip()
        if not separator or name not in known:
            raise ValueError(f"{parameter} = {text!r}: entry {entry!r} is not "
                             f"'<coefficient>=<value>' with a coefficient of Table A2.1 "
                             f"(known: {sorted(known)})")
        try:
            value = float(number)
        except ValueError:
            raise ValueError(f"{parameter} = {text!r}: {number.strip()!r} is not a number") from None
        if not (math.isfinite(value) and abs(value) <= OVERRIDE_LIMIT):
            raise ValueError(f"{parameter} = {text!r}: {name} = {value!r} is not a finite "
                             f"number of magnitude <= {OVERRIDE_LIMIT:g}")
        values[name] = value
    return values


def apply_overrides(coefficients: SixDofCoefficients, text: str,
                    parameter: str = "coefficient_overrides") -> SixDofCoefficients:
    """Coefficients with the ``"name=value; ..."`` overrides applied."""
    return replace(coefficients, **parse_overrides(text, parameter))
