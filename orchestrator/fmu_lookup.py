"""An FMU by model name or path; its model description and unzip folder, read once per process."""

from __future__ import annotations

import difflib
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from fmpy import read_model_description
from fmpy.model_description import ValidationError

from .build import default_fmu_dir, discover, ensure_built
from .contract import explain_validation_problem
from .extraction import extracted
from .scenario import ScenarioError

__all__ = ["resolve_fmu", "load_fmu", "read_fmu_description"]

_EXTRACTED: dict = {}  # fmu path -> (model description, unzip dir in the per-user cache)


def resolve_fmu(reference: str, fmu_dir: Path | None = None) -> Path:
    """A model name in the FMU directory, or a path to an .fmu file.

    A scenario file's relative paths are absolute by now (resolved against the
    file that names them, :mod:`seasquirt.scenario`); a relative path built in
    code is taken from the current folder.

    Without ``fmu_dir`` the name is looked up in :func:`default_fmu_dir`, where
    the FMUs are built on first use (:func:`seasquirt.build.ensure_built`).
    """
    path = Path(reference)
    if path.suffix == ".fmu":
        if not path.is_file():
            raise ScenarioError(f"FMU file {reference!r} does not exist (looked for "
                                f"{path.absolute()})")
        return path
    if fmu_dir is None and not (default_fmu_dir() / f"{reference}.fmu").exists() \
            and reference in {spec.model_name for spec in discover()}:
        ensure_built()
    fmu_dir = Path(fmu_dir or default_fmu_dir())
    candidate = fmu_dir / f"{reference}.fmu"
    if not candidate.exists():
        known = sorted(p.stem for p in fmu_dir.glob("*.fmu") if not p.name.startswith("."))
        close = difflib.get_close_matches(reference, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; built: {known}"
        raise ScenarioError(f"unknown FMU {reference!r} in {fmu_dir}{hint} "
                            "(run `seasquirt build` to build the FMUs)")
    return candidate


def load_fmu(path: Path):
    """The model description of the FMU at ``path`` and its unzip folder (a str).

    Both are kept for the life of the process, so every master that loads the
    same FMU file reads and extracts it once.

    Raises
    ------
    ScenarioError
        The file is no FMU (not a zip, no modelDescription.xml), not an FMI 2.0
        co-simulation FMU, or its modelDescription fails fmpy's validation: one
        line per problem, naming the FMU, the variable and the fix
        (:func:`seasquirt.contract.explain_validation_problem`).
    """
    key = str(path.resolve())
    if key not in _EXTRACTED:
        description = read_fmu_description(Path(key))
        _EXTRACTED[key] = (description, str(extracted(key)))
    return _EXTRACTED[key]


def read_fmu_description(path: Path, *, validate: bool = True):
    """fmpy's model description of the FMI 2.0 co-simulation FMU at ``path``.

    Every way the file can be unusable is one :class:`ScenarioError` naming it:
    not a zip archive, no modelDescription.xml, an XML or fmpy reading error,
    another FMI version, no co-simulation interface; with ``validate`` also
    fmpy's validation problems, one line each with the fix
    (:func:`seasquirt.contract.explain_validation_problem`). ``validate=False``
    reads an FMU the master would refuse, for ``seasquirt check`` to say why.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            xml = archive.read("modelDescription.xml")
        root = ElementTree.fromstring(xml)
    except (zipfile.BadZipFile, IsADirectoryError):
        raise ScenarioError(f"{path}: not an FMU (an FMU is a zip archive with a "
                            "modelDescription.xml)") from None
    except KeyError:
        raise ScenarioError(f"{path}: not an FMU: the archive has no modelDescription.xml")\
            from None
    except ElementTree.ParseError as error:
        raise ScenarioError(f"{path}: its modelDescription.xml is not XML: {error}") from None
    version = root.get("fmiVersion", "?")
    if version != "2.0":
        raise ScenarioError(f"{path}: an FMI {version} FMU; seasquirt runs FMI 2.0 "
                            "co-simulation FMUs (export it as FMI 2.0)")
    if root.find("CoSimulation") is None:
        raise ScenarioError(f"{path}: a model-exchange-only FMU; seasquirt runs FMI 2.0 "
                            "co-simulation FMUs (export it for co-simulation)")
    try:
        description = read_model_description(str(path), validate=validate)
    except ValidationError as error:
        lines = [explain_validation_problem(path.name, problem) for problem in error.problems]
        raise ScenarioError(f"{path}: its modelDescription.xml is not valid FMI ("
                            f"{len(lines)} problem(s), each with its fix):\n  "
                            + "\n  ".join(lines)) from None
    except Exception as error:  # noqa: BLE001 - fmpy raises bare Exceptions for the XML
        first = (str(error).splitlines() or [""])[0]
        raise ScenarioError(f"{path}: fmpy cannot read its modelDescription.xml: "
                            f"{type(error).__name__}: {first}") from None
    return description
