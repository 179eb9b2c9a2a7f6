"""An FMU by model name or path; its model description and unzip folder, read once per process."""

from __future__ import annotations

import difflib
from pathlib import Path

from fmpy import read_model_description

from .build import default_fmu_dir, discover, ensure_built
from .extraction import extracted
from .scenario import ScenarioError

__all__ = ["resolve_fmu", "load_fmu"]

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
    """
    key = str(path.resolve())
    if key not in _EXTRACTED:
        description = read_model_description(key)
        _EXTRACTED[key] = (description, str(extracted(key)))
    return _EXTRACTED[key]
