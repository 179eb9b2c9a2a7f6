"""Section 4.1 identification comparisons, in-process (the thesis's were Matlab runs).

- identification-linear (Fig. 4.1): plant 4.1.1, PRBS +-1, 500 iterations, final
  parameter-error norm against signal-to-noise ratio for RLS, NLMS, OEM and a Kalman filter;
- identification-seasquirt (Fig. 4.2): eq. 2.2.2 with the identified parameters, 0.05 ft
  quantization, a square-wave command (amplitude 1, random duty) under feedback, 4000
  iterations, the estimator's four methods.
"""

from __future__ import annotations

import warnings

import numpy as np

from seasquirt_fmus.common.profiles import THESIS_DEPTH_ESTIMATOR
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from seasquirt_fmus.controller.pole_placement import PolePlacementLaw
from seasquirt_fmus.estimator.linear_form import identify_linear
from seasquirt_fmus.estimator.nlms import NormalizedLeastMeanSquares
from seasquirt_fmus.estimator.oem import OutputErrorMinimization
from seasquirt_fmus.estimator.rls import RecursiveLeastSquares
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor

from .common import Claim, StudyReport, plt, write_columns

__all__ = ["LINEAR_TRUE", "linear_plant", "prbs", "LinearKalmanIdentifier",
           "identify_linear_all", "identification_linear", "identification_seasquirt",
           "seasquirt_identification_run"]

# eq. 4.1.1 in the form 3.1.2: y(N+1) = 1.5 y(N) - .7 y(N-1) + u(N) + .5 u(N-1)
LINEAR_TRUE = np.array([1.5, -0.7, 1.0, 0.5])
METHODS = ("rls", "nlms", "oem", "kf")
LABELS = {"rls": "RLS", "nlms": "NLMS", "oem": "OEM", "kf": "KF", "ekf": "KF (thesis Q, R = 10)",
          "ekf_r100": "KF (R = 100)"}


