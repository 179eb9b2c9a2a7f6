"""Recording, result files and atomic writes.

A :class:`Recorder` preallocates one float64 array for the whole run and fills
a row per communication point; nothing grows in the loop. Results go to a CSV
whose header names every column with its unit (``plant.depth [ft]``) and a JSON
summary (scenario, seed, package version, FMU hashes, metrics). Every file is
written to a temporary name and renamed, so a crash never leaves half a file,
and a run that fails part-way still writes the rows it completed.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seasquirt_fmus.common.files import atomic_write_bytes, atomic_write_text

__all__ = ["Recorder", "Result", "atomic_write_text", "atomic_write_bytes", "read_csv",
           "file_sha256"]


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass
class Result:
    """Time series of one run: ``data[:, j]`` is column ``names[j]`` in ``units[j]``."""

    time: np.ndarray
    names: list
    units: list
    data: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r} in the result") from None

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def to_csv_text(self) -> str:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["time [s]"] + [f"{n} [{u}]" if u else n
                                        for n, u in zip(self.names, self.units)])
        # repr-precision floats: the CSV round-trips bit-identically.
        for t, row in zip(self.time, self.data):
            writer.writerow([repr(float(t))] + [repr(float(v)) for v in row])
        return buffer.getvalue()

    def write_csv(self, path: Path) -> None:
        atomic_write_text(path, self.to_csv_text())


def read_csv(path: Path) -> Result:
    """Read a result CSV written by :meth:`Result.write_csv`."""
    with open(path, newline="") as stream:
        reader = csv.reader(stream)
        header = next(reader)
        rows = [[float(v) for v in row] for row in reader if row]
    names, units = [], []
    for item in header[1:]:
        if item.endswith("]") and " [" in item:
            name, unit = item[:-1].rsplit(" [", 1)
        else:
            name, unit = item, ""
        names.append(name)
        units.append(unit)
    array = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return Result(array[:, 0].copy(), names, units, array[:, 1:].copy())


class Recorder:
    """Preallocated recording of selected outputs at every communication point.

    Parameters
    ----------
    master : Master
        Source of the output layout (``master.index``) and units.
    columns : list of str, optional
        'component.variable' names to record; default every output.
    """

    def __init__(self, master, columns=None):
        experiment = master.experiment
        self.names = list(columns) if columns is not None else master.output_names()
        for name in self.names:
            if name not in master.index:
                raise KeyError(f"cannot record {name!r}: not an output of the system")
        self.units = [master.unit(n) for n in self.names]
        steps = experiment.steps
        self.time = experiment.start_time + np.arange(steps) * experiment.communication_step
        self.data = np.full((steps, len(self.names)), np.nan)
        self.rows_done = 0
        # component -> [(type, global indices, column indices)]
        self._plan = {}
        for column, name in enumerate(self.names):
            type_, index = master.index[name]
            component = name.split(".", 1)[0]
            self._plan.setdefault(component, {}).setdefault(type_, ([], []))
            self._plan[component][type_][0].append(index)
            self._plan[component][type_][1].append(column)
        self._plan = {c: [(t, np.array(g, dtype=np.intp), np.array(k, dtype=np.intp))
                          for t, (g, k) in plans.items()]
                      for c, plans in self._plan.items()}

    def record_components(self, row: int, components, values: dict) -> None:
        data_row = self.data[row]
        for component in components:
            for type_, global_index, columns in self._plan.get(component, ()):
                data_row[columns] = values[type_][global_index]

    def result(self) -> Result:
        """The rows completed so far (all of them after a full run)."""
        n = self.rows_done
        return Result(self.time[:n].copy(), list(self.names), list(self.units),
                      self.data[:n].copy())


def write_summary(path: Path, summary: dict) -> None:
    atomic_write_text(path, json.dumps(summary, indent=2, sort_keys=True, default=_jsonable) + "\n")


def _jsonable(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
