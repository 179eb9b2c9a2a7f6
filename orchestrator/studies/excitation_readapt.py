"""excitation-readapt (Section 6.2.2, Figs. 6.11, 6.12): re-adaptation with added excitation.

The autonomous run's final estimates start a constant-depth run whose depth estimates are
corrupted at t2 = 150 s (estimator parameters ``corruption_time``,
``corruption_estimates``); the study times the supervisor's events t1, t3, t4, t5 of
Fig. 6.12 and compares the tracking before the corruption and at the end.
"""

from __future__ import annotations

import math

import numpy as np

from .common import Claim, ClaimSpec, StudyReport, run, schedule_text, segment, variant, \
    write_columns
from .in_water import PARAMETERS, autonomous_scenario, channel_figure, estimates_figure, \
    fbi_times

__all__ = ["CORRUPTED", "CLAIMS", "estimator_has_parameter", "simulate", "measure", "draw",
           "excitation_readapt"]

CORRUPTED = (0.0, 0.5, 0.0, 0.01, -1.0)  # Section 6.2.2: b1, a1, a2, b2, c at 150 s
HEADING_CHANGES = (60.0, 110.0, 200.0, 260.0)  # [s] of the schedule below
TITLE = "Re-adaptation with added excitation (Figs. 6.11, 6.12)"
SUMMARY = ("Good initial estimates (the autonomous run's final ones), constant 5 ft depth "
           "command at 2 ft/s with heading changes; the depth estimates are set to (0, .5, 0, "
           ".01, -1) at 150 s (estimator parameters corruption_time, corruption_estimates).")


def estimator_has_parameter(name, fmu_dir=None) -> bool:
    """Whether the built SeaSquirtEstimator FMU declares parameter ``name``."""
    from fmpy import read_model_description

    from ..master import resolve_fmu

    description = read_model_description(str(resolve_fmu("SeaSquirtEstimator", fmu_dir)))
    return any(v.name == name for v in description.modelVariables)


def simulate(context, stop, corrupted_at):
    """The learning run, then the run corrupted at ``corrupted_at`` [s] until ``stop``."""
    learn = run(autonomous_scenario(context.sized(None, 40.0)), context, "learning")
    good = {f"{p}_initial": float(learn[f"estimator_depth.{p}"][-1]) for p in PARAMETERS}
    good_heading = {f"{p}_initial": float(learn[f"estimator_heading.{p}"][-1])
                    for p in PARAMETERS}
    schedule = schedule_text([(0, 5, 0, 1.68), (60, 5, 30, 1.68), (110, 5, 0, 1.68),
                              (200, 5, -30, 1.68), (260, 5, 0, 1.68)])
    corruption = " ".join(f"{v:g}" for v in CORRUPTED)
    scenario = variant(autonomous_scenario(), "excitation-readapt", stop_time=stop,
                       parameters={"mission": {"schedule": schedule},
                                   "plant": {"initial_speed": 2.0},
                                   "estimator_depth": {**good, "corruption_time": corrupted_at,
                                                       "corruption_estimates": corruption},
                                   "estimator_heading": good_heading})
    return run(scenario, context, "run")


def _first(times, mask):
    return float(times[np.flatnonzero(mask)[0]]) if np.any(mask) else math.nan


def measure(result, stop, corrupted_at) -> dict:
    """The event times t1, t3, t4, t5 [s], c around the corruption and the tracking error."""
    time = result.time
    adapting = result["estimator_depth.adapting"] > 0.5
    exciting = result["estimator_depth.exciting"] > 0.5
    after = time >= corrupted_at
    t_off = _first(time, ~adapting & (time < corrupted_at))
    t3 = _first(time, exciting & after)
    fbi = [t for t in fbi_times(result) if t > corrupted_at]
    t4 = fbi[0] if fbi else math.nan
    t5 = _first(time, after & (time > (t3 if math.isfinite(t3) else stop)) & ~exciting
                & ~adapting)
    depth_error = result["plant.depth"] - result["mission.depth_command"]
    before = segment(time, corrupted_at - 50.0, corrupted_at)
    late = segment(time, stop - 40.0, stop)
    c = result["estimator_depth.c"]
    return dict(t1=t_off, t3=t3, delay=t3 - corrupted_at, t4=t4, t5=t5,
                c_after_fbi=float(c[np.searchsorted(time, t4)]) if math.isfinite(t4)
                else math.nan,
                c_before=float(c[np.searchsorted(time, corrupted_at - 1.0)]),
                err_before=float(np.std(depth_error[before])),
                err_late=float(np.std(depth_error[late])))


