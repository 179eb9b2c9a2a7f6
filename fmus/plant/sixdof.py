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

import math

from ..common.angles import wrap_deg
from ..common.kinematics import down_rate
from .disturbances import DisturbanceParameters, buoyancy_change_at
from .sixdof_coefficients import (CALIBRATED, COEFFICIENT_SETS,  # noqa: F401 (re-exported)
                                  DEFAULT_COEFFICIENT_SET, GRAVITY, TABLE_A2_1,
                                  SixDofCoefficients, apply_overrides, parse_overrides)
from .sixdof_rhs import SPEED_SMOOTHING, make_rhs, rhs_source, rhs_values  # noqa: F401
from .thrusters import ThrusterParameters, static_thrust_constants, static_thrust_of

__all__ = ["SixDofCoefficients", "SixDofVehicle", "TABLE_A2_1", "CALIBRATED",
           "DEFAULT_COEFFICIENT_SET", "COEFFICIENT_SETS", "DEFAULT_INTERNAL_STEP", "GRAVITY",
           "SPEED_SMOOTHING", "apply_overrides", "parse_overrides", "make_rhs", "rhs_source",
           "true_outputs_of", "PLAN"]

# [s] RK4 step, T/8: the largest T/n whose worst depth and heading errors on the
# aggressive manoeuvres stay under 1/1000 of an A/D count with a factor 1.5 to
# spare (readme, "Integration"; benchmarks/bench_plant_step.py measures it)
DEFAULT_INTERNAL_STEP = 0.025
# the names of SixDofVehicle._step_plan's values, in its order
PLAN = ("count", "dt", "half", "sixth", "dhv", "dhp", "dhs", "dfv", "dfp", "dfs")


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
    core : CompiledCore or None
        The compiled core (:mod:`.compiled_core`) that runs :meth:`advance`'s
        RK4 loop in C; None (default): the loop runs in Python. Both give the
        same floats.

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
                 initial_roll: float = 0.0, *, core=None):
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
        self.core = core
        self.sensor_constants = None  # readings' trailing arguments (bind_sensors)
        self._build()

    # -- pickling (FMU state): the right-hand side and the compiled core's binding
    # are closures, rebuilt on load (the core itself pickles as its library's path)
    def __getstate__(self):
        state = dict(self.__dict__)
        del state["_rhs"], state["_advance_compiled"]
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._build()

    def _build(self):
        self._rhs = make_rhs(self.coefficients, self.current)
        self._buoyancy = self.coefficients.buoyancy  # [lbf] B = W + (B - W)
        self._advance_compiled = None
        self._lags = tuple(th.time_constant > 0.0 for th in self.thrusters)
        self._lagged = any(self._lags)
        self._thrust_constants = tuple(static_thrust_constants(th) for th in self.thrusters)
        self._omega = 2.0 * math.pi / self.disturbances.thrust_period  # [rad/s]
        self._plan_duration = None  # [s] the duration _plan was formed for
        self._plan = None
        if self.core is not None:  # after the constants it binds
            self._advance_compiled = self.core.bind(
                rhs_values(self.coefficients, self.current), self.disturbances.buoyancy_events,
                self._compiled_constants(), PLAN)
            if self.sensor_constants is not None:
                self._advance_compiled.bind_sensors(self.sensor_constants)

    def _compiled_constants(self) -> dict:
        """The inputs of the compiled core that stay the same for this vehicle, by name."""
        constants_v, constants_p, constants_s = self._thrust_constants
        lag_v, lag_p, lag_s = self._lags
        return {"constants_v": constants_v, "constants_p": constants_p,
                "constants_s": constants_s, "lag_v": lag_v, "lag_p": lag_p, "lag_s": lag_s,
                "lagged": self._lagged, "amplitude": self.disturbances.thrust_amplitude,
                "omega": self._omega, "yaw_torque": self.disturbances.yaw_torque,
                "self._buoyancy": self._buoyancy}

    def _step_plan(self, duration: float) -> tuple:
        """(count, dt, half, sixth, dhv, dhp, dhs, dfv, dfp, dfs) of :meth:`advance` for
        ``duration``: the RK4 steps and the thrust lag's factors over half and whole steps.
        A host steps with one duration, so the last one's are kept."""
        if duration != self._plan_duration:
            count = max(1, math.ceil(duration / self.internal_step - 1e-9))
            dt = duration / count  # [s]
            half = 0.5 * dt  # [s]
            if self._lagged:
                # tau dF/dt = F_static - F, exact over a step:
                # F(t + s) = F_s + (F(t) - F_s) e^(-s/tau)
                dhv, dhp, dhs = (math.exp(-half / th.time_constant) if th.time_constant > 0.0
                                 else 0.0 for th in self.thrusters)
                dfv, dfp, dfs = dhv * dhv, dhp * dhp, dhs * dhs
            else:  # [-] unused (bound for the compiled core)
                dhv = dhp = dhs = dfv = dfp = dfs = 0.0
            self._plan = (count, dt, half, dt / 6.0, dhv, dhp, dhs, dfv, dfp, dfs)
            self._plan_duration = duration
        return self._plan

    # -- integration -------------------------------------------------------------
    def advance(self, time: float, duration: float, thrust_vertical: float,
                thrust_port: float, thrust_starboard: float) -> None:
        """Integrate from ``time`` [s] over ``duration`` [s] with the commands [lbf] held.

        Classic RK4 (Fossen 2011, Appendix B.1) written out per state: each stage
        is the same ``x + h k`` per component as a list of stages would compute,
        in the same order, so the result is bit-identical to the list form
        (tests/unit/test_plant_sixdof_oracle.py) without building 4 lists and
        zips per step. With a compiled core the statements from the thrust map
        to the end of the loop run in C, translated from this very code
        (:mod:`.sixdof_c`): one call, the same floats.
        """
        if duration <= 0.0:
            return
        compiled = self._advance_compiled
        if compiled is not None:  # the statements below, translated to C (sixdof_c): one call
            compiled.advance(self, time, duration, thrust_vertical, thrust_port, thrust_starboard)
            return
        count, dt, half, sixth, dhv, dhp, dhs, dfv, dfp, dfs = self._step_plan(duration)
        constants_v, constants_p, constants_s = self._thrust_constants
        lag_v, lag_p, lag_s = self._lags  # which thrusters lag
        tv_prev, tp_prev, ts_prev = self.thrust_actual  # [lbf] at the end of the last call
        lagged = self._lagged
        dist = self.disturbances
        amplitude = dist.thrust_amplitude  # [lbf]
        omega = self._omega  # [rad/s]
        events = dist.buoyancy_events
        yaw_torque = dist.yaw_torque  # [ft lbf]
        rhs = self._rhs
        sin = math.sin
        u, v, w, p, q, r, n, e, d, phi, theta, psi = self.state
        # sixdof_c translates from here to the end of the loop
        fv = static_thrust_of(thrust_vertical, constants_v)  # [lbf] static (lag-free) thrusts
        fp = static_thrust_of(thrust_port, constants_p)
        fs = static_thrust_of(thrust_starboard, constants_s)
        if lagged:
            # a thruster without lag jumps to its new thrust at the start of the call
            tv0 = tv_prev if lag_v else fv
            tp0 = tp_prev if lag_p else fp
            ts0 = ts_prev if lag_s else fs
        else:  # every thrust is the static one over the whole call
            tv0, tp0, ts0 = fv, fp, fs
        # [lbf] the thrusts at the middle and at the end of a step: formed per step if lagged
        tv_h = tv1 = tv0
        tp_h = tp1 = tp0
        ts_h = ts1 = ts0
        buoyancy = self._buoyancy  # [lbf] B without events
        d0 = dh = d1 = 0.0  # [lbf] sinusoidal disturbance at the stage times
        for i in range(count):
            t0 = time + i * dt
            if events:
                buoyancy = self._buoyancy + buoyancy_change_at(events, t0 + 1e-9 * dt)
            if lagged:  # thrusts at the middle and end of the step (exact lag)
                tv_h, tp_h, ts_h = (fv + (tv0 - fv) * dhv, fp + (tp0 - fp) * dhp,
                                    fs + (ts0 - fs) * dhs)
                tv1, tp1, ts1 = (fv + (tv0 - fv) * dfv, fp + (tp0 - fp) * dfp,
                                 fs + (ts0 - fs) * dfs)
            if amplitude != 0.0:
                d0 = amplitude * sin(omega * t0)
                dh = amplitude * sin(omega * (t0 + half))
                d1 = amplitude * sin(omega * (t0 + dt))
            # k1 .. k4 of RK4; N and E enter no right-hand side: their stages are not formed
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

    def bind_sensors(self, constants: tuple) -> None:
        """Let :meth:`advance_and_read` read the sensors with ``constants``.

        ``constants``: :func:`.sensors.readings`' trailing arguments (a
        ``SensorSuite``'s ``reading_constants``), kept for a restored state.
        """
        self.sensor_constants = tuple(constants)
        if self._advance_compiled is not None:
            self._advance_compiled.bind_sensors(self.sensor_constants)

    def advance_and_read(self, time: float, duration: float, thrust_vertical: float,
                         thrust_port: float, thrust_starboard: float, gyro_bias: float,
                         draws) -> tuple:
        """:meth:`advance`, then the true outputs and the sensors' readings, in one C call.

        Only with a compiled core and :meth:`bind_sensors`; ``gyro_bias`` [deg/s]
        and ``draws`` (the first five of the sample's) are :func:`.sensors.readings`'
        arguments of those names. Returns :meth:`true_outputs` followed by the
        readings of them, the same floats as those two in Python.
        """
        return self._advance_compiled.advance(self, time, duration, thrust_vertical,
                                              thrust_port, thrust_starboard, gyro_bias, draws)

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
        u, v, w, _, _, r, n, e, d, phi, theta, psi = self.state
        return true_outputs_of(u, v, w, r, n, e, d, phi, theta, psi)


def true_outputs_of(u, v, w, r, n, e, d, phi, theta, psi):
    """:meth:`SixDofVehicle.true_outputs` of the states of these names (translated to C)."""
    return (d, down_rate(u, v, w, phi, theta), wrap_deg(math.degrees(psi)), math.degrees(r),
            math.degrees(theta), math.degrees(phi), u, n, e)
