"""Six-degree-of-freedom equations of motion of the Sea Squirt (Appendix 2, Table A2.1).

Notes
-----
The standard submarine equations (Gertler and Hagen 1967, in Fossen's matrix
form) with the coefficients of Table A2.1, dimensional English units
(ft, slug, lbf, s, rad). Body axes x forward, y starboard, z down, origin at the
centre of drag (c.d.), which is also the centre of buoyancy's height (Z_b = 0).
The state is the WATER-RELATIVE body velocity nu_r = (u, v, w, p, q, r) and the
NED position / Euler angles eta = (N, E, D, phi, theta, psi):

.. math::

    M \\dot\\nu_r = f_{RB}(\\nu_r) + f_{hyd}(\\nu_r) + g(\\eta) + \\tau,
    \\qquad \\dot\\eta = J(\\eta) \\nu_r + (v_c, 0)

with M = M_RB + M_A constant (rigid body about the origin with the c.g. at
r_g = (X_g, Y_g, Z_g), plus the added mass -X_udot, -Y_vdot, ..., including the
Y_pdot = K_vdot and Z_qdot = M_wdot couplings); f_RB the rigid-body Coriolis
and centripetal terms of the Appendix 2 left-hand sides; f_hyd the table's
damping and lift terms; g the weight at the c.g. and buoyancy at the c.b.; tau
the thrusters. For a current constant in NED the rigid-body terms written in
nu_r are exact (Fossen 2011, Property 8.1), so the vehicle drifts with the water.

Hydrodynamic forces and moments (all coefficients of Table A2.1):

- X = X_u|u| u|u|
- Y = Y_v|v| v|v| + Y_ur u r + Y_uv |u| v
- Z = Z_w|w| w|w| + Z_uw |u| w + Z_uq u q
- K = K_p|p| p|p|
- M = M_uw u w + M_uq |u| q + M_q|q| q|q| + M_w|w| w|w|
- N = N_ur |u| r + N_uv u v + N_r|r| r|r|

The table's coefficients are for motion ahead (u > 0), where |u| = u. Astern,
the damping-type terms (Y_uv, Z_uw, M_uq, N_ur) use |u| so that they still damp
(computed as u tanh(u / 0.1 ft/s): a kink at u = 0 would cost RK4 its order when
a hovering vehicle's u changes sign); the Munk moments M_uw u w and N_uv u v (potential flow, odd in u) and the
coupling terms Y_ur u r, Z_uq u q keep u.

Thrusters: the vertical one pushes along body z at x = ``vertical_thruster_x``
(default 0: through the c.d., Section 2.1.1); port and starboard push along
body x at y = -/+ Y_T and z = ``horizontal_thruster_z`` (default -0.091 ft,
0.091 ft ABOVE the c.d.), so forward thrust gives the nose-down moment
z_h (T_p + T_s) < 0 of Section 2.1.1 and T_p - T_s the yaw moment Y_T (T_p - T_s).

Choices where the thesis text is garbled (readme.md lists them all):
mass = W/g by default (Table A2.1's 1.97 slug is a parameter value away); the
axial equation's X_uq u q (no such coefficient in the table) is replaced by
the table's X_u|u| u|u| drag; K_p|p| and M_q|q| (in the table, missing from
the printed equations) are included; the printed (W - B) sin(theta) in X has the
wrong sign (the weight pulls a nose-up vehicle backwards: -(W - B) sin(theta));
the restoring moments are computed as r_g x W - r_b x B (the printed yaw
restoring signs are garbled); "(I_xx - I_zz) q p r" is (I_xx - I_zz) r p; the
printed T_v X_g and T_v Y_g thrust moments are replaced by the vertical
thruster's position; the -(T_p + T_s) Z_g pitch term is read as the horizontal
thrusters sitting Z_g = 0.091 ft above the c.d.

A simple surface: above D = 0 the submerged fraction, hence the buoyancy,
falls smoothly (C2 smootherstep of 1 + D / hull_height) to zero over
``hull_height``, so a buoyant vehicle floats at the surface instead of flying
out of the water.

Two properties of Table A2.1 as printed matter for every study (readme.md,
"Findings"): the Munk moment M_uw u w against the pendulum Z_g W reverses the
depth response to vertical thrust above u* = sqrt(Z_g W / M_uw) = 2.15 ft/s, and
N_uv makes straight flight directionally unstable at any speed ahead. The thesis
flew 2-4 ft/s with a1 in (0, 1), so the default vehicle is ``CALIBRATED``
(M_uw = 0.29, N_uv = -0.05); ``TABLE_A2_1`` is the table as printed.

References
----------
Clauberg (1991), Section 2.1.1, Appendix 1, Appendix 2 and Table A2.1.
M. Gertler, G. R. Hagen, *Standard equations of motion for submarine
simulation*, NSRDC report 2510, 1967. T. I. Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, Wiley 2011, Chapters 3, 6 and 8.
"""

