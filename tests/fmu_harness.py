"""Helpers for tests that drive an FMU through fmpy's FMU2Slave directly."""

from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, calloc, free)

from fmpy.fmi1 import FMICallException

from seasquirt.master import message_text
from seasquirt.start_values import choice_items, declarations

OK, WARNING, DISCARD, ERROR, FATAL = range(5)  # fmi2Status


def fmi_status(call, *args):
    """The fmi2Status of an fmpy call (fmpy raises for anything worse than fmi2Warning)."""
    try:
        call(*args)
    except FMICallException as failure:
        return failure.status
    return OK

_KEEP_ALIVE = []  # every callback structure handed to an FMU, never freed


class LogCapture:
    """fmi2CallbackFunctions whose logger appends (status, message) to ``messages``.

    The structure and its ctypes thunk are kept for the life of the process: a
    pythonfmu library may call the logger after its instance is freed, and a
    freed thunk corrupts the heap (see seasquirt.master).
    """

    def __init__(self):
        self.messages = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        _KEEP_ALIVE.append(self)

    def _log(self, _env, _instance, status, _category, message):
        self.messages.append((int(status), message_text(message)))


def choice_value(description, name: str, item) -> int:
    """The value fmi2SetInteger takes for the item ``item`` of the choice ``name``.

    An int passes through (a test that means a raw value says so by giving one);
    the items are the registered slave class's, as the master reads them.
    """
    if not isinstance(item, str):
        return item
    variable = next(v for v in description.modelVariables if v.name == name)
    items = choice_items(variable, declarations(description.modelName))
    if items is None:
        return item  # a String parameter
    return dict(items)[item]


def start_values(description, values: dict) -> dict:
    """``values`` for fmpy's simulate_fmu, with choices given by item name mapped."""
    return {name: choice_value(description, name, value) for name, value in values.items()}


def set_value(fmu, description, name: str, value):
    """Set ``name`` by its FMI type (a choice by item name or value); the call's status."""
    variable = next(v for v in description.modelVariables if v.name == name)
    setter = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean,
              "String": fmu.setString}[variable.type]
    return fmi_status(setter, [variable.valueReference],
                      [choice_value(description, name, value)])
