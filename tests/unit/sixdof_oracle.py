"""The six-dof vehicle's integrator as it was before its restructuring: the test oracle.

A frozen copy of ``SixDofVehicle.advance`` and ``_make_rhs`` at commit 428d2bb
(RK4 stages built as lists with zips, every coefficient of Table A2.1 in the
right-hand side including its zeros). ``tests/unit/test_plant_sixdof_oracle.py``
asserts that the restructured vehicle gives bit-identical states. Do not edit
this file to follow the production code: it is the reference.
"""

import math

import numpy as np

from seasquirt_fmus.common.kinematics import kinematics_from_trig
from seasquirt_fmus.plant.disturbances import buoyancy_change_at
from seasquirt_fmus.plant.sixdof import SPEED_SMOOTHING, SixDofCoefficients, SixDofVehicle
from seasquirt_fmus.plant.thrusters import static_thrust


class OracleSixDofVehicle(SixDofVehicle):
    """SixDofVehicle with its integrator as before its restructuring (constructor and state shared)."""

    def _build(self):
        self._rhs = _make_rhs(self.coefficients, self.current)

    # -- integration -------------------------------------------------------------
    def advance(self, time: float, duration: float, thrust_vertical: float,
                thrust_port: float, thrust_starboard: float) -> None:
        """Integrate from ``time`` [s] over ``duration`` [s] with the commands [lbf] held."""
        if duration <= 0.0:
            return
        count = max(1, math.ceil(duration / self.internal_step - 1e-9))
        dt = duration / count
        half = 0.5 * dt
        vertical, port, starboard = self.thrusters
        targets = (static_thrust(thrust_vertical, vertical),
                   static_thrust(thrust_port, port),
                   static_thrust(thrust_starboard, starboard))
        decay_half = tuple(math.exp(-half / th.time_constant) if th.time_constant > 0.0
                           else 0.0 for th in self.thrusters)
        decay_full = tuple(d * d for d in decay_half)
        fv, fp, fs = targets
        # a thruster without lag jumps to its new thrust at the start of the call
        tv0, tp0, ts0 = (previous if thruster.time_constant > 0.0 else target
                         for previous, target, thruster in
                         zip(self.thrust_actual, targets, self.thrusters))
        dhv, dhp, dhs = decay_half
        dfv, dfp, dfs = decay_full
        dist = self.disturbances
        amplitude = dist.thrust_amplitude
        omega = 2.0 * math.pi / dist.thrust_period
        events = dist.buoyancy_events
        base_buoyancy = self.coefficients.buoyancy
        yaw_torque = dist.yaw_torque
        rhs = self._rhs
        s = self.state
        for i in range(count):
            t0 = time + i * dt
            buoyancy = base_buoyancy + (buoyancy_change_at(events, t0 + 1e-9 * dt)
                                        if events else 0.0)
            # thrusts at the start, middle and end of the step (exact lag)
            tv_h, tp_h, ts_h = fv + (tv0 - fv) * dhv, fp + (tp0 - fp) * dhp, fs + (ts0 - fs) * dhs
            tv1, tp1, ts1 = fv + (tv0 - fv) * dfv, fp + (tp0 - fp) * dfp, fs + (ts0 - fs) * dfs
            if amplitude != 0.0:
                d0 = amplitude * math.sin(omega * t0)
                dh = amplitude * math.sin(omega * (t0 + half))
                d1 = amplitude * math.sin(omega * (t0 + dt))
            else:
                d0 = dh = d1 = 0.0
            k1 = rhs(s, tv0 + d0, tp0, ts0, buoyancy, yaw_torque)
            k2 = rhs([a + half * b for a, b in zip(s, k1)], tv_h + dh, tp_h, ts_h,
                     buoyancy, yaw_torque)
            k3 = rhs([a + half * b for a, b in zip(s, k2)], tv_h + dh, tp_h, ts_h,
                     buoyancy, yaw_torque)
            k4 = rhs([a + dt * b for a, b in zip(s, k3)], tv1 + d1, tp1, ts1,
                     buoyancy, yaw_torque)
            sixth = dt / 6.0
            s = [a + sixth * (b1 + 2.0 * (b2 + b3) + b4)
                 for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)]
            tv0, tp0, ts0 = tv1, tp1, ts1
        self.state = s
        self.thrust_actual = (tv0, tp0, ts0)