from dataclasses import dataclass, fields, replace
import math
import re

import numpy as np

from ..common.angles import wrap_deg
from ..common.kinematics import down_rate, kinematics_from_trig
from .disturbances import DisturbanceParameters, buoyancy_change_at
from .thrusters import ThrusterParameters, static_thrust

__all__ = ["SixDofCoefficients", "SixDofVehicle", "TABLE_A2_1", "CALIBRATED",
           "DEFAULT_COEFFICIENT_SET", "COEFFICIENT_SETS", "DEFAULT_INTERNAL_STEP", "GRAVITY", "apply_overrides", "parse_overrides", "make_rhs"]

GRAVITY = 32.174  # [ft/s^2] standard gravity
SPEED_SMOOTHING = 0.1  # [ft/s] |u| ~ u tanh(u / 0.1): exact to 1e-8 above 1 ft/s
# [s] RK4 step, T/8: the largest T/n whose worst depth and heading errors on the
# aggressive manoeuvres stay under 1/1000 of an A/D count with a factor 1.5 to
# spare (readme, "Integration"; benchmarks/bench_plant_step.py measures it)
DEFAULT_INTERNAL_STEP = 0.025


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


class SixDofVehicle:
    """The six-dof vehicle with its thrusters; plain Python, usable without FMI.

    Parameters
    ----------
    coefficients : SixDofCoefficients
        Default ``CALIBRATED``, the vehicle the thesis flew; ``TABLE_A2_1`` as printed.
    internal_step : float
        [s] fixed RK4 step, default T/8 = 0.025 s; a call of :meth:`advance` uses
        the largest step <= internal_step that divides its duration evenly.
    vertical, port, starboard : ThrusterParameters
    disturbances : DisturbanceParameters
    initial_depth, initial_heading, initial_speed, initial_pitch, initial_roll : float
        [ft], [deg], [ft/s] (water-relative surge), [deg], [deg].

    Notes
    -----
    The state is a plain float list (12 rigid-body states) and a tuple of 3
    thrusts; :meth:`advance` works on local floats and stores them once. The
    thrust lag ``tau dF/dt = F_static - F`` is integrated exactly (the command is
    held over the call), and each RK4 stage sees the lagged thrust and the
    sinusoidal disturbance at its own time. Buoyancy events take effect at the
    first internal step starting at or after their time.
    """

    def __init__(self, coefficients: SixDofCoefficients = CALIBRATED,
                 internal_step: float = DEFAULT_INTERNAL_STEP,
                 vertical: ThrusterParameters = ThrusterParameters(),
                 port: ThrusterParameters = ThrusterParameters(),
                 starboard: ThrusterParameters = ThrusterParameters(),
                 disturbances: DisturbanceParameters = DisturbanceParameters(),
                 initial_depth: float = 0.0, initial_heading: float = 0.0,
                 initial_speed: float = 0.0, initial_pitch: float = 0.0,
                 initial_roll: float = 0.0):
        coefficients.validate()
        disturbances.validate()
        if not (math.isfinite(internal_step) and internal_step > 0.0):
            raise ValueError(f"internal_step = {internal_step!r} must be > 0")
        self.coefficients = coefficients
        self.internal_step = internal_step
        self.thrusters = (vertical, port, starboard)
        self.disturbances = disturbances
        self.current = disturbances.current_ned()  # [ft/s] (north, east)
        # u, v, w [ft/s], p, q, r [rad/s], N, E, D [ft], phi, theta, psi [rad]
        self.state = [initial_speed, 0.0, 0.0, 0.0, 0.0, 0.0,
                      0.0, 0.0, initial_depth,
                      math.radians(initial_roll), math.radians(initial_pitch),
                      math.radians(initial_heading)]
        self.thrust_actual = (0.0, 0.0, 0.0)  # [lbf] vertical, port, starboard (lagged)
        self._build()

    # -- pickling (FMU state): the right-hand side is a closure, rebuilt on load --
    def __getstate__(self):
        state = dict(self.__dict__)
        del state["_rhs"]
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._build()

    def _build(self):
        self._rhs = make_rhs(self.coefficients, self.current)
        self._buoyancy = self.coefficients.buoyancy  # [lbf] B = W + (B - W)
        self._lagged = any(th.time_constant > 0.0 for th in self.thrusters)

    # -- integration -------------------------------------------------------------
    def advance(self, time: float, duration: float, thrust_vertical: float,
                thrust_port: float, thrust_starboard: float) -> None:
        """Integrate from ``time`` [s] over ``duration`` [s] with the commands [lbf] held.

        Classic RK4 (Fossen 2011, Appendix B.1) written out per state: each stage
        is the same ``x + h k`` per component as a list of stages would compute,
        in the same order, so the result is bit-identical to the list form
        (tests/unit/test_plant_sixdof_oracle.py) without building 4 lists and
        zips per step.
        """
        if duration <= 0.0:
            return
        count = max(1, math.ceil(duration / self.internal_step - 1e-9))
        dt = duration / count  # [s]
        half = 0.5 * dt  # [s]
        sixth = dt / 6.0  # [s]
        vertical, port, starboard = self.thrusters
        fv = static_thrust(thrust_vertical, vertical)  # [lbf] static (lag-free) thrusts
        fp = static_thrust(thrust_port, port)
        fs = static_thrust(thrust_starboard, starboard)
        lagged = self._lagged
        if lagged:
            # tau dF/dt = F_static - F, exact over a step: F(t + s) = F_s + (F(t) - F_s) e^(-s/tau)
            dhv, dhp, dhs = (math.exp(-half / th.time_constant) if th.time_constant > 0.0
                             else 0.0 for th in self.thrusters)
            dfv, dfp, dfs = dhv * dhv, dhp * dhp, dhs * dhs
            # a thruster without lag jumps to its new thrust at the start of the call
            previous = self.thrust_actual
            tv0 = previous[0] if vertical.time_constant > 0.0 else fv
            tp0 = previous[1] if port.time_constant > 0.0 else fp
            ts0 = previous[2] if starboard.time_constant > 0.0 else fs
        else:  # every thrust is the static one over the whole call
            tv0 = tv_h = tv1 = fv
            tp0 = tp_h = tp1 = fp
            ts0 = ts_h = ts1 = fs
        dist = self.disturbances
        amplitude = dist.thrust_amplitude  # [lbf]
        omega = 2.0 * math.pi / dist.thrust_period  # [rad/s]
        events = dist.buoyancy_events
        buoyancy = self._buoyancy  # [lbf] B without events
        yaw_torque = dist.yaw_torque  # [ft lbf]
        rhs = self._rhs
        sin = math.sin
        d0 = dh = d1 = 0.0  # [lbf] sinusoidal disturbance at the stage times
        u, v, w, p, q, r, n, e, d, phi, theta, psi = self.state
        for i in range(count):
            t0 = time + i * dt
            if events:
                buoyancy = self._buoyancy + buoyancy_change_at(events, t0 + 1e-9 * dt)
            if lagged:  # thrusts at the middle and end of the step (exact lag)
                tv_h, tp_h, ts_h = fv + (tv0 - fv) * dhv, fp + (tp0 - fp) * dhp, fs + (ts0 - fs) * dhs
                tv1, tp1, ts1 = fv + (tv0 - fv) * dfv, fp + (tp0 - fp) * dfp, fs + (ts0 - fs) * dfs
            if amplitude != 0.0:
                d0 = amplitude * sin(omega * t0)
                dh = amplitude * sin(omega * (t0 + half))
                d1 = amplitude * sin(omega * (t0 + dt))
            # k1 .. k4 of RK4; N and E enter no right-hand side, so their stage values are not formed
            au, av, aw, ap, aq, ar, an, ae, ad, aph, ath, aps = rhs(
                u, v, w, p, q, r, d, phi, theta, psi, tv0 + d0, tp0, ts0, buoyancy, yaw_torque)
            bu, bv, bw, bp, bq, br, bn, be, bd, bph, bth, bps = rhs(
                u + half * au, v + half * av, w + half * aw, p + half * ap, q + half * aq,
                r + half * ar, d + half * ad, phi + half * aph, theta + half * ath,
                psi + half * aps, tv_h + dh, tp_h, ts_h, buoyancy, yaw_torque)
            cu, cv, cw, cp, cq, cr, cn, ce, cd, cph, cth, cps = rhs(
                u + half * bu, v + half * bv, w + half * bw, p + half * bp, q + half * bq,
                r + half * br, d + half * bd, phi + half * bph, theta + half * bth,
                psi + half * bps, tv_h + dh, tp_h, ts_h, buoyancy, yaw_torque)
            gu, gv, gw, gp, gq, gr, gn, ge, gd, gph, gth, gps = rhs(
                u + dt * cu, v + dt * cv, w + dt * cw, p + dt * cp, q + dt * cq,
                r + dt * cr, d + dt * cd, phi + dt * cph, theta + dt * cth,
                psi + dt * cps, tv1 + d1, tp1, ts1, buoyancy, yaw_torque)
            u = u + sixth * (au + 2.0 * (bu + cu) + gu)
            v = v + sixth * (av + 2.0 * (bv + cv) + gv)
            w = w + sixth * (aw + 2.0 * (bw + cw) + gw)
            p = p + sixth * (ap + 2.0 * (bp + cp) + gp)
            q = q + sixth * (aq + 2.0 * (bq + cq) + gq)
            r = r + sixth * (ar + 2.0 * (br + cr) + gr)
            n = n + sixth * (an + 2.0 * (bn + cn) + gn)
            e = e + sixth * (ae + 2.0 * (be + ce) + ge)
            d = d + sixth * (ad + 2.0 * (bd + cd) + gd)
            phi = phi + sixth * (aph + 2.0 * (bph + cph) + gph)
            theta = theta + sixth * (ath + 2.0 * (bth + cth) + gth)
            psi = psi + sixth * (aps + 2.0 * (bps + cps) + gps)
            tv0, tp0, ts0 = tv1, tp1, ts1
        self.state = [u, v, w, p, q, r, n, e, d, phi, theta, psi]
        self.thrust_actual = (tv0, tp0, ts0)

    def derivatives(self, thrust_vertical: float = 0.0, thrust_port: float = 0.0,
                    thrust_starboard: float = 0.0, yaw_torque: float = 0.0) -> list:
        """State derivative at the current state for given ACTUAL thrusts [lbf]."""
        u, v, w, p, q, r, _, _, depth, phi, theta, psi = self.state
        return list(self._rhs(u, v, w, p, q, r, depth, phi, theta, psi, thrust_vertical,
                              thrust_port, thrust_starboard, self._buoyancy, yaw_torque))

    # -- outputs -----------------------------------------------------------------
    @property
    def depth(self) -> float:
        """[ft] D, positive down."""
        return self.state[8]

    @property
    def depth_rate(self) -> float:
        """[ft/s] D_dot (the current is horizontal)."""
        u, v, w = self.state[0:3]
        return down_rate(u, v, w, self.state[9], self.state[10])

    @property
    def heading(self) -> float:
        """[deg] psi wrapped to (-180, 180]."""
        return wrap_deg(math.degrees(self.state[11]))

    @property
    def yaw_rate(self) -> float:
        """[deg/s] body yaw rate r (what the gyro senses)."""
        return math.degrees(self.state[5])

    @property
    def pitch_deg(self) -> float:
        return math.degrees(self.state[10])

    @property
    def roll_deg(self) -> float:
        return math.degrees(self.state[9])

    @property
    def surge_speed(self) -> float:
        """[ft/s] u through the water."""
        return self.state[0]

    @property
    def north(self) -> float:
        return self.state[6]

    @property
    def east(self) -> float:
        return self.state[7]

    def true_outputs(self) -> tuple:
        """(depth, depth_rate, heading, yaw_rate, pitch_deg, roll_deg, surge_speed,
        north, east): the properties above from one read of the state.

        The plant slave copies these every step; nine property calls cost more
        than the arithmetic. Same expressions, same floats as the properties.
        """
        u, v, w, _, _, r, north, east, depth, phi, theta, psi = self.state
        degrees = math.degrees
        return (depth, down_rate(u, v, w, phi, theta), wrap_deg(degrees(psi)), degrees(r),
                degrees(theta), degrees(phi), u, north, east)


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


def make_rhs(c: SixDofCoefficients, current: tuple):
    """Build f(u, v, w, p, q, r, D, phi, theta, psi, T_v, T_p, T_s, B, N_ext) for one vehicle.

    Returns the 12 derivatives (nu_r_dot [ft/s^2, rad/s^2], N_dot, E_dot,
    D_dot [ft/s], Euler rates [rad/s]) as a tuple. The coefficients are bound
    once, as globals of the compiled function (the cheapest look-up in CPython
    after locals), and Table A2.1's zero terms are left out of its code.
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
    key = tuple(name for name, value in values.items() if value == 0.0)
    code = _RHS_CODE.get(key)
    if code is None:
        code = _RHS_CODE[key] = compile(rhs_source(values), "<sixdof rhs>", "exec")
    namespace = dict(values, sin=math.sin, cos=math.cos, tanh=math.tanh,
                     kinematics_from_trig=kinematics_from_trig)
    exec(code, namespace)  # noqa: S102 - our own template, no outside input
    return namespace["rhs"]
