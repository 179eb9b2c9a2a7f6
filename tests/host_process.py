"""A co-simulation host's run in a child process, so that a host that aborts fails one test.

libcosim's C++ ends its process (``std::terminate``) when an FMU fails inside
it, and Ecos runs its FMUs in the calling process too: run there, a failing FMU
would end the whole test session. :func:`run_host` runs
:func:`seasquirt.ssp.run_libcosim` or :func:`seasquirt.ecos.run_ecos` in a fresh
interpreter and fails the calling test with the child's stderr when it does not
finish.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

__all__ = ["HOSTS_EXTRA", "run_host"]

HOSTS_EXTRA = "pip install 'seasquirt-fmi[hosts]'"
HOST_MODULES = {"libcosim": "libcosimpy", "ecos": "ecospy"}

SCRIPT = """
import sys
import numpy as np
from seasquirt.ecos import run_ecos
from seasquirt.ssp import run_libcosim
host, config, stop, out, variables = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4], \\
    sys.argv[5:]
time, values = (run_libcosim if host == "libcosim" else run_ecos)(config, stop, variables)
np.savez(out, **{"time": time}, **{f"value:{k}": v for k, v in values.items()})
"""


def run_host(host: str, config, stop_time: float, variables: list, *, out: Path,
             timeout: float = 600.0, temp_dir: Path | None = None):
    """``(time, values)`` of the host's run of ``config``, as :func:`seasquirt.ssp.run_libcosim`.

    Parameters
    ----------
    host : "libcosim" or "ecos"
    config : path
        The .ssp (either host) or an OSP-IS directory or file (libcosim).
    stop_time : float
        [s]
    variables : list of "component.variable"
    out : Path
        The .npz file the child writes its results into.
    timeout : float
        [s] for the child.
    temp_dir : Path, optional
        The child's TMPDIR (default: this process's).

    Skips when the host's package is not installed (it is in the hosts extra).
    """
    module = HOST_MODULES[host]
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{host} ({module}) is in the hosts extra: {HOSTS_EXTRA}")
    env = None if temp_dir is None else {**os.environ, "TMPDIR": str(temp_dir)}
    done = subprocess.run([sys.executable, "-c", SCRIPT, host, str(config), repr(stop_time),
                           str(out), *variables], capture_output=True, text=True,
                          timeout=timeout, env=env)
    assert done.returncode == 0, (f"{host} run of {config} failed (exit {done.returncode}):\n"
                                  f"{done.stderr[-3000:]}")
    with np.load(out) as data:
        return data["time"], {k: data[f"value:{k}"] for k in variables}
