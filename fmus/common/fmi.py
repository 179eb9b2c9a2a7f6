"""The FMI face shared by every slave: variables with units, guarded calls, full state.

A slave class derives from :class:`SlaveBase`, declares its parameters once as
the class attributes ``parameters`` and ``tables`` (:mod:`.parameters`),
registers them with :meth:`SlaveBase.declare_parameters` and its ports with
:meth:`add_ports` (or :meth:`add_input`, :meth:`add_output`), and implements :meth:`initialize` (called at exitInitializationMode, after the
parameters are set) and :meth:`step` (called once per doStep).

Two binaries can run a slave, and the statuses a host sees depend on which:

* **seasquirt's runtime** (``fmus/runtime/fmi2_runtime.c``, compiled by the FMU
  build) calls the ``_fmi2_*`` methods below, which return the FMI status of the
  call. A bad value (NaN, infinite, out of bounds, not one of the choices) is
  fmi2Error from the ``fmi2Set<Type>`` that received it, logged with the
  variable's name and value; the last good value is kept. A choice is an
  Integer 1..n whose description lists the items (libcosim drops FMI 2.0
  Enumeration variables, so an Enumeration would be unsettable there); the
  attribute holds the item name. A parameter rejected
  before initialization also fails ``fmi2ExitInitializationMode`` (fmi2Error),
  as does a failed ``initialize``; every later ``fmi2DoStep`` is fmi2Error. A
  call of the wrong type (``fmi2SetReal`` on a Boolean) raises TypeError, which
  the runtime reports as fmi2Error from that call. Nothing is fmi2Fatal: one
  instance's error never touches another's.
* **pythonfmu 0.7's binary** (the fallback where no compiler exists) calls
  ``set_real``, ``do_step``, ... and turns any Python exception into fmi2Fatal,
  so no exception leaves those: a bad value is logged and the next ``doStep``
  returns ``False``, which pythonfmu reports as fmi2Discard.

Reasons are logged in one line without a traceback; an unexpected exception's
traceback follows as a separate fmi2OK message (visible with logging on).
"""

import math
import pickle
import traceback
from operator import attrgetter

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Variability, Fmi2Status
from pythonfmu.logmsg import LogMsg
from pythonfmu.variables import Boolean, Integer, Real, String

from .model_description import UNIT_DEFINITIONS, complete_model_description

__all__ = ["SlaveBase", "DEFAULT_STEP_SIZE", "SAMPLE_TOLERANCE",
           "sample_indices"]

DEFAULT_STEP_SIZE = 0.2  # [s] the thesis's sampling period T
SAMPLE_TOLERANCE = 1e-6  # [-] fraction of T within which a time counts as a sample instant


def sample_indices(current_time, step_size, period):
    """Indices k of the sample instants k T that lie in [t, t + h) of doStep(t, h).

    A time within ``SAMPLE_TOLERANCE * T`` of an instant counts as that instant,
    so a host that accumulates time in floats (19.999999999999996 s) acts at the
    same samples as one that counts steps. Discrete FMUs act once per index and
    hold their outputs in between, which is what lets a host use h = T / k.
    """
    tolerance = SAMPLE_TOLERANCE * period
    first = math.ceil((current_time - tolerance) / period)
    last = math.ceil((current_time + step_size - tolerance) / period)
    # max(first, last) written out: the builtin's call costs several times the comparison
    return range(first, last if last > first else first)

OK, ERROR = int(Fmi2Status.ok), int(Fmi2Status.error)

_CATEGORY_BY_STATUS = {status: f"logStatus{status.name.capitalize()}"
                       for status in Fmi2Status
                       if f"logStatus{status.name.capitalize()}" in Fmi2Slave.log_categories}

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}

# Keys of __dict__ that are pythonfmu's plumbing, not model state.
_NOT_STATE = frozenset({"vars", "log_queue", "_meta", "_access_plans"})

_LARGEST = 1.7976931348623157e308  # largest finite double: a missing bound that still rejects inf
_CONVERT = {"Real": float, "Integer": int, "Boolean": bool}