def draw(context, result, values, corrupted_at) -> None:
    """Fig. 6.11 (depth) and Figs. 6.12a, b (the depth estimates with the events marked)."""
    channel_figure(context, "fig6-11", result, "depth",
                   "Fig. 6.11: depth control with parameter change at 150 s (dashes: heading "
                   "changes)", marks=HEADING_CHANGES)
    estimates_figure(context, "fig6-12", result, "estimator_depth",
                     "Figs. 6.12a, 6.12b: depth estimates (t2 = 150 s corruption)",
                     marks=(("t1", values["t1"]), ("t2", corrupted_at), ("t3", values["t3"]),
                            ("t4", values["t4"]), ("t5", values["t5"])))


# -- the claims: wording, verdict and explanation from the measured values -----------------
# The verdicts and explanations also see two facts that are not claim values:
# ``corrupted_at`` (t2 [s]) and ``c_final`` (the depth c at the end [lbf]).
def _fbi_verdict(v):
    if not math.isfinite(v["t4"]):
        return "no"
    return "yes" if abs(v["c_after_fbi"] - v["c_before"]) < 0.3 else "partly"


CLAIMS = (
    ClaimSpec(
        "adaptation was turned off (flat region) at time t1 (i.e. 20 seconds after the last "
        "command change)", "Section 6.2.2, Fig. 6.12",
        "adaptation first off at {t1:.1f} s",
        lambda v: "yes" if math.isfinite(v["t1"]) else "no"),
    ClaimSpec(
        "As was desired the controller correctly added excitation to the depth command to "
        "allow adaptation when it was necessary ... The time delay between when the parameter "
        "estimates were changed and when the excitation was added is due to the fact that the "
        "residual average was used", "Section 6.2.2, Fig. 6.11",
        "estimates corrupted at 150 s; excitation on at {t3:.1f} s (delay {delay:.1f} s)",
        lambda v: "yes" if math.isfinite(v["t3"]) and v["t3"] > v["corrupted_at"] + 0.2
        else "no"),
    ClaimSpec(
        "the fast buoyancy identification re-adjusts the buoyancy estimate, c, to nearly the "
        "correct value at time t4", "Section 6.2.2, Fig. 6.12a",
        lambda v: ("FBI after the corruption at {t4:.1f} s: c -> {c_after_fbi:.2f} lbf (before "
                   "the corruption {c_before:.2f} lbf)") if math.isfinite(v["t4"]) else
        "no FBI correction after the corruption (before it c was {c_before:.2f} lbf)",
        _fbi_verdict,
        lambda v: "" if math.isfinite(v["t4"]) else
        "No FBI correction fires after the corruption in this run: the excitation keeps the "
        "reference moving, and a quiet 16 s window with a constant reference is needed. The "
        "EKF brings c back by itself (final c {:.2f} lbf).".format(v["c_final"])),
    ClaimSpec(
        "At time t5 the parameter estimates had converged sufficiently ... and adaptation and "
        "excitation was stopped ... the tracking performance ... after t5 [is] approximately "
        "the same as it was before the parameter estimates were changed",
        "Section 6.2.2, Figs. 6.11, 6.12",
        "excitation and adaptation off at {t5:.1f} s; depth error std 100-150 s "
        "{err_before:.3f} ft, last 40 s {err_late:.3f} ft",
        lambda v: "yes" if math.isfinite(v["t5"]) and v["err_late"] < 2 * v["err_before"] + 0.02
        else "partly"),
)


def _not_run(context) -> StudyReport:
    claim = Claim("the controller correctly added excitation to the depth command to allow "
                  "adaptation when it was necessary", "Section 6.2.2, Figs. 6.11, 6.12",
                  "not run", "not run",
                  "The built SeaSquirtEstimator has no corruption_time parameter yet (being "
                  "added by the estimator's owner); rebuild the FMUs and re-run.")
    return StudyReport("excitation-readapt", TITLE, "Not run.", [claim], context.figures,
                       context.data)


def excitation_readapt(context) -> StudyReport:
    if not estimator_has_parameter("corruption_time", context.fmu_dir):
        return _not_run(context)
    stop = context.sized(340.0, 50.0)
    corrupted_at = context.sized(150.0, 25.0)  # [s] t2
    result = simulate(context, stop, corrupted_at)
    values = measure(result, stop, corrupted_at)
    write_columns(context.csv_path("events"),
                  {"event": ["t1", "t3", "t4", "t5"],
                   "time [s]": [values["t1"], values["t3"], values["t4"], values["t5"]]})
    draw(context, result, values, corrupted_at)
    facts = {"corrupted_at": corrupted_at, "c_final": float(result["estimator_depth.c"][-1])}
    return StudyReport("excitation-readapt", TITLE, SUMMARY,
                       [claim.evaluate(values, facts) for claim in CLAIMS], context.figures,
                       context.data)
