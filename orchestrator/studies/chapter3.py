"""Chapter 3 studies on the reduced model (eq. 2.2.2), in-process.

- response-bound (Section 3.2): the minimum-time 1 ft move under +-5 lbf;
- pole-placement-step (Fig. 3.2): the step response with poles .7 and .8.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from seasquirt_fmus.controller.pole_placement import pole_placement_gains

from .common import Claim, StudyReport, first_time_within, plt, write_columns

__all__ = ["bang_bang", "minimum_time_move", "linear_bang_bang_closed_form",
           "response_bound", "pole_placement_step", "pp_step_response"]

T = 0.2  # [s] sample period
LIMIT = 5.0  # [lbf] thrust limit of every controller (Section 3.2.1)
NO_BUOYANCY = replace(DEPTH_IDENTIFIED, c=0.0)  # "assuming no net buoyancy"


def bang_bang(sequence, parameters=NO_BUOYANCY, sample_time=T):
    """Depth and rate after each thrust of ``sequence`` from rest at 0 ft: arrays (N+1,)."""
    d, w = 0.0, 0.0
    depths, rates = [d], [w]
    for u in sequence:
        d, w = reduced_step(d, w, float(u), parameters, sample_time)
        depths.append(d)
        rates.append(w)
    return np.array(depths), np.array(rates)


def linear_bang_bang_closed_form(n_up, n_down, a1, b1, b2, thrust=LIMIT, sample_time=T):
    """(d, w) after n_up steps of +thrust then n_down of -thrust, eq. 2.2.2 with a2 = c = 0.

    w(n) = a1^n w0 + b2 u (1 - a1^n) / (1 - a1);
    d(n) = d0 + T sum w(k) + n b1 u.
    """
    def phase(d, w, u, n):
        geometric = (1 - a1**n) / (1 - a1)
        sum_w = w * geometric + b2 * u / (1 - a1) * (n - geometric)
        return d + sample_time * sum_w + n * b1 * u, a1**n * w + b2 * u * geometric
    d, w = phase(0.0, 0.0, thrust, n_up)
    return phase(d, w, -thrust, n_down)


def minimum_time_move(distance=1.0, parameters=NO_BUOYANCY, sample_time=T, limit=LIMIT,
                      tolerance=1e-4, max_steps=40):
    """Fewest samples N with a thrust sequence |u| <= limit that ends at rest at ``distance``.

    For each N, minimise (d(N) - distance)^2 + (T w(N))^2 over u in [-limit, limit]^N,
    starting from the bang-bang guess; N is feasible when the residual is below
    ``tolerance``^2 (SLSQP; L-BFGS-B stalls on this problem). Returns (N, u sequence).
    """
    for n in range(1, max_steps + 1):
        def cost(u):
            d, w = bang_bang(u, parameters, sample_time)
            return (d[-1] - distance) ** 2 + (sample_time * w[-1]) ** 2
        best = None
        for split in range(1, n + 1):
            guess = np.r_[np.full(split, limit), np.full(n - split, -limit)]
            value = cost(guess)
            if best is None or value < best[0]:
                best = (value, guess)
        if best[0] < tolerance**2:
            return n, best[1]
        solution = minimize(cost, best[1], method="SLSQP", bounds=[(-limit, limit)] * n,
                            options={"ftol": 1e-14, "maxiter": 500})
        if solution.fun < tolerance**2:
            return n, solution.x
    return None, None


def response_bound(context) -> StudyReport:
    thesis = np.r_[np.full(12, LIMIT), np.full(6, -LIMIT)]  # 2.4 s at +5, 1.2 s at -5
    d_thesis, w_thesis = bang_bang(thesis)
    # after the thesis's schedule, thrust 0: where does the vehicle go?
    coast = np.r_[thesis, np.zeros(40)]
    d_coast, _ = bang_bang(coast)
    n_min, u_min = minimum_time_move()
    d_min, w_min = bang_bang(u_min)
    # minimum time to enter the 5 % band at all (ignoring the rest condition)
    d_full, _ = bang_bang(np.full(40, LIMIT))
    first_band = int(np.flatnonzero(d_full >= 0.95)[0])
    # the same move with the printed drag a2 removed (linear model)
    linear = replace(NO_BUOYANCY, a2=0.0)
    n_lin, _ = minimum_time_move(parameters=linear)
    time = np.arange(len(coast) + 1) * T
    padded = np.r_[u_min, np.zeros(len(coast) - len(u_min))]
    d_min_full, w_min_full = bang_bang(padded)
    write_columns(context.csv_path("trajectories"), {
        "time [s]": time,
        "thesis_thrust [lbf]": np.r_[coast, 0.0],
        "thesis_depth [ft]": d_coast,
        "minimum_time_thrust [lbf]": np.r_[padded, 0.0],
        "minimum_time_depth [ft]": d_min_full,
        "minimum_time_rate [ft/s]": w_min_full,
    })
    figure, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    axes[0].plot(time, d_coast, label="thesis schedule (2.4 s +5, 1.2 s -5, then 0)")
    axes[0].plot(time, d_min_full, label=f"minimum-time rest-to-rest ({n_min * T:.1f} s)")
    axes[0].axhspan(0.95, 1.05, color="0.9")
    axes[0].set_ylabel("depth [ft]")
    axes[0].invert_yaxis()
    axes[0].legend(fontsize=8)
    axes[1].step(time, np.r_[coast, 0.0], where="post", label="thesis")
    axes[1].step(time, np.r_[padded, 0.0], where="post", label="minimum time")
    axes[1].set_ylabel("thrust [lbf]")
    axes[1].set_xlabel("time [s]")
    axes[1].set_xlim(0, 8)
    axes[0].set_title("Section 3.2: 1 ft move under +-5 lbf, eq. 2.2.2 (a1=.9, a2=-.2, "
                      "b1=.002, b2=.02, c=0)", fontsize=9)
    context.save_figure(figure, "moves")
    t_up = float(np.argmax(np.asarray(u_min) < LIMIT - 1e-6)) * T  # full thrust, then braking
    values = dict(t_min=n_min * T, t_lin=n_lin * T, t_up=t_up, d_end=d_thesis[-1], w_end=w_thesis[-1],
                  d_coast=d_coast[-1], t_band=first_band * T, t_thesis=3.6)
    claims = [
        Claim("the best achievable response time of the vehicle to a 1 foot depth command "
              "change was found to be 3.6 seconds", "Section 3.2",
              "minimum-time rest-to-rest 1 ft move: {t_min:.1f} s ({t_up:.1f} s at +5 lbf, "
              "then braking; without the drag a2: {t_lin:.1f} s); first entry into the 5 % "
              "band at full thrust: {t_band:.1f} s",
              "no",
              "Eq. 2.2.2 with the printed estimates allows a faster move than 3.6 s (terminal "
              "rate 0.5 ft/s at 5 lbf, the 'less than 1 ft/s' of the text). The minimum is "
              "taken over every thrust sequence within +-5 lbf on the 0.2 s grid (exact rest "
              "at 1 ft); the thesis's 3.6 s is a bound of the same order but not this model's "
              "minimum, and the text does not say which extra condition it used.",
              values),
        Claim("obtained by applying maximum thrust (5 pounds) for 2.4 seconds and minimum "
              "thrust (-5 pounds) for 1.2 seconds to the reduced order model", "Section 3.2",
              "that schedule ends at d = {d_end:.3f} ft but moving up at w = {w_end:.3f} "
              "ft/s; coasting on with zero thrust the depth ends at {d_coast:.3f} ft",
              "partly",
              "The schedule reaches 1 ft within 5 % at 3.6 s, so it is a 3.6 s response in "
              "the thesis's 5 % sense, but it overshoots the rest condition: the vehicle is "
              "not at rest there. It is not time-optimal for eq. 2.2.2.",
              values),
    ]
    return StudyReport("response-bound", "Minimum-time 1 ft move (Section 3.2)",
                       "Eq. 2.2.2 with the identified estimates and c = 0, thrust within "
                       "+-5 lbf, T = 0.2 s; minimum-time sequences found by search over the "
                       "switch sample refined by bounded least squares.",
                       claims, context.figures, context.data)


def pp_step_response(step=1.0, steps=150, nonlinear=False, limit=None,
                     parameters=DEPTH_IDENTIFIED, poles=(0.7, 0.8)):
    """PP closed loop of eq. 3.2.4-3.2.5 with exact states and estimates; from rest at 0."""
    k1, k2 = pole_placement_gains(parameters.a1, parameters.b1, parameters.b2, poles, T)
    model = parameters if nonlinear else replace(parameters, a2=0.0)
    d, w = 0.0, 0.0
    depth, thrust = [d], []
    for _ in range(steps):
        u = k1 * (step - d) - k2 * w - parameters.c
        if limit is not None:
            u = max(-limit, min(limit, u))
        thrust.append(u)
        d, w = reduced_step(d, w, u, model, T)
        depth.append(d)
    return np.array(depth), np.r_[thrust, thrust[-1]], (k1, k2)


def pole_placement_step(context) -> StudyReport:
    steps = 150
    time = np.arange(steps + 1) * T
    d_lin, u_lin, gains = pp_step_response(steps=steps)
    d_nl, u_nl, _ = pp_step_response(steps=steps, nonlinear=True, limit=LIMIT)
    d_big, u_big, _ = pp_step_response(step=10.0, steps=steps, nonlinear=True, limit=LIMIT)
    closed = np.array([[1.0, T], [0.0, DEPTH_IDENTIFIED.a1]]) - np.outer(
        [DEPTH_IDENTIFIED.b1, DEPTH_IDENTIFIED.b2], gains)
    eigenvalues = np.sort(np.linalg.eigvals(closed).real)
    settle_lin = first_time_within(time, d_lin, 1.0, 0.05)
    settle_nl = first_time_within(time, d_nl, 1.0, 0.05)
    overshoot = max(0.0, d_lin.max() - 1.0) * 100
    overshoot_nl = max(0.0, d_nl.max() - 1.0) * 100
    saturated = np.flatnonzero(np.abs(u_big) >= LIMIT - 1e-9)
    linear_from = float(10.0 - d_big[saturated[-1] + 1]) if len(saturated) else math.nan
    write_columns(context.csv_path("response"), {
        "time [s]": time, "linear_depth [ft]": d_lin, "linear_thrust [lbf]": u_lin,
        "nonlinear_limited_depth [ft]": d_nl, "nonlinear_limited_thrust [lbf]": u_nl,
        "step10_depth [ft]": d_big, "step10_thrust [lbf]": u_big})
    figure, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    axes[0].plot(time, d_lin, label="linear (eq. 3.2.4)")
    axes[0].plot(time, d_nl, "--", label="with drag a2 and +-5 lbf limit")
    axes[0].axhline(1.0, color="k", linewidth=0.6)
    axes[0].axhspan(0.95, 1.05, color="0.92")
    axes[0].set_ylabel("depth [ft]")
    axes[0].invert_yaxis()
    axes[0].legend(fontsize=8)
    axes[1].plot(time, u_lin, label="linear")
    axes[1].plot(time, u_nl, "--", label="limited")
    axes[1].set_ylabel("thrust [lbf]")
    axes[1].set_xlabel("time [s]")
    axes[1].set_xlim(0, 20)
    axes[0].set_title("Fig. 3.2: step response, poles at 0.7 and 0.8", fontsize=9)
    context.save_figure(figure, "step")
    values = dict(k1=gains[0], k2=gains[1], p1=eigenvalues[0], p2=eigenvalues[1],
                  settle=settle_lin, overshoot=overshoot, settle_nl=settle_nl,
                  overshoot_nl=overshoot_nl, linear_from=linear_from)
    claims = [
        Claim("the response has no overshoot as desired and meets the response time "
              "specification (about 5 s to within 5 % for a 1 ft step)", "Section 3.2.1, Fig. 3.2",
              "K1 = {k1:.2f}, K2 = {k2:.2f}, closed-loop poles {p1:.3f}, {p2:.3f}; 5 % "
              "settling {settle:.1f} s, overshoot {overshoot:.2f} %; with the drag term and "
              "the 5 lbf limit: {settle_nl:.1f} s, {overshoot_nl:.2f} %",
              "yes" if overshoot < 0.5 and settle_lin <= 5.5 else "partly",
              "Gains from the characteristic polynomial (eq. 3.2.6 as printed is wrong, "
              "docs/design.md).", values),
        Claim("for the poles chosen above this amount [the depth error below which the "
              "response is linear] turned out to be about 2 feet", "Section 3.2.1",
              "10 ft step: thrust leaves the 5 lbf limit {linear_from:.2f} ft from the target",
              "yes" if 1.5 <= linear_from <= 3.0 else "no",
              "Measured on eq. 2.2.2 with the limit and exact states; the thesis measured it "
              "on the six-dof model, whose heave drag and added mass differ from the "
              "reduced model's.", values),
    ]
    return StudyReport("pole-placement-step", "Pole-placement step response (Fig. 3.2)",
                       "Eq. 3.2.4 closed by eq. 3.2.5 with exact states and the identified "
                       "estimates, 1 ft step; also with the a2 drag and the +-5 lbf limit, and "
                       "a 10 ft step to find where saturation ends.",
                       claims, context.figures, context.data)