def prbs(rng, length, hold=1):
    """Pseudo-random binary sequence +-1, each value held ``hold`` samples."""
    bits = rng.integers(0, 2, size=(length + hold - 1) // hold) * 2.0 - 1.0
    return np.repeat(bits, hold)[:length]


def linear_plant(inputs):
    """Noise-free output of eq. 4.1.1 from rest."""
    y = np.zeros(len(inputs))
    for k in range(1, len(inputs)):
        y_2 = y[k - 2] if k >= 2 else 0.0
        u_2 = inputs[k - 2] if k >= 2 else 0.0
        y[k] = 1.5 * y[k - 1] - 0.7 * y_2 + inputs[k - 1] + 0.5 * u_2
    return y


class LinearKalmanIdentifier:
    """Kalman filter on z = [a1 a2 b1 b2 y(N) y(N-1)] for eq. 3.1.2 with output noise.

    The parameters are random walks (weight ``q_theta``), the two output states carry
    the model y(N+1) = a1 y(N) + a2 y(N-1) + b1 u(N) + b2 u(N-1) (weight ``q_state``),
    the measurement is y(N) + v (weight ``r``): the extended Kalman filter of Section
    3.1.4 applied to the linear plant, so measurement noise does not bias it.
    """

    def __init__(self, theta0=(0.0, 0.0, 0.0, 0.0), q_theta=1e-5, q_state=1e-3, r=1.0,
                 p0_theta=1.0):
        self.z = np.r_[np.asarray(theta0, dtype=float), 0.0, 0.0]
        self.P = np.diag([p0_theta] * 4 + [1.0, 1.0])
        self.Q = np.diag([q_theta] * 4 + [q_state, q_state])
        self.r = float(r)

    def step(self, measurement, u_now, u_prev):
        a1, a2, b1, b2, y1, y2 = self.z
        predicted = np.array([a1, a2, b1, b2, a1 * y1 + a2 * y2 + b1 * u_now + b2 * u_prev, y1])
        F = np.eye(6)
        F[4] = [y1, y2, u_now, u_prev, a1, a2]
        F[5] = [0, 0, 0, 0, 1, 0]
        P = F @ self.P @ F.T + self.Q
        S = P[4, 4] + self.r
        K = P[:, 4] / S
        self.z = predicted + K * (measurement - predicted[4])
        self.P = P - np.outer(K, P[4])
        self.P = 0.5 * (self.P + self.P.T)
        return self.z[:4]


def identify_linear_all(seed, snr, iterations=500):
    """Final parameter-error norm of each method on one noisy record of eq. 4.1.1."""
    rng = np.random.default_rng(seed)
    u = prbs(rng, iterations + 1)
    clean = linear_plant(u)
    sigma = float(np.std(clean)) / snr
    measured = clean + rng.normal(0.0, sigma, size=clean.shape)
    errors = {}
    zero = np.zeros(4)
    algorithms = {
        "rls": (RecursiveLeastSquares(zero, p0=1000.0, forgetting=1.0), False),
        "nlms": (NormalizedLeastMeanSquares(zero, mu=0.1), False),
        "oem": (OutputErrorMinimization(zero, mu=0.001, n_poles=2, normalized=False), True),
    }
    for name, (algorithm, output_error) in algorithms.items():
        history = identify_linear(algorithm, measured, u, 2, 2, output_error=output_error)
        errors[name] = float(np.linalg.norm(history[-1] - LINEAR_TRUE))
    kf = LinearKalmanIdentifier(r=max(sigma**2, 1e-6))
    theta = zero
    for k in range(1, len(measured)):
        theta = kf.step(measured[k], u[k - 1], u[k - 2] if k >= 2 else 0.0)
    errors["kf"] = float(np.linalg.norm(theta - LINEAR_TRUE))
    return errors


def _plot_error_curves(context, stem, snrs, table, methods, title):
    figure, axis = plt.subplots(figsize=(6.5, 4))
    for method in methods:
        axis.loglog(snrs, table[method], "o-", label=LABELS[method])
    axis.set_xlabel("signal-to-noise ratio (std of output / std of noise)")
    axis.set_ylabel("norm of final parameter error")
    axis.grid(True, which="both", linewidth=0.3)
    axis.legend()
    axis.set_title(title, fontsize=9)
    context.save_figure(figure, stem)


def _quiet(function):
    """Run without numpy overflow warnings: OEM and the EKF do diverge at low SNR, and their
    own guards (projection, restore) handle it; the result is what the table reports."""
    def wrapped(*args, **kwargs):
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            return function(*args, **kwargs)
    wrapped.__name__ = function.__name__
    wrapped.__doc__ = function.__doc__
    return wrapped


@_quiet
def identification_linear(context) -> StudyReport:
    snrs = np.array([1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0])
    seeds = range(context.sized(10, 1))
    iterations = context.sized(500, 100)
    rows = {"snr": [], "seed": [], **{m: [] for m in METHODS}}
    for snr in snrs:
        for seed in seeds:
            errors = identify_linear_all(seed, snr, iterations)
            rows["snr"].append(snr)
            rows["seed"].append(seed)
            for method in METHODS:
                rows[method].append(errors[method])
    write_columns(context.csv_path("errors"), rows)
    snr_column = np.array(rows["snr"])
    median = {m: np.array([np.median(np.array(rows[m])[snr_column == s]) for s in snrs])
              for m in METHODS}
    _plot_error_curves(context, "errors", snrs, median, METHODS,
                       f"Fig. 4.1: plant 4.1.1, PRBS +-1, {iterations} iterations, median of "
                       f"{len(seeds)} seeds")
    low = snrs <= 2.0
    kf_best_low = all(median["kf"][i] <= min(median[m][i] for m in ("rls", "nlms", "oem"))
                      for i in np.flatnonzero(low))
    kf_best_count = sum(median["kf"][i] <= min(median[m][i] for m in ("rls", "nlms", "oem"))
                        for i in range(len(snrs)))
    values = {f"{m}_snr1": median[m][0] for m in METHODS}
    values.update({f"{m}_snr100": median[m][-1] for m in METHODS})
    values["kf_best_count"] = kf_best_count
    values["snr_count"] = len(snrs)
    claim = Claim(
        "the extended Kalman Filter always performed best relative to the other methods "
        "especially for low signal-to-noise ratios", "Section 4.1, Fig. 4.1",
        "median error norm at SNR 1: KF {kf_snr1:.3f}, RLS {rls_snr1:.3f}, NLMS "
        "{nlms_snr1:.3f}, OEM {oem_snr1:.3f}; at SNR 100: KF {kf_snr100:.4f}, RLS "
        "{rls_snr100:.4f}, NLMS {nlms_snr100:.4f}, OEM {oem_snr100:.4f}; KF best at "
        "{kf_best_count:.0f} of {snr_count:.0f} SNRs",
        "yes" if kf_best_low and kf_best_count == len(snrs) else (
            "partly" if kf_best_low else "no"),
        "Noise is added to the measured output (the thesis's 'measurement noise'); SNR = "
        "std of the noise-free output / noise std. The KF here is the Section 3.1.4 filter "
        "with the two outputs as states; its weights, like the others' step sizes, were "
        "set once for low SNR." + ("" if kf_best_count == len(snrs) else
                                   " KF is best at low SNR; at high SNR RLS (unbiased there) "
                                   "ends closer, because the KF's random-walk weight q_theta "
                                   "= 1e-5, chosen for low SNR, keeps it from settling "
                                   "completely."), values)
    return StudyReport("identification-linear", "Identification methods on a linear plant "
                       "(Fig. 4.1)",
                       f"Eq. 4.1.1 driven by a PRBS +-1, Gaussian measurement noise, {iterations} "
                       f"iterations from zero estimates, {len(seeds)} seeds per SNR; RLS "
                       f"(lambda = 1), NLMS (mu = .1), OEM (mu = .001) from "
                       f"seasquirt_fmus.estimator, KF as described in the table.",
                       [claim], context.figures, context.data)


def seasquirt_identification_run(method, noise_std, seed, iterations=4000,
                                 quantization=0.05, truth=DEPTH_IDENTIFIED):
    """Eq. 2.2.2 under pole-placement feedback to a square-wave command; returns (estimates, snr)."""
    rng = np.random.default_rng(seed)
    extra = {"r": 100.0} if method == "ekf_r100" else {}
    config = EstimatorConfig(method=method.replace("_r100", ""), gating_enable=False, fbi_enable=False,
                             excitation_enable=False, safety_net_limit=1e6, seed=seed,
                             **{**THESIS_DEPTH_ESTIMATOR, **extra})
    estimator = EstimatorSupervisor(config)
    law = PolePlacementLaw()
    # square wave of amplitude 1 about 5 ft, 20 s period, random duty ratio
    period = 100  # [samples]
    command = np.empty(iterations)
    for start in range(0, iterations, period):
        high = int(rng.uniform(0.2, 0.8) * period)
        command[start:start + high] = 6.0
        command[start + high:start + period] = 4.0
    d, w, u = 5.0, 0.0, 0.0
    depths = np.empty(iterations)
    for n in range(iterations):
        measured = np.floor((d + rng.normal(0.0, noise_std)) / quantization + 0.5) * quantization
        estimator.sample(measured, u, command[n])
        # feedback on the true states with the true model: the same excitation at every
        # noise level, so only the identification sees the noise
        u = law.control(d, w, truth.b1, truth.a1, truth.b2, truth.c, command[n])
        depths[n] = d
        d, w = reduced_step(d, w, u, truth, 0.2)
    snr = float(np.std(depths)) / noise_std
    return np.array(estimator.parameters), snr


@_quiet
def identification_seasquirt(context) -> StudyReport:
    noise_levels = context.sized([1.0, 0.3, 0.1, 0.03, 0.01], [0.3, 0.01])
    seeds = range(context.sized(2, 1))
    iterations = context.sized(4000, 200)
    methods = ("ekf", "ekf_r100", "rls", "nlms", "oem")
    rows = _seasquirt_identification_rows(noise_levels, seeds, iterations, methods)
    write_columns(context.csv_path("errors"), rows)
    table, a2_error, snrs = _seasquirt_error_table(rows, noise_levels, methods)
    _plot_error_curves(context, "errors", np.array(snrs), table, methods,
                       f"Fig. 4.2: eq. 2.2.2, 0.05 ft quantization, feedback, {iterations} "
                       "iterations")
    claims = _seasquirt_claims(table, a2_error, snrs, methods)
    return StudyReport("identification-seasquirt", "Identification methods on the reduced "
                       "Sea Squirt model (Fig. 4.2)",
                       f"Eq. 2.2.2 (a1 = .9, a2 = -.2, b1 = .002, b2 = .02, c = -.5), depth "
                       f"quantized to 0.05 ft after Gaussian noise, square-wave command 5 +- 1 "
                       f"ft with random duty, {iterations} iterations, {len(seeds)} seed(s) per "
                       f"noise level, the SeaSquirtEstimator's EstimatorSupervisor with each "
                       f"method. SNR = std of the true depth / noise std.",
                       claims, context.figures, context.data)


def _seasquirt_identification_rows(noise_levels, seeds, iterations: int, methods) -> dict:
    """One row per noise level, seed and method: the SNR, the estimate and its error norm."""
    truth = np.array(DEPTH_IDENTIFIED.as_tuple())
    rows = {"noise_std [ft]": [], "snr": [], "seed": [], "method": [],
            "b1": [], "a1": [], "a2": [], "b2": [], "c [lbf]": [], "error_norm": []}
    for noise in noise_levels:
        for seed in seeds:
            for method in methods:
                estimate, snr = seasquirt_identification_run(method, noise, seed, iterations)
                rows["noise_std [ft]"].append(noise)
                rows["snr"].append(snr)
                rows["seed"].append(seed)
                rows["method"].append(method)
                for key, value in zip(("b1", "a1", "a2", "b2", "c [lbf]"), estimate):
                    rows[key].append(value)
                rows["error_norm"].append(float(np.linalg.norm(estimate - truth)))
    return rows


def _seasquirt_error_table(rows: dict, noise_levels, methods):
    """Means over the seeds: ``({method: error norm per noise level}, {method: |a2 error|},
    mean SNR per noise level)``."""
    method_column = np.array(rows["method"])
    noise_column = np.array(rows["noise_std [ft]"])
    table, a2_error, snrs = {}, {}, []
    for noise in noise_levels:
        mask = noise_column == noise
        snrs.append(float(np.mean(np.array(rows["snr"])[mask])))
    for method in methods:
        table[method] = [float(np.mean(np.array(rows["error_norm"])[
            (method_column == method) & (noise_column == noise)])) for noise in noise_levels]
        a2_error[method] = float(np.mean(np.abs(np.array(rows["a2"])[method_column == method]
                                                - DEPTH_IDENTIFIED.a2)))
    return table, a2_error, snrs


def _seasquirt_claims(table: dict, a2_error: dict, snrs: list, methods) -> list:
    """Section 4.1's two claims on the identification methods, judged on the error table."""
    levels = len(snrs)
    others = ("rls", "nlms", "oem")
    best = ["ekf" if table["ekf"][i] <= min(table[m][i] for m in others) else "other"
            for i in range(levels)]
    best_r100 = sum(table["ekf_r100"][i] <= min(table[m][i] for m in others)
                    for i in range(levels))
    values = {f"{m}_low": table[m][0] for m in methods}
    values.update({f"{m}_high": table[m][-1] for m in methods})
    values.update({f"{m}_a2": a2_error[m] for m in methods})
    values["snr_low"], values["snr_high"] = snrs[0], snrs[-1]
    values["kf_best_count"] = best.count("ekf")
    values["kf100_best_count"] = best_r100
    values["count"] = levels
    return [
        Claim("the extended Kalman Filter performs better than the other methods for all "
              "signal-to-noise ratios", "Section 4.1, Fig. 4.2",
              "mean error norm at SNR {snr_low:.1f}: KF {ekf_low:.3f}, RLS {rls_low:.3f}, NLMS "
              "{nlms_low:.3f}, OEM {oem_low:.3f}, KF with R = 100 {ekf_r100_low:.3f}; at SNR "
              "{snr_high:.0f}: KF {ekf_high:.3f}, RLS {rls_high:.3f}, NLMS {nlms_high:.3f}, OEM "
              "{oem_high:.3f}, KF R = 100 {ekf_r100_high:.3f}; KF (thesis weights) best at "
              "{kf_best_count:.0f} of {count:.0f} noise levels, KF with R = 100 at "
              "{kf100_best_count:.0f}",
              "yes" if best.count("ekf") == len(best) else (
                  "partly" if best.count("ekf") >= len(best) / 2 else "no"),
              "Pole-placement feedback (poles .7, .8) on the true states with the true model "
              "gives every run the same thrust signal; estimator parameters are the FMU defaults, gating, FBI and "
              "excitation off, all methods start from (0, .5, 0, 0, 0). With the thesis's Q (.01, 1, "
              ".5, .1, 1 on the parameters) and R = 10, adapting without pause for 4000 "
              "samples, the EKF's parameters random-walk onto their projection bounds once "
              "the noise std reaches about 0.1 ft (it does so even from the true values); "
              "R = 100 keeps it stable. The thesis never adapted that long without Table 5.1 "
              "gating, which may be why it did not see this.", values),
        Claim("Both NLMS and OEM did not perform well because they were unable to correctly "
              "identify the drag term, a2", "Section 4.1",
              "mean |a2 error| over all runs: KF {ekf_a2:.3f}, RLS {rls_a2:.3f}, NLMS "
              "{nlms_a2:.3f}, OEM {oem_a2:.3f} s/ft (true a2 = -0.2)",
              "yes" if min(a2_error["nlms"], a2_error["oem"]) > max(a2_error["ekf"],
                                                                   a2_error["rls"]) else "partly",
              "NLMS and OEM do misidentify a2 (compare RLS). The KF's mean is dominated by the "
              "noise levels where it diverged onto the a2 bound (-2, see above); at low noise "
              "its a2 is the closest of all.", values),
    ]
