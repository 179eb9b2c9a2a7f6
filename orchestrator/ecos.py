"""Ecos (ecospy) runs of an exported .ssp, as :func:`seasquirt.ssp.run_libcosim` does.

Measured with ecospy 0.7.2 (docs/hosts.md, "Ecos"): it applies the component
parameter sets of the name it is given, and it unpacks every .ssp into
TMPDIR/ecos_ssp_<uuid>, which it leaves behind; :func:`run_ecos` gives it a
temporary folder of its own.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import zipfile
from pathlib import Path
from xml.etree.ElementTree import fromstring

import numpy as np

from .ssp import base_step_size

__all__ = ["load_ecospy", "run_ecos"]


def load_ecospy():
    """Import ecospy, first loading the TBB library its binary needs from this environment.

    ecospy's libecosc.so needs libtbb.so.12, which the ``tbb`` wheel installs in
    ``<prefix>/lib``: outside the loader's search path unless LD_LIBRARY_PATH
    names it. Loading it globally first lets the dependency resolve without that.
    """
    import ctypes
    import sys

    for prefix in (sys.prefix, sys.base_prefix):
        tbb = Path(prefix) / "lib" / "libtbb.so.12"
        if tbb.exists():
            ctypes.CDLL(str(tbb), mode=ctypes.RTLD_GLOBAL)
            break
    import ecospy
    return ecospy


def run_ecos(ssp: Path, stop_time: float, variables: list, step_size: float | None = None,
             parameter_set: str | None = None, log_level: str = "warn"):
    """Run an .ssp in Ecos (ecospy) in this process, as :func:`seasquirt.ssp.run_libcosim` does.

    ``parameter_set`` defaults to the SSP's system name (the scenario's name),
    which every component's parameter set carries
    (:func:`seasquirt.ssp.parameter_set_name`); Ecos applies only the sets of the
    name it is given. Returns ``(time, values)`` with the same meaning as
    ``run_libcosim``'s.
    """
    ecospy = load_ecospy()
    ssp = Path(ssp)
    if parameter_set is None:
        with zipfile.ZipFile(ssp) as archive:
            root = fromstring(archive.read("SystemStructure.ssd"))
        parameter_set = root.get("name")
    ecospy.EcosLib.set_log_level(log_level)
    base = base_step_size(ssp, step_size)
    with _host_temp_dir():
        return _step_ecos(ecospy, ssp, base, stop_time, variables, parameter_set)


@contextlib.contextmanager
def _host_temp_dir():
    """A temporary folder that TMPDIR names while Ecos runs, removed afterwards.

    Ecos 0.7.2 unpacks an .ssp into TMPDIR/ecos_ssp_<uuid> and leaves it there
    (a few MB per run); pointing TMPDIR at a folder of ours removes it. TMPDIR is
    this process's, so it is restored at once."""
    previous = os.environ.get("TMPDIR")
    with tempfile.TemporaryDirectory(prefix="seasquirt-ecos-") as folder:
        os.environ["TMPDIR"] = folder
        try:
            yield Path(folder)
        finally:
            if previous is None:
                os.environ.pop("TMPDIR", None)
            else:
                os.environ["TMPDIR"] = previous


def _step_ecos(ecospy, ssp, base, stop_time, variables, parameter_set):
    simulation = ecospy.EcosSimulation(ssp_path=str(ssp), step_size=base)
    try:
        if not simulation.init(parameter_set=parameter_set):
            raise RuntimeError(f"Ecos: init failed: {ecospy.EcosLib.get_last_error()}")
        steps = int(round(stop_time / base))
        time = np.arange(1, steps + 1) * base
        identifiers = {key: "::".join(key.split(".", 1)) for key in variables}
        values = {key: np.zeros(steps) for key in variables}
        for n in range(steps):
            simulation.step()
            for key, identifier in identifiers.items():
                values[key][n] = simulation.get_real(identifier)
        simulation.terminate()
    finally:
        simulation.free()
    return time, values
