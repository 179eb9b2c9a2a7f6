"""What the tests share: the sample period, the test oracle of eq. 2.2.2, flying a scenario.

Each test states only what differs: the scenario, its stop time, its overrides.
The FMU-level helpers (fmpy's FMU2Slave, statuses, logs) are in tests/fmu_harness.py.
"""

from __future__ import annotations

import shutil
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from seasquirt.master import Master
from seasquirt.results import Recorder
from seasquirt.run import RunOutput, run_scenario
from seasquirt.scenario import Scenario, apply_overrides, load_scenario
from seasquirt_fmus.common.fmi import DEFAULT_STEP_SIZE

__all__ = ["T", "oracle_reduced_step", "scenario_of", "fly_output", "fly", "fly_master",
           "copy_built_fmus"]

# The product's value, not a copy: test_design pins it to the thesis's 0.2 s.
T = DEFAULT_STEP_SIZE  # [s] the sample period and communication step


def oracle_reduced_step(position: float, rate: float, forcing: float, *, b1: float, a1: float,
                        a2: float, b2: float, sample_time: float = T) -> tuple:
    """Eq. 2.2.2 as the tests' own plant: (d(N+1), w(N+1)) given the forcing f = u + c.

    Written apart from ``seasquirt_fmus.common.reduced_model`` on purpose: the
    tests that fly the estimator, the laws or the thrust lag against this plant
    check the product's model, so they must not run it. No drag-validity branch
    (the product's guard for |w| > a1 / |a2|): the test plants stay far inside it.

    Parameters
    ----------
    position, rate : float
        d(N) [ft] and w(N) [ft/s] (heading: [deg], [deg/s]).
    forcing : float
        f = u(N) + c [lbf], or whatever thrust the test's plant applies over the step.
    b1, a1, a2, b2 : float
        The model's parameters (see ``ReducedParameters``).
    sample_time : float
        T [s].

    Returns
    -------
    (position, rate) : tuple of float

    Examples
    --------
    >>> oracle_reduced_step(5.0, 0.0, 4.5, b1=0.002, a1=0.9, a2=-0.2, b2=0.02)
    (5.009, 0.09)
    """
    return (position + sample_time * rate + b1 * forcing,
            a1 * rate + a2 * rate * abs(rate) + b2 * forcing)


def scenario_of(scenario: str | Path | Scenario, *, stop_time: float | None = None,
                overrides: Mapping | list | tuple = (), **experiment) -> Scenario:
    """A scenario by name, path or object, with its stop time, overrides and experiment changes.

    ``overrides`` are ``component.parameter=value`` strings, as the CLI's ``--set``
    takes them, or a mapping ``{"component.parameter": value}``; ``experiment``
    are the fields of :class:`seasquirt.scenario.Experiment` to change (``seed``,
    ``mode``, ``communication_step``).
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(str(scenario))
    if isinstance(overrides, Mapping):
        overrides = [f"{target}={value}" for target, value in overrides.items()]
    if overrides:
        scenario = apply_overrides(scenario, list(overrides))
    if stop_time is not None:
        experiment["stop_time"] = stop_time
    return scenario.with_experiment(**experiment) if experiment else scenario


def fly_output(scenario: str | Path | Scenario, *, stop_time: float | None = None,
               overrides: Mapping | list | tuple = (), fmu_dir: Path | None = None,
               finite: bool = False, **experiment) -> RunOutput:
    """Run a scenario in memory (see :func:`scenario_of`); fail the test if an FMU failed.

    ``finite`` also fails it on any non-finite recorded output. ``fmu_dir`` None is
    build/fmus.
    """
    flown = scenario_of(scenario, stop_time=stop_time, overrides=overrides, **experiment)
    output = run_scenario(flown, fmu_dir=None if fmu_dir is None else Path(fmu_dir), plot=False)
    assert output.error is None, f"{flown.name}: {output.error}"
    if finite:
        assert np.isfinite(output.result.data).all(), \
            f"{flown.name}: a recorded output is not finite"
    return output


def fly(scenario: str | Path | Scenario, **options):
    """The recorded result of :func:`fly_output` (same keyword arguments)."""
    return fly_output(scenario, **options).result


def fly_master(scenario: Scenario) -> tuple:
    """Fly a scenario object through :class:`seasquirt.master.Master` alone: (Result, log).

    For the tests of the master and of FMUs under it, without run_scenario's
    summary, checkpoints and error capture: an FMU error raises.
    """
    with Master(scenario) as master:
        master.initialize()
        recorder = Recorder(master)
        master.run(recorder)
        return recorder.result(), list(master.log)


def copy_built_fmus(built_fmus: dict, folder: Path) -> Path:
    """Copy the built FMUs into ``folder`` and return it.

    A module flies a private copy when another session may rebuild build/fmus
    meanwhile (and a checkpoint rightly refuses to resume into another build).
    """
    for path in built_fmus.values():
        shutil.copy2(path, Path(folder) / Path(path).name)
    return Path(folder)