def _make_rhs(c: SixDofCoefficients, current: tuple):
    """Build the right-hand side f(state, T_v, T_p, T_s, B, N_ext) as a closure over floats.

    A closure over local floats is the cheapest way to evaluate the equations
    in CPython (no attribute look-ups, no numpy call overhead for 6x6 work).
    """
    m = c.mass
    weight = c.weight
    xg, yg, zg, xb, yb, zb = c.x_g, c.y_g, c.z_g, c.x_b, c.y_b, c.z_b
    ixx, iyy, izz = c.I_xx, c.I_yy, c.I_zz
    izz_iyy, ixx_izz, iyy_ixx = izz - iyy, ixx - izz, iyy - ixx  # [slug ft^2]
    m_xg, m_yg, m_zg = m * xg, m * yg, m * zg  # [slug ft] first mass moments
    x_uu = c.X_uu
    y_vv, y_ur, y_uv = c.Y_vv, c.Y_ur, c.Y_uv
    z_ww, z_uw, z_uq = c.Z_ww, c.Z_uw, c.Z_uq
    k_pp = c.K_pp
    m_uw, m_uq, m_qq, m_ww = c.M_uw, c.M_uq, c.M_qq, c.M_ww
    n_ur, n_uv, n_rr = c.N_ur, c.N_uv, c.N_rr
    lever = c.Y_T
    z_h, x_v = c.horizontal_thruster_z, c.vertical_thruster_x
    inv_hull = 1.0 / c.hull_height
    inverse = np.linalg.inv(c.mass_matrix())
    (i00, i01, i02, i03, i04, i05), (i10, i11, i12, i13, i14, i15), \
        (i20, i21, i22, i23, i24, i25), (i30, i31, i32, i33, i34, i35), \
        (i40, i41, i42, i43, i44, i45), (i50, i51, i52, i53, i54, i55) = inverse.tolist()
    # With Y_g = 0 (and no cross added masses, none in Table A2.1) the longitudinal
    # (u, w, q) and lateral (v, p, r) motions decouple in M, hence in M^-1.
    lateral, longitudinal = (1, 3, 5), (0, 2, 4)
    decoupled = all(inverse[i, j] == 0.0 and inverse[j, i] == 0.0
                    for i in lateral for j in longitudinal)
    current_north, current_east = current
    sin, cos, tanh = math.sin, math.cos, math.tanh
    inv_smooth = 1.0 / SPEED_SMOOTHING

    def rhs(s, t_v, t_p, t_s, buoyancy, yaw_torque):
        u, v, w, p, q, r, _, _, depth, phi, theta, psi = s
        sphi, cphi = sin(phi), cos(phi)
        sth, cth = sin(theta), cos(theta)
        spsi, cpsi = sin(psi), cos(psi)
        if depth < 0.0:  # partly out of the water: buoyancy falls with emersion
            x = 1.0 + depth * inv_hull  # [-] 1 at the surface, 0 fully out
            # C2 "smootherstep" 6x^5 - 15x^4 + 10x^3, so RK4 keeps its order at crossings
            buoyancy *= x * x * x * (10.0 + x * (6.0 * x - 15.0)) if x > 0.0 else 0.0
        # weight at r_g, buoyancy at r_b; g_b = body components of "down"
        gx, gy, gz = -sth, cth * sphi, cth * cphi
        net = weight - buoyancy
        wx, wy, wz = weight * xg - buoyancy * xb, weight * yg - buoyancy * yb, \
            weight * zg - buoyancy * zb
        # rigid-body Coriolis / centripetal terms (Appendix 2 left-hand sides)
        ax = -v * r + w * q - xg * (q * q + r * r) + yg * p * q + zg * p * r
        ay = -w * p + u * r - yg * (r * r + p * p) + zg * q * r + xg * q * p
        az = -u * q + v * p - zg * (p * p + q * q) + xg * r * p + yg * r * q
        f_x = (x_uu * u * abs(u) + net * gx + t_p + t_s - m * ax)
        # |u| for the damping-type terms (they must damp astern too), smoothed as
        # u tanh(u / u_s) so the right-hand side stays smooth through u = 0
        speed = u * tanh(u * inv_smooth)
        f_y = (y_vv * v * abs(v) + y_ur * u * r + y_uv * speed * v + net * gy - m * ay)
        f_z = (z_ww * w * abs(w) + z_uw * speed * w + z_uq * u * q + net * gz + t_v - m * az)
        f_k = (k_pp * p * abs(p) + wy * gz - wz * gy
               - izz_iyy * q * r - m_yg * az + m_zg * ay)
        f_m = (m_uw * u * w + m_uq * speed * q + m_qq * q * abs(q) + m_ww * w * abs(w)
               + wz * gx - wx * gz - x_v * t_v + z_h * (t_p + t_s)
               - ixx_izz * r * p - m_zg * ax + m_xg * az)
        f_n = (n_ur * speed * r + n_uv * u * v + n_rr * r * abs(r) + wx * gy - wy * gx
               + lever * (t_p - t_s) + yaw_torque
               - iyy_ixx * p * q - m_xg * ay + m_yg * ax)
        n_dot, e_dot, d_dot, phi_dot, theta_dot, psi_dot = kinematics_from_trig(
            u, v, w, p, q, r, sphi, cphi, sth, cth, spsi, cpsi)
        if decoupled:  # (u, w, q) and (v, p, r) blocks of M^-1: half the products
            return [
                i00 * f_x + i02 * f_z + i04 * f_m,
                i11 * f_y + i13 * f_k + i15 * f_n,
                i20 * f_x + i22 * f_z + i24 * f_m,
                i31 * f_y + i33 * f_k + i35 * f_n,
                i40 * f_x + i42 * f_z + i44 * f_m,
                i51 * f_y + i53 * f_k + i55 * f_n,
                n_dot + current_north, e_dot + current_east, d_dot,
                phi_dot, theta_dot, psi_dot,
            ]
        return [
            i00 * f_x + i01 * f_y + i02 * f_z + i03 * f_k + i04 * f_m + i05 * f_n,
            i10 * f_x + i11 * f_y + i12 * f_z + i13 * f_k + i14 * f_m + i15 * f_n,
            i20 * f_x + i21 * f_y + i22 * f_z + i23 * f_k + i24 * f_m + i25 * f_n,
            i30 * f_x + i31 * f_y + i32 * f_z + i33 * f_k + i34 * f_m + i35 * f_n,
            i40 * f_x + i41 * f_y + i42 * f_z + i43 * f_k + i44 * f_m + i45 * f_n,
            i50 * f_x + i51 * f_y + i52 * f_z + i53 * f_k + i54 * f_m + i55 * f_n,
            n_dot + current_north, e_dot + current_east, d_dot,
            phi_dot, theta_dot, psi_dot,
        ]

    return rhs