class SlaveBase(Fmi2Slave):
    """Base of every seasquirt slave: see the module docstring."""

    author = "seasquirt-fmi developers"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # Per-variable metadata the modelDescription needs and pythonfmu lacks.
        self._meta = {}
        self._pending_error = None
        self._failed = None
        self._initialized = False
        self.step_count = 0
        # (direction, type, value references) -> precompiled accessor: see get_real
        self._access_plans = {}

    # -- declaring variables -------------------------------------------------
    parameters = ()  # the class's Parameter declarations (common/parameters.py)
    tables = ()  # its Table declarations; their variables follow the parameters

    def _declare(self, name, start, unit, description, type_, causality,
                 variability, bounds, choices):
        if type_ == "Real" and unit and unit not in UNIT_DEFINITIONS:
            raise KeyError(f"unit {unit!r} of {name!r} is not in UNIT_DEFINITIONS")
        setattr(self, name, start)
        self._meta[name] = dict(unit=unit, type=type_, bounds=bounds,
                                choices=choices, causality=causality)
        kind = _TYPES[type_]
        setter = getter = None
        if causality in (Fmi2Causality.input, Fmi2Causality.parameter):
            setter = (lambda value, name=name: self._checked_set(name, value))
        text = f"{description} [{unit}]" if unit else description
        if choices is not None:
            # the attribute holds the item's name; hosts see its value 1..n
            getter = (lambda name=name, choices=choices: choices.value(getattr(self, name)))
            text = f"{text} ({choices.legend()})"
        self.register_variable(kind(name, causality=causality, variability=variability,
                                    description=text, setter=setter, getter=getter))

    def declare_parameters(self):
        """Register the class's ``parameters`` and ``tables`` as FMI parameters."""
        for table in self.tables:
            if any(p.name == table.name for p in self.parameters):
                raise KeyError(f"{table.name!r} is declared both as a parameter and a table")
        for parameter in self.parameters + tuple(p for t in self.tables for p in t.parameters()):
            start = parameter.default
            type_ = parameter.fmi_type
            if type_ == "Real":
                start = float(start)
            self._declare(parameter.name, start, parameter.unit, parameter.description, type_,
                          Fmi2Causality.parameter,
                          Fmi2Variability.tunable if parameter.tunable
                          else Fmi2Variability.fixed,
                          parameter.bounds, parameter.choices)

    def check_parameters(self):
        """Every declared parameter's value against its declaration; ValueError naming it."""
        for parameter in self.parameters:
            value = getattr(self, parameter.name)
            problem = parameter.problem(value)
            if problem is not None:
                raise ValueError(f"parameter {parameter.name} = {value!r} {problem}")

    def table_rows(self, table):
        """The rows of ``table`` in use: its text if set, else its numeric form."""
        return table.rows_of(self.__dict__)

    def add_input(self, name, start, unit="", description="", type_="Real", bounds=None):
        variability = Fmi2Variability.discrete if type_ != "Real" else self.input_variability
        self._declare(name, start, unit, description, type_, Fmi2Causality.input,
                      variability, bounds, None)

    def add_output(self, name, start, unit="", description="", type_="Real"):
        variability = Fmi2Variability.discrete if type_ != "Real" else self.output_variability
        self._declare(name, start, unit, description, type_, Fmi2Causality.output,
                      variability, None, None)

    def add_ports(self, ports, direction, bounds=None):
        """Register a table of :class:`ports.Port` as inputs or outputs."""
        bounds = bounds or {}
        for port in ports:
            start = {"Real": 0.0, "Boolean": False, "Integer": 0}[port.type]
            if direction == "input":
                self.add_input(port.name, start, port.unit, port.description, port.type,
                               bounds.get(port.name))
            else:
                self.add_output(port.name, start, port.unit, port.description, port.type)

    # Discrete-time FMUs (estimator, controllers, mission) keep these; the plant
    # overrides them with "continuous".
    input_variability = Fmi2Variability.discrete
    output_variability = Fmi2Variability.discrete

    # -- logging -------------------------------------------------------------
    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        """Queue a message for the host, with a shared category string.

        pythonfmu 0.7's C wrapper never releases the category and message
        objects it reads from each queued message. pythonfmu builds a new
        category string per message; one constant string per status makes that
        part of the leak a reference count on a shared object instead of ~80
        bytes per message (the message text itself still leaks upstream).
        """
        if category is None:
            category = _CATEGORY_BY_STATUS.get(status, "logAll")
        self.log_queue.append(LogMsg(status, category, msg))

    # -- checked setters -----------------------------------------------------
    def _checked_set(self, name, value):
        meta = self._meta[name]
        problem = None
        if meta["choices"] is not None:
            try:
                value = meta["choices"].name(value)
            except KeyError:
                problem = f"is not one of {meta['choices'].listing()}"
        elif meta["type"] == "Real" and not math.isfinite(value):
            problem = "is not finite"
        elif meta["type"] in ("Real", "Integer") and meta["bounds"] is not None:
            low, high = meta["bounds"]
            if (low is not None and value < low) or (high is not None and value > high):
                problem = f"is outside [{low}, {high}]"
        if problem is None:
            setattr(self, name, value)
            return
        message = (f"{meta['causality'].name} {name} = {value!r} {problem}; "
                   f"keeping {getattr(self, name)!r}")
        self.log(message, Fmi2Status.error)
        self._pending_error = message

    # -- batched variable access ------------------------------------------------
    # pythonfmu's get_real/set_real look every variable up, type-check it and call
    # a lambda per value (about 0.7 us each through fmpy). A host moves the same
    # value-reference lists every step, so each distinct list is compiled once
    # into an attrgetter (reads) or a table of (name, low, high) (writes). The
    # checks are unchanged: a wrong type raises TypeError as pythonfmu does, and
    # any value that is not finite or is out of bounds goes through
    # _checked_set, which logs it and makes the next doStep Discard.
    def _plan(self, direction, type_, vrs):
        key = (direction, type_, tuple(vrs))
        plan = self._access_plans.get(key)
        if plan is not None:
            return plan
        kind = _TYPES[type_]
        names = []
        for vr in key[2]:
            var = self.vars.get(vr)
            if var is None:
                raise KeyError(f"no variable has valueReference={vr}")
            if not isinstance(var, kind):
                raise TypeError(f"Variable with valueReference={vr} is not of type {type_}!")
            names.append(var.name)
        declared = all(name in self._meta and "." not in name
                       and self._meta[name]["choices"] is None for name in names)
        if direction == "get":
            plan = _getter(names) if declared else None
        else:
            checked = declared and type(self)._checked_set is SlaveBase._checked_set and all(
                self._meta[n]["causality"] in (Fmi2Causality.input, Fmi2Causality.parameter)
                for n in names)
            plan = [(n,) + _limits(self._meta[n]["bounds"]) for n in names] if checked else None
        self._access_plans[key] = plan
        return plan

    def get_real(self, vrs):
        plan = self._plan("get", "Real", vrs)
        if plan is None:
            return super().get_real(vrs)
        return list(map(float, plan(self)))

    def get_integer(self, vrs):
        plan = self._plan("get", "Integer", vrs)
        if plan is None:
            return super().get_integer(vrs)
        return list(map(int, plan(self)))

    def get_boolean(self, vrs):
        plan = self._plan("get", "Boolean", vrs)
        if plan is None:
            return super().get_boolean(vrs)
        return list(map(bool, plan(self)))

    def set_real(self, vrs, values):
        plan = self._plan("set", "Real", vrs)
        if plan is None:
            return super().set_real(vrs, values)
        for (name, low, high), value in zip(plan, values):
            # NaN fails both comparisons and +-inf lie outside the widest limits,
            # so only finite in-bounds values take the fast branch.
            if low <= value <= high:
                setattr(self, name, value)
            else:
                self._checked_set(name, value)
        return None

    def set_integer(self, vrs, values):
        plan = self._plan("set", "Integer", vrs)
        if plan is None:
            return super().set_integer(vrs, values)
        for (name, _, _), value in zip(plan, values):
            self._checked_set(name, value)
        return None

    def set_boolean(self, vrs, values):
        plan = self._plan("set", "Boolean", vrs)
        if plan is None:
            return super().set_boolean(vrs, values)
        for (name, _, _), value in zip(plan, values):
            self._checked_set(name, value)
        return None

    # -- guarded FMI calls ---------------------------------------------------
    def initialize(self):
        """Build the algorithm objects from the parameters. Raise ValueError on bad ones."""

    def step(self, current_time, step_size):
        """Advance one communication step."""
        raise NotImplementedError

    def exit_initialization_mode(self):
        try:
            if self._pending_error is not None:
                raise ValueError(self._pending_error)
            self.check_parameters()
            self.initialize()
        except Exception as error:  # noqa: BLE001 - must not escape into pythonfmu
            self._failed = f"initialization failed: {error}"
            self.log(f"{self.instance_name}: {self._failed}", Fmi2Status.error)
            if not isinstance(error, ValueError):  # a bug, not a bad parameter
                self.log(traceback.format_exc(), Fmi2Status.ok, "logAll")
        self._initialized = True

    def do_step(self, current_time, step_size):
        """One step; False when it could not be taken (the reason is logged)."""
        if self._failed is not None:
            self.log(f"{self.instance_name}: {self._failed}", Fmi2Status.error)
            return False
        if self._pending_error is not None:
            self.log(f"{self.instance_name}: step at t = {current_time} discarded: "
                     f"{self._pending_error}", Fmi2Status.error)
            self._pending_error = None
            return False
        try:
            self.step(current_time, step_size)
        except Exception as error:  # noqa: BLE001 - must not escape into pythonfmu
            self.log(f"{self.instance_name}: step at t = {current_time} failed: {error!r}",
                     Fmi2Status.error)
            self.log(traceback.format_exc(), Fmi2Status.ok, "logAll")
            return False
        self.step_count += 1
        return True

    # -- the seasquirt runtime's calls (fmus/runtime/fmi2_runtime.c) ----------
    # Each returns the call's fmi2Status; an exception is fmi2Error from the call.
    def _fmi2_setup_experiment(self, start_time, stop_time, tolerance):
        self.setup_experiment(start_time, stop_time, tolerance)
        return OK

    def _fmi2_enter_initialization_mode(self):
        self.enter_initialization_mode()
        return OK

    def _fmi2_exit_initialization_mode(self):
        self.exit_initialization_mode()
        return ERROR if self._failed is not None else OK

    def _fmi2_do_step(self, current_time, step_size):
        return OK if self.do_step(current_time, step_size) else ERROR

    def _fmi2_terminate(self):
        self.terminate()
        return OK

    _SETTERS = ("set_real", "set_integer", "set_boolean", "set_string")
    _GETTERS = ("get_real", "get_integer", "get_boolean", "get_string")

    def _fmi2_set(self, kind, vrs, values):
        """fmi2Set<Type>: fmi2Error when a value was rejected (kept: the last good one)."""
        earlier = self._pending_error
        self._pending_error = None
        getattr(self, self._SETTERS[kind])(vrs, values)
        rejected = self._pending_error is not None
        if not rejected or self._initialized:
            # Reported now, as this call's status; a step never repeats it.
            self._pending_error = earlier
        # else: a parameter rejected before initialization also fails
        # fmi2ExitInitializationMode, which raises the kept message.
        return ERROR if rejected else OK

    def _fmi2_get(self, kind, vrs):
        return getattr(self, self._GETTERS[kind])(vrs)

    def terminate(self):
        try:
            self.finish()
        except Exception as error:  # noqa: BLE001 - must not escape into pythonfmu
            self.log(f"{self.instance_name}: terminate failed: {error!r}", Fmi2Status.error)

    def finish(self):
        """Called at terminate: write files, release resources."""

    # -- state: everything, pickled ----------------------------------------------
    def _get_fmu_state(self):
        try:
            state = {k: v for k, v in self.__dict__.items() if k not in _NOT_STATE}
            return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as error:  # noqa: BLE001
            self.log(f"{self.instance_name}: cannot save state: {error!r}", Fmi2Status.error)
            return b""

    def _set_fmu_state(self, state):
        try:
            self.__dict__.update(pickle.loads(state))
        except Exception as error:  # noqa: BLE001
            self._pending_error = f"cannot restore state: {error!r}"
            self.log(self._pending_error, Fmi2Status.error)

    @staticmethod
    def _fmu_state_to_bytes(state):
        return state

    @staticmethod
    def _fmu_state_from_bytes(state):
        return bytes(state)

    # -- modelDescription.xml: what pythonfmu leaves out -----------------------
    default_step_size = DEFAULT_STEP_SIZE

    def to_xml(self, model_options=None):
        return complete_model_description(super().to_xml(model_options or {}), self._meta,
                                          list(self.vars.values()), self.default_step_size)


def _getter(names):
    """A function of the slave returning the attributes ``names`` as a tuple."""
    if len(names) == 1:
        single = attrgetter(names[0])
        return lambda slave: (single(slave),)
    return attrgetter(*names)


def _limits(bounds):
    """(low, high) of inclusive bounds, missing ends as the largest finite doubles."""
    low, high = bounds if bounds is not None else (None, None)
    return (-_LARGEST if low is None else max(low, -_LARGEST),
            _LARGEST if high is None else min(high, _LARGEST))
