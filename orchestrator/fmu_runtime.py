"""The linux64 binaries inside every FMU: seasquirt's FMI runtime, compiled here, or pythonfmu's.

fmus/runtime/fmi2_runtime.c returns the FMI statuses as the standard defines
them; where it cannot be compiled (no compiler, no Python headers, not Linux)
the FMUs keep pythonfmu's own binary, which reports errors as fmi2Fatal or
fmi2Discard. The runtime goes into an FMU as two libraries: the one the host
loads, ``<modelIdentifier>.so``, is fmus/runtime/fmi2_loader.c, which links
nothing of Python; it finds an interpreter (the host's, or the one recorded in
``resources/seasquirt_python.txt`` by :func:`interpreter_record`) and then loads
the runtime proper, ``seasquirt_runtime.so``, beside it. :mod:`seasquirt.build`
asks :func:`runtime` once per build folder and puts the files into each FMU
with :func:`install_runtime`. The FMI 3.0 twins get fmus/runtime/fmi3_runtime.c
(:func:`fmi3_runtime`), which forwards every fmi3 call to that same loader and
runtime (:mod:`seasquirt.fmi3_build`). The same compiler builds the C libraries
an FMU loads itself (:func:`compile_library`: the plant's compiled six-dof core), and
:func:`install_c_library` puts it into the FMU's staged package.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from dataclasses import dataclass
from pathlib import Path

import seasquirt_fmus

__all__ = ["RUNTIME_SOURCE", "LOADER_SOURCE", "FMI3_SOURCES", "RUNTIME_FLAGS",
           "LOADER_LIBRARIES", "LIBRARY_FLAGS", "RUNTIME_FILE", "FMI2_ENTRY_FILE",
           "INTERPRETER_RECORD", "Runtime", "Fmi3Runtime", "CompiledLibrary", "runtime",
           "fmi3_runtime", "interpreter_record", "compile_library", "library_identity",
           "install_c_library", "install_runtime", "CONTAINER_SHIM_SOURCE",
           "compile_container_shim"]

RUNTIME_SOURCE = Path(seasquirt_fmus.__file__).resolve().parent / "runtime" / "fmi2_runtime.c"
LOADER_SOURCE = RUNTIME_SOURCE.with_name("fmi2_loader.c")
FORWARDING_SOURCE = RUNTIME_SOURCE.with_name("fmi2_forwarding.c")
# The FMI 3.0 binary: fmi3_runtime.c and the two files it includes.
FMI3_SOURCES = tuple(RUNTIME_SOURCE.with_name(name) for name in
                     ("fmi3_runtime.c", "fmi3_variables.c", "fmi3_unsupported.c"))
# Stable ABI, no libpython linked (the process's interpreter is used), never unloaded;
# the loader is compiled with the same flags and links only the C library's dl and pthread.
RUNTIME_FLAGS = ("-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wl,-z,nodelete")
LOADER_LIBRARIES = ("-ldl", "-pthread")
# Names inside the FMU, read by the loader: beside it, and in resources/.
RUNTIME_FILE = "seasquirt_runtime.so"
FMI2_ENTRY_FILE = "seasquirt_fmi2.so"  # an FMI 3.0 FMU's copy of the FMI 2.0 loader
INTERPRETER_RECORD = "seasquirt_python.txt"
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
    binary: Path | None  # the loader: binaries/linux64/<modelIdentifier>.so
    identity: str  # part of every FMU's content hash
    reason: str = ""
    library: Path | None = None  # the runtime proper: binaries/linux64/seasquirt_runtime.so
    record: str = ""  # resources/seasquirt_python.txt (:func:`interpreter_record`)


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
    digest = hashlib.sha256(RUNTIME_SOURCE.read_bytes() + LOADER_SOURCE.read_bytes()
                            + FORWARDING_SOURCE.read_bytes()  # the loader includes it
                            + "|".join(RUNTIME_FLAGS + LOADER_LIBRARIES).encode())
    identity = digest.hexdigest()[:12]
    library = Path(cache_dir) / ".runtime" / f"seasquirt-fmi2-{identity}.so"
    loader = Path(cache_dir) / ".runtime" / f"seasquirt-fmi2-loader-{identity}.so"
    failure = (_compile_once(library, [compiler, *RUNTIME_FLAGS, f"-I{include}"],
                             source_file=RUNTIME_SOURCE)
               or _compile_once(loader, [compiler, *RUNTIME_FLAGS], source_file=LOADER_SOURCE,
                                libraries=LOADER_LIBRARIES))
    if failure:
        return fallback(failure)
    record = interpreter_record()
    # The interpreter recorded is part of what an FMU holds: another one rebuilds it.
    recorded = hashlib.sha256(record.encode()).hexdigest()[:8]
    return Runtime("seasquirt", loader, f"seasquirt-{identity}-{recorded}", library=library,
                   record=record)


@dataclass(frozen=True)
class Fmi3Runtime:
    """The FMI 3.0 binary (fmi3_runtime.c compiled), or why there is none (``binary`` None).

    It forwards to the FMI 2.0 runtime (:class:`Runtime`), so it exists only
    where that one was compiled.
    """

    binary: Path | None
    identity: str  # part of every FMI 3.0 FMU's build stamp
    reason: str = ""


@functools.lru_cache(maxsize=None)
def fmi3_runtime(cache_dir: Path) -> Fmi3Runtime:
    """Compile the FMI 3.0 binary once per source version, beside the FMI 2.0 runtime."""
    fmi2 = runtime(cache_dir)
    if fmi2.kind != "seasquirt":
        return Fmi3Runtime(None, "none", f"no FMI 2.0 runtime to forward to ({fmi2.reason})")
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in FMI3_SOURCES)
                            + "|".join(RUNTIME_FLAGS + LOADER_LIBRARIES).encode())
    identity = digest.hexdigest()[:12]
    binary = Path(cache_dir) / ".runtime" / f"seasquirt-fmi3-{identity}.so"
    failure = _compile_once(binary, [_compiler()[0], *RUNTIME_FLAGS],
                            source_file=FMI3_SOURCES[0], libraries=LOADER_LIBRARIES)
    if failure:
        return Fmi3Runtime(None, "none", failure)
    return Fmi3Runtime(binary, f"fmi3-{identity}-{fmi2.identity}")


def interpreter_record() -> str:
    """The text of ``resources/seasquirt_python.txt``: this interpreter, for hosts without one.

    ``library=`` the shared libpython (empty for a Python built without one),
    ``home=`` its prefix (``prefix:exec_prefix`` when they differ) and one
    ``path=`` per site directory of this environment (a venv's site-packages,
    the user site where it is enabled), so numpy and pythonfmu import as here.
    The loader reads it only in a process without a running interpreter.
    """
    library = ""
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    if sysconfig.get_config_var("Py_ENABLE_SHARED") and name:
        directories = [sysconfig.get_config_var("LIBDIR"), sys.base_prefix + "/lib"]
        if sysconfig.get_config_var("MULTIARCH"):
            directories.insert(1, f"{directories[0]}/{sysconfig.get_config_var('MULTIARCH')}")
        found = [Path(d) / name for d in directories if d and (Path(d) / name).is_file()]
        library = str(found[0]) if found else ""
    home = sys.base_prefix
    if sys.base_exec_prefix != sys.base_prefix:
        home += f":{sys.base_exec_prefix}"
    paths = list(site.getsitepackages())
    if site.ENABLE_USER_SITE:
        paths.append(site.getusersitepackages())
    lines = ["# The Python this FMU was built with; seasquirt's runtime starts it in a host",
             "# without one. SEASQUIRT_PYTHON_LIBRARY, _HOME and _PATH replace these lines.",
             f"library={library}", f"home={home}"]
    lines += [f"path={p}" for p in dict.fromkeys(paths) if Path(p).is_dir()]
    return "\n".join(lines) + "\n"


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


def install_c_library(package_dir: Path, c_library: str, *, model_name: str,
                      cache_dir: Path) -> str:
    """Compile an FMU's C library into its staged package; the compiler, or "none".

    ``c_library`` is the dotted module under ``package_dir`` (the FMU's vendored
    package, staged in its parent folder) whose ``c_source()``, ``LIBRARY_FILE``
    and ``C_FLAGS`` say what to compile. The C is generated by that staged copy,
    so it comes from exactly the sources the FMU ships (pythonfmu's builder
    imports that copy next, too). Without a compiler the FMU is built without the
    library, and the build says so on stderr.
    """
    staging = str(package_dir.parent)
    sys.path.insert(0, staging)
    try:
        module = importlib.import_module(f"{package_dir.name}.{c_library}")
        source = module.c_source()
    finally:
        sys.path.remove(staging)
    compiled = compile_library(source, f"{model_name}-{Path(module.LIBRARY_FILE).stem}",
                               cache_dir, module.C_FLAGS)
    if compiled.path is None:
        print(f"seasquirt build: {model_name} without its compiled {c_library} "
              f"({compiled.reason}): it runs its Python code instead, slower",
              file=sys.stderr)
        return compiled.identity
    module_dir = package_dir.joinpath(*c_library.split(".")[:-1])
    shutil.copy2(compiled.path, module_dir / module.LIBRARY_FILE)
    return compiled.identity


# The container FMU's binary: the toolbox's runtime behind a logger filter (seasquirt.container).
CONTAINER_SHIM_SOURCE = RUNTIME_SOURCE.with_name("fmi2_container_shim.c")


def compile_container_shim(folder: Path, *, toolbox_library: str) -> CompiledLibrary:
    """Compile fmi2_container_shim.c into ``folder``, for a toolbox runtime ``toolbox_library``.

    The shim loads ``toolbox_library`` from its own directory in the FMU. It is
    compiled like the loader (:data:`RUNTIME_FLAGS`, :data:`LOADER_LIBRARIES`);
    without a compiler, or when the compile fails, ``path`` is None and
    ``reason`` says why.
    """
    compiler, missing = _compiler()
    if compiler is None:
        return CompiledLibrary(None, "none", missing)
    if not sys.platform.startswith("linux"):
        return CompiledLibrary(None, "none", f"compiled on Linux only, not {sys.platform}")
    target = Path(folder) / "container_shim.so"
    failure = _compile_once(target, [compiler, *RUNTIME_FLAGS,
                                     f'-DTOOLBOX_LIBRARY="{toolbox_library}"'],
                            source_file=CONTAINER_SHIM_SOURCE, libraries=LOADER_LIBRARIES)
    if failure:
        return CompiledLibrary(None, "none", failure)
    return CompiledLibrary(target, compiler)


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


def install_runtime(fmu: Path, model_identifier: str, runtime: Runtime) -> None:
    """Swap pythonfmu's linux64 binary in ``fmu`` for seasquirt's (other platforms stay).

    Writes the loader as ``binaries/linux64/<model_identifier>.so``, the runtime
    beside it and the interpreter record into ``resources/``.
    """
    target = f"binaries/linux64/{model_identifier}.so"
    added = {target: runtime.binary, f"binaries/linux64/{RUNTIME_FILE}": runtime.library}
    record = f"resources/{INTERPRETER_RECORD}"
    rewritten = fmu.with_suffix(".rewrite")
    with zipfile.ZipFile(fmu) as old, zipfile.ZipFile(rewritten, "w", zipfile.ZIP_DEFLATED) as new:
        for item in old.infolist():
            if item.filename not in added and item.filename != record:
                new.writestr(item, old.read(item))
        for name, path in added.items():
            new.write(path, arcname=name)
        new.writestr(record, runtime.record)
    rewritten.replace(fmu)
