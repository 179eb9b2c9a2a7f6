"""The FMI 3.0 twin of a built FMI 2.0 FMU: same model name, code, slave class and binaries.

:func:`build_one_fmi3` makes ``<fmi3 dir>/<model_name>.fmu`` from
``<fmi2 dir>/<model_name>.fmu`` (built first by :func:`seasquirt.build.build_one`):
the FMU's vendored package, pythonfmu and the interpreter record come over
unchanged; the FMI 2.0 loader and runtime move to ``binaries/x86_64-linux/``
(the loader as ``seasquirt_fmi2.so``) beside the FMI 3.0 binary
(``fmus/runtime/fmi3_runtime.c``, named after the modelIdentifier), which
forwards every fmi3 call to them; the modelDescription and the variable table
the binary reads are written by the vendored ``common/fmi3.py`` from an instance
of the slave class, so they come from the same declarations as the FMI 2.0 ones.

Where: :func:`fmi3_dir` of the FMI 2.0 folder, ``build/fmus`` -> ``build/fmus3``.
"""

from __future__ import annotations

import functools
import importlib
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path

from .fmu_runtime import FMI2_ENTRY_FILE, RUNTIME_FILE, fmi3_runtime

__all__ = ["fmi3_dir", "build_one_fmi3", "Fmi3BuildError", "PLATFORM"]

PLATFORM = "x86_64-linux"  # FMI 3.0's name for FMI 2.0's linux64
_VARIABLE_TABLE = "resources/seasquirt_fmi3.txt"  # common/fmi3.py VARIABLE_TABLE


class Fmi3BuildError(RuntimeError):
    """The FMI 3.0 FMU could not be made; the message says why and what to do."""


def fmi3_dir(fmu_dir: Path) -> Path:
    """The FMI 3.0 folder beside an FMI 2.0 one: ``build/fmus`` -> ``build/fmus3``."""
    fmu_dir = Path(fmu_dir)
    return fmu_dir.with_name(fmu_dir.name + "3")


def build_one_fmi3(spec, fmi2_fmu: Path, dest_dir: Path, *, force: bool = False) -> Path | None:
    """Build ``dest_dir/<model_name>.fmu`` (FMI 3.0) from the FMI 2.0 FMU ``fmi2_fmu``.

    Returns None, having said why on stderr (once per folder), where the FMI 3.0
    binary cannot be compiled: it forwards to seasquirt's FMI 2.0 runtime, so
    none exists where the FMI 2.0 FMUs fall back to pythonfmu's binary.

    Parameters
    ----------
    spec : seasquirt.build.FmuSpec
    fmi2_fmu : Path
        The FMI 2.0 FMU of ``spec``, built with seasquirt's runtime.
    dest_dir : Path
    force : bool
        Rebuild even when the stamp says it is up to date.

    Raises
    ------
    Fmi3BuildError
        When ``fmi2_fmu`` carries pythonfmu's binary although the runtime compiles.
    """
    dest_dir = Path(dest_dir)
    binary = fmi3_runtime(dest_dir)
    if binary.binary is None:
        _say_once(f"seasquirt build: no FMI 3.0 FMUs in {dest_dir} ({binary.reason})")
        return None
    dest_dir.mkdir(parents=True, exist_ok=True)
    fmu_path = dest_dir / f"{spec.model_name}.fmu"
    stamp = dest_dir / f"{spec.model_name}.hash"
    fmi2_stamp = Path(fmi2_fmu).with_suffix(".hash")
    built = f"{fmi2_stamp.read_text() if fmi2_stamp.exists() else '?'} {binary.identity}"
    if not force and fmu_path.exists() and stamp.exists() and stamp.read_text() == built:
        return fmu_path
    partial = dest_dir / f".{spec.model_name}.partial.fmu"
    with tempfile.TemporaryDirectory(prefix=f"fmi3_{spec.model_name}_") as tmp:
        with zipfile.ZipFile(fmi2_fmu) as old:
            old.extractall(tmp)
            names = old.namelist()
        description, table = _describe(spec, Path(tmp) / "resources")
        linux64 = "binaries/linux64"
        if f"{linux64}/{RUNTIME_FILE}" not in names:
            raise Fmi3BuildError(f"{fmi2_fmu} has pythonfmu's binary, not seasquirt's runtime, "
                                 f"which the FMI 3.0 binary forwards to: rebuild it with a C "
                                 f"compiler and the Python headers")
        entry = f"resources/{spec.package_name()}_entry.py"  # pythonfmu's, unused here
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as new:
            for name in names:
                if name.startswith(("resources/", "documentation/")) and name != entry:
                    new.write(Path(tmp) / name, arcname=name)
            new.write(Path(tmp) / linux64 / f"{spec.model_name}.so",
                      arcname=f"binaries/{PLATFORM}/{FMI2_ENTRY_FILE}")
            new.write(Path(tmp) / linux64 / RUNTIME_FILE,
                      arcname=f"binaries/{PLATFORM}/{RUNTIME_FILE}")
            new.write(binary.binary, arcname=f"binaries/{PLATFORM}/{spec.model_name}.so")
            new.writestr("modelDescription.xml", description)
            new.writestr(_VARIABLE_TABLE, table)
    partial.replace(fmu_path)
    stamp.write_text(built)
    return fmu_path


@functools.lru_cache(maxsize=None)
def _say_once(message: str) -> None:
    print(message, file=sys.stderr)


def _describe(spec, resources: Path) -> tuple:
    """(modelDescription.xml bytes, variable table text) from the FMU's own vendored code.

    The package is imported from ``resources`` under its unique name and
    removed from ``sys.modules`` again, before and after: an earlier import in
    this process (pythonfmu's builder) may point at a staging folder since
    deleted.
    """
    package = spec.package_name()
    _forget(package)
    sys.path.insert(0, str(resources))
    try:
        slave_class = importlib.import_module(f"{package}._fmu").SLAVE
        fmi3 = importlib.import_module(f"{package}.common.fmi3")
        slave = slave_class(instance_name="modelDescription", resources=str(resources))
        token = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL,
                                     f"seasquirt:{spec.model_name}:{package}")) + "}"
        description = fmi3.model_description(slave, model_name=spec.model_name,
                                             instantiation_token=token,
                                             step_size=slave.default_step_size)
        return description, fmi3.variable_table(slave)
    finally:
        sys.path.remove(str(resources))
        _forget(package)


def _forget(package: str) -> None:
    for name in [n for n in sys.modules if n == package or n.startswith(package + ".")]:
        del sys.modules[name]

