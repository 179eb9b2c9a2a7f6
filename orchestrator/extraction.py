"""Each FMU is extracted once per build, into a per-user cache keyed by its content.

fmpy's ``extract`` unzips into a new temporary folder per call and never removes
it: every run left one folder per FMU (about 3.5 MB for ``autonomous``), a
campaign one per worker per FMU. Here the folder's name is the SHA-256 of the
FMU file, so every process running the same build shares one extraction, and a
rebuilt FMU gets a new one. Extraction goes to a private folder that is renamed
into place, so concurrent processes never see half an FMU. Folders not used
for :data:`KEEP_DAYS` are removed when a new FMU is extracted.

The cache is ``$SEASQUIRT_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/seasquirt``
(``~/.cache/seasquirt``), sub-folder ``fmus``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
import zipfile
from pathlib import Path

__all__ = ["cache_root", "cache_dir", "extracted", "KEEP_DAYS"]

KEEP_DAYS = 30  # [days] an extraction unused this long is removed
_CHUNK = 1 << 20


def cache_root() -> Path:
    """seasquirt's per-user cache: $SEASQUIRT_CACHE_DIR, $XDG_CACHE_HOME/seasquirt or ~/.cache/seasquirt."""
    explicit = os.environ.get("SEASQUIRT_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "seasquirt"


def cache_dir() -> Path:
    """Where extracted FMUs live (see the module docstring)."""
    return cache_root() / "fmus"


def _digest(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        while chunk := stream.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()[:24]


def extracted(fmu: str | Path, root: Path | None = None) -> Path:
    """The folder holding ``fmu`` unzipped, extracting it on first use."""
    fmu = Path(fmu)
    root = Path(root) if root is not None else cache_dir()
    target = root / f"{fmu.stem}-{_digest(fmu)}"
    if (target / "modelDescription.xml").exists():
        os.utime(target)  # in use: keep it
        return target
    root.mkdir(parents=True, exist_ok=True)
    partial = Path(tempfile.mkdtemp(prefix=f".{fmu.stem}-", dir=root))
    try:
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(partial)
        try:
            partial.rename(target)
        except OSError:  # another process got there first: use its copy
            if not (target / "modelDescription.xml").exists():
                raise
    finally:
        if partial.exists():
            shutil.rmtree(partial, ignore_errors=True)
    _prune(root, keep=target)
    return target


def _prune(root: Path, keep: Path) -> None:
    """Remove extractions unused for KEEP_DAYS (and abandoned partial ones)."""
    limit = time.time() - KEEP_DAYS * 86400
    for entry in root.iterdir():
        try:
            if entry != keep and entry.is_dir() and entry.stat().st_mtime < limit:
                shutil.rmtree(entry, ignore_errors=True)
        except OSError:
            continue
