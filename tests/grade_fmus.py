"""Two depth controllers for the grade's and the run time limit's tests, built with stock pythonfmu.

Both declare the inputs the ``autonomous`` wiring feeds explicitly or that its
law would read (``state_estimate``, ``measurement``), a ``control`` output, and
no ``channel``; ``control`` is the parameter ``thrust`` [lbf] whatever they read.

* :func:`build_zero_thrust`: ``thrust`` 0 lbf: the floor of the grade (a
  vehicle with positive net buoyancy floats up; no depth step can meet the spec);
* :func:`build_hanging`: the same, but the doStep at t >= ``hang_after`` [s]
  (default :data:`HANG_AFTER`) never returns: a loop of sleeps, as a controller
  stuck in a blocking call would be. ``hang_after`` < 0 never hangs.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from tests.own_fmus import HANG_AFTER, pythonfmu_build

__all__ = ["HANG_AFTER", "build_zero_thrust", "build_hanging"]

_SOURCE = textwrap.dedent('''\
    """A depth controller that commands a constant thrust (and may hang): a test FMU."""

    import time

    from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real


    class {name}(Fmi2Slave):
        description = "control = thrust [lbf]; the doStep at t >= hang_after never returns"

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.state_estimate = 0.0
            self.measurement = 0.0
            self.thrust = 0.0  # [lbf]
            self.hang_after = {hang_after!r}  # [s]; < 0: never
            self.control = 0.0
            for name in ("state_estimate", "measurement"):
                self.register_variable(Real(name, causality=Fmi2Causality.input))
            for name in ("thrust", "hang_after"):
                self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                            variability=Fmi2Variability.tunable))
            self.register_variable(Real("control", causality=Fmi2Causality.output,
                                        initial=Fmi2Initial.exact))

        def do_step(self, current_time, step_size):
            while 0.0 <= self.hang_after <= current_time + 1e-9:
                time.sleep(60.0)
            self.control = self.thrust
            return True
''')


def _build(directory, name: str, hang_after: float) -> Path:
    source_dir = Path(directory) / f"{name}_source"
    source_dir.mkdir(parents=True, exist_ok=True)
    script = source_dir / f"{name.lower()}.py"
    script.write_text(_SOURCE.format(name=name, hang_after=float(hang_after)))
    return pythonfmu_build(script, Path(directory) / f"{name}.fmu")


def build_zero_thrust(directory) -> Path:
    """``directory/ZeroThrust.fmu``: control = 0 lbf at every step."""
    return _build(directory, "ZeroThrust", -1.0)


def build_hanging(directory) -> Path:
    """``directory/HangingController.fmu``: its doStep at t >= hang_after never returns."""
    return _build(directory, "HangingController", HANG_AFTER)
