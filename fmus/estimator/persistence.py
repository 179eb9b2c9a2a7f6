"""Learned parameters across runs (Section 5.1, footnote 2).

"In normal operation the last parameter estimates from one run should be used
as the initial estimates for the next run." The file is JSON::

    {"format": "seasquirt-estimator-parameters", "version": 1,
     "channel": "depth", "method": "ekf",
     "parameters": {"b1": ..., "a1": ..., "a2": ..., "b2": ..., "c": ...}}

Parameters are stored as the physical (b1, a1, a2, b2, c) whatever the method,
plus the identified thrust map's ``forward_setpoint_error`` (e_f) when the
estimator identifies it (optional key: without it, c is the whole offset),
so a file written by one method initialises another. A missing file is not an
error (the first run creates it); a file that exists but cannot be read, has
the wrong format, version, channel or keys, or holds a non-finite value is a
ValueError naming the file. Writing is atomic: a temporary file in the same
directory, flushed and fsynced, then os.replace.
"""

import json
import math
import os

from ..common.files import atomic_write_text

__all__ = ["FORMAT", "VERSION", "load_parameters", "load_estimates", "save_parameters"]

FORMAT = "seasquirt-estimator-parameters"
VERSION = 1
NAMES = ("b1", "a1", "a2", "b2", "c")
MAP_NAME = "forward_setpoint_error"  # [lbf] optional


def load_parameters(path, channel):
    """Return the stored (b1, a1, a2, b2, c), or None if ``path`` does not exist."""
    estimates = load_estimates(path, channel)
    return None if estimates is None else estimates[0]


def load_estimates(path, channel):
    """Return ((b1, a1, a2, b2, c), e_f or None), or None if ``path`` does not exist."""
    if not os.path.exists(path):
        return None
    try:
        with open(path, encoding="utf-8") as stream:
            data = json.load(stream)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"parameter_file {path!r} cannot be read: {error}") from error
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"parameter_file {path!r} is not a {FORMAT} file")
    if data.get("version") != VERSION:
        raise ValueError(f"parameter_file {path!r} has version {data.get('version')!r}, "
                         f"expected {VERSION}")
    if data.get("channel") != channel:
        raise ValueError(f"parameter_file {path!r} is for channel {data.get('channel')!r}, "
                         f"not {channel!r}")
    parameters = data.get("parameters")
    if not isinstance(parameters, dict) or not set(NAMES) <= set(parameters) <= \
            set(NAMES) | {MAP_NAME}:
        keys = sorted(parameters) if isinstance(parameters, dict) else parameters
        raise ValueError(f"parameter_file {path!r} must hold parameters {list(NAMES)}, "
                         f"found {keys!r}")
    values = []
    for name in NAMES + ((MAP_NAME,) if MAP_NAME in parameters else ()):
        value = parameters[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value):
            raise ValueError(f"parameter_file {path!r}: {name} = {value!r} is not a finite number")
        values.append(float(value))
    return tuple(values[:5]), (values[5] if len(values) > 5 else None)


def save_parameters(path, channel, method, parameters, forward_error=None):
    """Write (b1, a1, a2, b2, c), and e_f if given, to ``path`` atomically."""
    values = [float(v) for v in parameters]
    if forward_error is not None:
        values.append(float(forward_error))
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"refusing to write non-finite parameters {values} to {path!r}")
    data = {"format": FORMAT, "version": VERSION, "channel": channel, "method": method,
            "parameters": dict(zip(NAMES + (MAP_NAME,), values))}
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")
