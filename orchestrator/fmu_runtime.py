"""The linux64 binary inside every FMU: seasquirt's FMI runtime, compiled here, or pythonfmu's.

fmus/runtime/fmi2_runtime.c returns the FMI statuses as the standard defines
them; where it cannot be compiled (no compiler, no Python headers, not Linux)
the FMUs keep pythonfmu's own binary, which reports errors as fmi2Fatal or
fmi2Discard. :mod:`seasquirt.build` asks :func:`runtime` once per build folder
and puts the binary into each FMU with :func:`replace_binary`. The same compiler
builds the C libraries an FMU loads itself (:func:`compile_library`: the plant's
compiled six-dof core).
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from dataclasses import dataclass
from pathlib import Path

import seasquirt_fmus

__all__ = ["RUNTIME_SOURCE", "RUNTIME_FLAGS", "LIBRARY_FLAGS", "Runtime", "CompiledLibrary",
           "runtime", "compile_library", "library_identity", "replace_binary"]

RUNTIME_SOURCE = Path(seasquirt_fmus.__file__).resolve().parent / "runtime" / "fmi2_runtime.c"
# Stable ABI, no libpython linked (the host's interpreter is used), never unloaded.
RUNTIME_FLAGS = ("-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wl,-z,nodelete")
# A plain C library an FMU loads itself (ctypes), before the module's own flags.
LIBRARY_FLAGS = ("-shared", "-fPIC", "-fvisibility=hidden")


@dataclass(frozen=True)
class Runtime:
    """The linux64 binary that goes into the FMUs.

    ``kind`` is "seasquirt" (fmus/runtime/fmi2_runtime.c compiled here: FMI
    statuses as the standard defines them) or "pythonfmu" (pythonfmu's own
    binary, the fallback where the runtime cannot be compiled); ``reason``
    says why the fallback was taken.
    """

    kind: str
    binary: Path | None
    identity: str  # part of every FMU's content hash
    reason: str = ""


@functools.lru_cache(maxsize=None)
def runtime(cache_dir: Path) -> Runtime:
    """Compile the seasquirt runtime once per source version, or fall back.

    ``CC`` names the compiler (default ``cc``); ``SEASQUIRT_RUNTIME=pythonfmu``
    selects the fallback on purpose (for comparisons).
    """
    def fallback(reason):
        return Runtime("pythonfmu", None, "pythonfmu", reason)

    if os.environ.get("SEASQUIRT_RUNTIME", "seasquirt") == "pythonfmu":
        return fallback("SEASQUIRT_RUNTIME=pythonfmu")
    if not sys.platform.startswith("linux"):
        return fallback(f"the runtime is built on Linux only, not {sys.platform}")
    compiler, missing = _compiler()
    if compiler is None:
        return fallback(missing)
    include = Path(sysconfig.get_paths()["include"])
    if not (include / "Python.h").exists():
        return fallback(f"no Python.h in {include} (install the Python development headers)")
    source = RUNTIME_SOURCE.read_bytes()
    identity = hashlib.sha256(source + "|".join(RUNTIME_FLAGS).encode()).hexdigest()[:12]
    binary = Path(cache_dir) / ".runtime" / f"seasquirt-fmi2-{identity}.so"
    failure = _compile_once(binary, [compiler, *RUNTIME_FLAGS, f"-I{include}"],
                            source_file=RUNTIME_SOURCE)
    if failure:
        return fallback(failure)
    return Runtime("seasquirt", binary, f"seasquirt-{identity}")


def _compiler():
    """(path of ``$CC``, default ``cc``, "") or (None, why there is none)."""
    name = os.environ.get("CC", "cc")
    compiler = shutil.which(name)
    return (compiler, "") if compiler else (None, f"no C compiler {name!r} on PATH")


@dataclass(frozen=True)
class CompiledLibrary:
    """A C library compiled for an FMU: ``path`` None when it could not be (``reason``)."""

    path: Path | None
    identity: str  # part of the FMU's build stamp: the compiler, or "none"
    reason: str = ""


def library_identity() -> str:
    """What a C library built now would be built with: the compiler's path, or "none"."""
    return _compiler()[0] or "none"


def compile_library(source: str, name: str, cache_dir: Path, flags=()) -> CompiledLibrary:
    """Compile C ``source`` into ``cache_dir/.runtime/<name>-<hash>.so`` once per version.

    The compiler is the runtime's (``CC``, default ``cc``), the flags
    :data:`LIBRARY_FLAGS` then ``flags``, linked with libm. Without a compiler,
    or when it fails, ``path`` is None and ``reason`` says why.
    """
    compiler, missing = _compiler()
    if compiler is None:
        return CompiledLibrary(None, "none", missing)
    if not sys.platform.startswith("linux"):
        return CompiledLibrary(None, "none", f"compiled on Linux only, not {sys.platform}")
    command = [compiler, *LIBRARY_FLAGS, *flags]
    digest = hashlib.sha256("|".join([source, *command]).encode()).hexdigest()[:12]
    library = Path(cache_dir) / ".runtime" / f"{name}-{digest}.so"
    failure = _compile_once(library, command, source_text=source, libraries=("-lm",))
    if failure:
        return CompiledLibrary(None, "none", failure)
    return CompiledLibrary(library, compiler)


def _compile_once(target: Path, command: list, *, source_file: Path | None = None,
                  source_text: str | None = None, libraries=()) -> str:
    """Compile into ``target`` unless it exists; "" when it is there, else why not.

    ``command`` is the compiler and its flags; the source is ``source_file``, or
    ``source_text`` written beside the output for the compile. The output is
    written under a per-process name and renamed, so concurrent builds sharing
    a cache never load half a file.
    """
    if target.exists():
        return ""
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_suffix(f".{os.getpid()}.partial")
    written = None
    if source_text is not None:
        written = source_file = partial.with_suffix(".c")
        written.write_text(source_text)
    command = [*command, "-o", str(partial), str(source_file), *libraries]
    completed = subprocess.run(command, capture_output=True, text=True)
    if written is not None:
        written.unlink()
    if completed.returncode != 0:
        partial.unlink(missing_ok=True)
        return f"{' '.join(command)} failed: {completed.stderr.strip()[-500:]}"
    partial.replace(target)
    return ""


def replace_binary(fmu: Path, model_identifier: str, binary: Path) -> None:
    """Swap pythonfmu's linux64 binary in ``fmu`` for ``binary`` (other platforms stay)."""
    target = f"binaries/linux64/{model_identifier}.so"
    rewritten = fmu.with_suffix(".rewrite")
    with zipfile.ZipFile(fmu) as old, zipfile.ZipFile(rewritten, "w", zipfile.ZIP_DEFLATED) as new:
        for item in old.infolist():
            if item.filename != target:
                new.writestr(item, old.read(item))
        new.write(binary, arcname=target)
    rewritten.replace(fmu)
