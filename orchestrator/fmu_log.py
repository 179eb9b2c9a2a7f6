"""What the FMUs say: their log records, the FMI logger callback, and the error of a failed call.

Every :class:`seasquirt.master.Master` hands its FMUs one
``fmi2CallbackFunctions`` from :func:`make_callbacks`; the one logger thunk of
the process routes each message by the structure's ``componentEnvironment``
key to the master that registered it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from fmpy import calloc, free
from fmpy.fmi2 import (fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE)

__all__ = ["STATUS_NAMES", "SimulationError", "LogRecord", "message_text", "make_callbacks",
           "drop_sink"]

STATUS_NAMES = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


class SimulationError(RuntimeError):
    """An FMU returned an error status; the message carries its logged reasons.

    ``instance``, ``call``, ``time``, ``status`` (the fmi2Status) and ``reasons``
    (the instance's logged messages of status Discard or worse, oldest first)
    say what failed; ``carried`` names each connection that brought the failing
    instance a non-finite value in that step (``"a.x -> b.y carried nan at t =
    12.4 s"``, also the message's first words); ``unrecorded_non_finite`` counts
    the non-finite outputs read in the failing step, which no recorded row
    holds. :attr:`brief` is one line of it for a terminal.
    """

    def __init__(self, message, instance="", call="", time=None, reasons=(), status=None,
                 carried=()):
        super().__init__(message)
        self.instance = instance
        self.call = call
        self.time = time
        self.reasons = tuple(reasons)
        self.status = status
        self.carried = tuple(carried)
        self.unrecorded_non_finite = 0  # set by the step loop that caught it

    @property
    def brief(self) -> str:
        first = f": {self.reasons[0]}" if self.reasons else ""
        return f"{self.args[0].splitlines()[0]}{first}"


@dataclass
class LogRecord:
    instance: str
    status: int
    category: str
    message: str

    def __str__(self):
        return f"[{STATUS_NAMES[self.status]}] {self.instance}: {self.message}"


_SINKS: dict = {}  # componentEnvironment key -> the Master method receiving its log records
_SINK_KEYS = itertools.count(1)
_KEEP_ALIVE: list = []  # every fmi2CallbackFunctions handed to an FMU, never freed


def message_text(message: bytes | None) -> str:
    """An FMI logger's message argument as text: a format string, so "%%" is "%"."""
    return message.decode("utf-8", "replace").replace("%%", "%") if message else ""


def _log_dispatch(environment, instance_name, status, category, message):
    record = LogRecord(instance_name.decode("utf-8", "replace") if instance_name else "?",
                       int(status), category.decode("utf-8", "replace") if category else "",
                       message_text(message))
    sink = _SINKS.get(environment)
    if sink is not None:
        sink(record)


_LOGGER = fmi2CallbackLoggerTYPE(_log_dispatch)
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


def make_callbacks(sink):
    """The callback structure whose logger hands every message to ``sink(record)``.

    The callback structure and the logger thunk are kept alive for the life of
    the process: a pythonfmu library may call the logger after its instance is
    freed, and a freed ctypes thunk corrupts the heap (seen here as "corrupted
    double-linked list" at interpreter exit).

    Parameters
    ----------
    sink : callable
        ``sink(record)`` with a :class:`LogRecord`, for every message logged.

    Returns
    -------
    tuple
        ``(key, callbacks)``: the key to give :func:`drop_sink` when the
        instances are freed, and the ``fmi2CallbackFunctions``.
    """
    key = next(_SINK_KEYS)
    _SINKS[key] = sink
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = _ALLOCATE
    callbacks.freeMemory = _FREE
    callbacks.componentEnvironment = key
    _KEEP_ALIVE.append(callbacks)
    return key, callbacks


def drop_sink(key) -> None:
    """Stop routing messages to the sink registered under ``key`` (later ones are dropped)."""
    _SINKS.pop(key, None)
