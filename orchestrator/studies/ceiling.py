"""The learning study's ceiling: fixed, fitted parameters with the vertical thruster calibrated.

A campaign spec with ``ceiling = true`` runs every vehicle twice:

1. **Identification**: the run's scenario with the vertical thruster calibrated
   (``plant.vertical_forward_setpoint_error = 0``) and the adaptive loop as the
   scenario has it.
2. **Fixed**: the same vehicle, seed and calibrated thruster, with the depth
   estimator started at the reduced-model parameters fitted to the first run and
   adaptation off (:data:`FIXED_ESTIMATOR`): the loop the adaptive one would be
   if it had learned this vehicle perfectly. Its metrics are the campaign row.

The fit (:func:`fit_ceiling`) is :func:`seasquirt_fmus.plant.reduced_fit.fit_reduced_model`
on the true depth, depth rate and the thrust held over each sample, over
t >= 100 s: u(N), the command held over [N T, (N+1) T), is the plant's
``thrust_vertical_held`` recorded at row N+1 (with the thruster calibrated it
is the delivered thrust up to saturation). c is not the fit's intercept: with a1
near 1 an intercept c off by 0.01 lbf already gives a 0.05 ft steady error.
It is minus the mean held thrust over quiet holds, the samples whose true
|depth rate| < 0.01 ft/s with no depth command change within the previous
20 s, where u + c = 0 holds on average by eq. 2.2.2 (the intercept is the
fallback when there is no quiet sample). The mean, not the median: the
adaptive loop dithers between a few thrust levels during a hold, and the
median picks one of them. Measured on vehicle 0 of the learning specs: c from
the median 0.108 lbf, from the mean 0.130, the intercept 0.140; the fixed run's
mean steady error 0.127, 0.007 and 0.064 ft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..scenario import Component, Scenario

__all__ = ["CeilingFit", "fit_ceiling", "fit_ceiling_result", "calibrated", "fixed_at",
           "run_ceiling", "FIXED_ESTIMATOR", "CALIBRATED_PLANT", "FIT_COLUMNS"]

FIT_START = 100.0  # [s] the fit uses t >= this
QUIET_RATE = 0.01  # [ft/s] a quiet hold: true |depth rate| below this ...
QUIET_HOLD = 20.0  # [s] ... and no depth command change within this long before
PLANT = "plant"
ESTIMATOR = "estimator_depth"
CALIBRATED_PLANT = {"vertical_forward_setpoint_error": 0.0}  # [lbf]
# Adaptation off: no parameter process noise or initial uncertainty, no fast
# buoyancy identification, no excitation, the thrust map fixed (at 0: calibrated).
FIXED_ESTIMATOR = {"q_b1": 0.0, "q_a1": 0.0, "q_a2": 0.0, "q_b2": 0.0, "q_c": 0.0,
                   "p0_scale": 1e-12, "fbi_enable": False, "excitation_enable": False,
                   "q_forward_error": 0.0,
                   "pitch_speed": 0.0}  # the fit is of eq. 2.2.2 alone: no pitch term
# Extra per-run columns of a ceiling campaign: the fit, and how the identification
# run itself (thruster calibrated, adaptive loop) did on the late depth steps.
IDENTIFICATION_COLUMNS = ("identification.depth.late_steps",
                          "identification.depth.late_steps_in_spec",
                          "identification.depth.late_all_in_spec")
FIT_COLUMNS = ("fit.b1", "fit.a1", "fit.a2", "fit.b2", "fit.c", "fit.c_intercept",
               "fit.quiet_samples") + IDENTIFICATION_COLUMNS


@dataclass(frozen=True)
class CeilingFit:
    """Reduced-model parameters of one vehicle for the fixed run.

    Attributes
    ----------
    b1, a1, a2, b2 : float
        Least-squares fit of eq. 2.2.2 (units of the depth channel).
    c : float
        [lbf] Minus the mean held thrust over quiet holds.
    c_intercept : float
        [lbf] The fit's own c (intercept / b2), for comparison.
    quiet_samples : int
        Number of quiet-hold samples c comes from (0: c is the intercept).
    """

    b1: float
    a1: float
    a2: float
    b2: float
    c: float
    c_intercept: float
    quiet_samples: int

    def columns(self) -> dict:
        """The :data:`FIT_COLUMNS` of this fit."""
        return {f"fit.{name}": getattr(self, name) for name in
                ("b1", "a1", "a2", "b2", "c", "c_intercept", "quiet_samples")}


def fit_ceiling(time, depth, depth_rate, held, command, fit_start=FIT_START,
                quiet_rate=QUIET_RATE, quiet_hold=QUIET_HOLD) -> CeilingFit:
    """Fit the reduced depth model and the hold bias c to one identification run.

    Parameters
    ----------
    time : array_like
        [s] Row times, uniformly spaced by the sample time T.
    depth, depth_rate : array_like
        True depth [ft] and depth rate [ft/s] at each row.
    held : array_like
        [lbf] The plant's ``thrust_vertical_held`` at each row: the command held
        over the step that ended at that row, so u(N) = ``held[N + 1]``.
    command : array_like
        [ft] The mission's depth command at each row.
    fit_start : float
        [s] Rows before this are not used.
    quiet_rate, quiet_hold : float
        A row N is a quiet hold if ``|depth_rate[N]| < quiet_rate`` and the
        command did not change in ``[time[N] - quiet_hold, time[N]]``.

    Returns
    -------
    CeilingFit
        The fit, with c from the quiet holds.
    """
    from seasquirt_fmus.plant.reduced_fit import fit_reduced_model

    time = np.asarray(time, dtype=float)
    depth, rate = np.asarray(depth, dtype=float), np.asarray(depth_rate, dtype=float)
    held, command = np.asarray(held, dtype=float), np.asarray(command, dtype=float)
    sample_time = float(np.median(np.diff(time)))
    rows = np.flatnonzero(time[:-1] >= fit_start)  # N with u(N) = held[N + 1] recorded
    u = held[rows + 1]
    fit = fit_reduced_model(depth[rows], rate[rows], u, sample_time)
    changes = time[1:][np.diff(command) != 0.0]  # rows at which the command changed
    last_change = np.full(time.size, -math.inf)
    if changes.size:
        index = np.searchsorted(changes, time, side="right") - 1
        last_change = np.where(index >= 0, changes[np.clip(index, 0, None)], -math.inf)
    quiet = (np.abs(rate[rows]) < quiet_rate) & (time[rows] - last_change[rows] > quiet_hold)
    c = -float(np.mean(u[quiet])) if np.any(quiet) else float(fit.c)
    return CeilingFit(b1=float(fit.b1), a1=float(fit.a1), a2=float(fit.a2), b2=float(fit.b2),
                      c=c, c_intercept=float(fit.c), quiet_samples=int(np.count_nonzero(quiet)))


def fit_ceiling_result(result, fit_start=FIT_START) -> CeilingFit:
    """:func:`fit_ceiling` on a recorded run with the standard component names."""
    return fit_ceiling(result.time, result[f"{PLANT}.depth"], result[f"{PLANT}.depth_rate"],
                       result[f"{PLANT}.thrust_vertical_held"],
                       result["mission.depth_command"], fit_start)


def _with_parameters(scenario: Scenario, changes: dict) -> Scenario:
    """A copy of ``scenario`` with {component: {parameter: value}} applied."""
    components = {n: Component(c.name, c.fmu, dict(c.parameters))
                  for n, c in scenario.components.items()}
    for component, parameters in changes.items():
        components[component].parameters.update(parameters)
    return Scenario(scenario.name, scenario.description, scenario.experiment, components,
                    scenario.connections, scenario.order, scenario.record, scenario.source)


def calibrated(scenario: Scenario) -> Scenario:
    """``scenario`` with the vertical thruster calibrated (:data:`CALIBRATED_PLANT`)."""
    return _with_parameters(scenario, {PLANT: CALIBRATED_PLANT})


def fixed_at(scenario: Scenario, fit: CeilingFit) -> Scenario:
    """``scenario`` with the depth estimator started at ``fit`` and adaptation off."""
    initial = {f"{name}_initial": getattr(fit, name) for name in ("b1", "a1", "a2", "b2", "c")}
    return _with_parameters(scenario, {ESTIMATOR: {**FIXED_ESTIMATOR, **initial}})


def run_ceiling(scenario: Scenario, fmu_dir: Path | None = None):
    """Both passes of one vehicle: return (the fixed run's RunOutput, extra columns, error).

    The extra columns are :data:`FIT_COLUMNS`: the fit and the identification
    run's own late depth-step counts.

    The error is the identification run's or the fit's, or "" (then the fixed
    run's own error, if any, is in its RunOutput).
    """
    from ..run import run_scenario

    from ..metrics import learning_metrics

    identification = run_scenario(calibrated(scenario), out_dir=None, fmu_dir=fmu_dir,
                                  plot=False)
    if identification.error:
        return identification, {}, f"identification run: {identification.error}"
    learned = learning_metrics(identification.result)
    columns = {c: learned[c.split(".", 1)[1]] for c in IDENTIFICATION_COLUMNS}
    try:
        fit = fit_ceiling_result(identification.result)
    except (ValueError, KeyError, np.linalg.LinAlgError) as error:
        return identification, columns, f"fit: {error}"
    output = run_scenario(fixed_at(calibrated(scenario), fit), out_dir=None, fmu_dir=fmu_dir,
                          plot=False)
    return output, {**fit.columns(), **columns}, ""
