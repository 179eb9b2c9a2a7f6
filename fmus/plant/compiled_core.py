"""The compiled six-dof core: loads the C library the build ships beside this module.

seasquirt's build generates the C (:mod:`.sixdof_c`) from the Python core's
own sources and compiles it into ``libsixdof_core.so`` in this package folder
inside the plant FMU. :func:`default_core` loads it; a build without a C
compiler ships none, and the plant then runs the Python core. The library
holds no state: each vehicle binds its own coefficient, event, input and
carried arrays (:meth:`CompiledCore.bind`, a :class:`Binding`), so plant instances in one process
share nothing but the code.
"""

import ctypes
import functools
import struct
from pathlib import Path

from .sensors import READING_PARAMETERS

__all__ = ["LIBRARY_FILE", "VARYING", "Binding", "CompiledCore", "CoreUnavailable",
           "default_core", "open_core", "shipped_path"]

# Not <module>.so: Python would take a file named after a module for its extension.
LIBRARY_FILE = "libsixdof_core.so"
_DOUBLES = ctypes.POINTER(ctypes.c_double)
# The inputs a call packs, first in the library's input list, in this order: the
# call's time and commands, the thrusts the last call ended with, and the
# sensors' gyro bias and five draws (readings' arguments of those names).
VARYING = ("time", "thrust_vertical", "thrust_port", "thrust_starboard", "tv_prev", "tp_prev",
           "ts_prev", "gyro_bias", "n_depth", "n_heading", "n_pitch", "n_roll", "n_gyro")
NO_DRAWS = (0.0,) * 5  # [-] the draws of an advance that reads no sensor


class CoreUnavailable(RuntimeError):
    """The compiled core cannot be used; the message says why."""


class CompiledCore:
    """The loaded library: its name lists and its two functions.

    ``seasquirt_sixdof_advance(coefficients, events, event_count, inputs, io)``
    runs the thrust map, the RK4 steps, the true outputs and the sensors'
    readings of one ``SixDofVehicle.advance_and_read``: ``inputs`` in the order
    of :attr:`input_layout` (:data:`VARYING`, then the states of
    :attr:`carried_names`), ``io`` the updated states then :attr:`output_names`.

    Parameters
    ----------
    path : str or Path
        The shared library (``libsixdof_core.so``).

    Raises
    ------
    CoreUnavailable
        When the file is missing, does not load, or lacks the core's symbols.
    """

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_file():
            raise CoreUnavailable(f"no compiled core at {self.path}")
        try:
            library = ctypes.CDLL(str(self.path))
            self.coefficient_names = _names(library, "seasquirt_sixdof_coefficients")
            # an array input of n doubles is listed as name[n]
            self.input_layout = tuple(_slot(name) for name in
                                      _names(library, "seasquirt_sixdof_inputs"))
            self.input_names = tuple(name for name, _ in self.input_layout)
            self.carried_names = _names(library, "seasquirt_sixdof_carried")
            self.output_names = _names(library, "seasquirt_sixdof_outputs")
            # No argtypes: every argument is a ctypes object of the C parameter's type
            # (arrays pass as pointers, the count as a c_long), and the call costs a
            # third of one that converts through argtypes.
            advance = library["seasquirt_sixdof_advance"]
            rhs = library["seasquirt_sixdof_rhs"]
        except (OSError, AttributeError, ValueError) as error:
            raise CoreUnavailable(f"{self.path} is not a loadable six-dof core: {error}") from None
        advance.restype = ctypes.c_int
        rhs.argtypes = (_DOUBLES, _DOUBLES, _DOUBLES)
        rhs.restype = None
        self._advance = advance
        self._rhs = rhs

    def __reduce__(self):  # an FMU state holds the library's path, not the handle
        return (_reopen, (str(self.path),))

    def __repr__(self):
        return f"CompiledCore({str(self.path)!r})"

    def coefficients(self, values: dict):
        """The coefficient array of one vehicle from :func:`.sixdof_rhs.rhs_values`."""
        missing = [name for name in self.coefficient_names if name not in values]
        if missing:
            raise CoreUnavailable(f"{self.path} reads coefficients {missing} the Python core "
                                  f"does not define: rebuild the FMU")
        return (ctypes.c_double * len(self.coefficient_names))(
            *[values[name] for name in self.coefficient_names])

    def bind(self, values: dict, events: tuple, constants=None, plan=()):
        """The :class:`Binding` of one vehicle: its arrays and its advance.

        ``values`` are its coefficients (:func:`.sixdof_rhs.rhs_values`),
        ``events`` its buoyancy events ((time [s], change [lbf]), ...),
        ``constants`` the inputs that stay the same for it, by name
        (``SixDofVehicle._compiled_constants``), ``plan`` the names of
        ``SixDofVehicle._step_plan``'s values.
        """
        return Binding(self, values, events, constants or {}, plan)

    def rhs(self, values: dict, arguments) -> tuple:
        """One right-hand side f(u, ..., yaw_torque) in C (tests compare it with Python's)."""
        x = (ctypes.c_double * 15)(*arguments)
        out = (ctypes.c_double * 12)()
        self._rhs(self.coefficients(values), x, out)
        return tuple(out)


class Binding:
    """One vehicle's arrays on the library, and its :meth:`advance`.

    The inputs that stay the same are written once (the plan when the duration
    changes, the sensors' constants by :meth:`bind_sensors`); a call packs the
    :data:`VARYING` inputs and the states in one struct call, and unpacks the
    states and outputs in another (a third of the cost of ctypes element assignment).
    """

    def __init__(self, core: CompiledCore, values: dict, events: tuple, constants: dict,
                 plan: tuple):
        self.coefficients = core.coefficients(values)
        self.table = (ctypes.c_double * max(1, 2 * len(events)))(
            *[number for event in events for number in event])
        self.event_count = ctypes.c_long(len(events))
        carried = len(core.carried_names)
        packed = VARYING + core.carried_names  # one pack per call
        if core.input_names[:len(packed)] != packed:
            raise CoreUnavailable(f"{core.path} takes the inputs {core.input_names}, not "
                                  f"{packed} first: rebuild the FMU")
        self.slots, offset = {}, 0
        for name, width in core.input_layout:
            self.slots[name] = (offset, width)
            offset += width
        self.inputs = (ctypes.c_double * offset)()
        self.io = (ctypes.c_double * (carried + len(core.output_names)))()
        self._function = core._advance
        self._pack = struct.Struct(f"{len(packed)}d").pack_into
        self._unpack = struct.Struct(f"{len(self.io)}d").unpack_from
        self._carried = carried
        plan = tuple(plan)
        # the plan's inputs follow each other in its order: one pack writes them
        self._plan_offset = self.slots[plan[0]][0] if plan else 0
        if plan and any(self.slots.get(name) != (self._plan_offset + k, 1)
                        for k, name in enumerate(plan)):
            raise CoreUnavailable(f"{core.path} does not take the plan {plan} in its order: "
                                  f"rebuild the FMU")
        self._pack_plan = struct.Struct(f"{len(plan)}d").pack_into
        self._duration = None  # [s] the duration whose plan the inputs hold
        unbound = (set(core.input_names) - set(packed) - set(READING_PARAMETERS)
                   - set(plan) - set(constants))
        if constants and unbound:
            raise CoreUnavailable(f"{core.path} reads inputs {sorted(unbound)} the Python core "
                                  f"does not bind: rebuild the FMU")
        self.write(constants)

    def write(self, named: dict) -> None:
        """Write inputs by name (an array input takes a tuple of its length)."""
        for name, value in named.items():
            if name not in self.slots:
                raise CoreUnavailable(f"the compiled core has no input {name!r}: rebuild "
                                      f"the FMU")
            offset, width = self.slots[name]
            if width == 1:
                self.inputs[offset] = float(value)
            else:
                self.inputs[offset:offset + width] = [float(x) for x in value]

    def bind_sensors(self, constants: tuple) -> None:
        """The sensors' constants: :func:`.sensors.readings`' trailing arguments."""
        self.write(dict(zip(READING_PARAMETERS, constants, strict=True)))

    def advance(self, vehicle, time, duration, thrust_vertical, thrust_port,
                thrust_starboard, gyro_bias=0.0, draws=NO_DRAWS) -> tuple:
        """``vehicle.advance`` in C; returns the true outputs and the readings (of the
        gyro bias and the five draws, after :meth:`bind_sensors`; else meaningless)."""
        if duration != self._duration:
            self._pack_plan(self.inputs, 8 * self._plan_offset, *vehicle._step_plan(duration))
            self._duration = duration
        inputs, io = self.inputs, self.io
        self._pack(inputs, 0, time, thrust_vertical, thrust_port, thrust_starboard,
                   *vehicle.thrust_actual, gyro_bias, *draws, *vehicle.state)
        self._function(self.coefficients, self.table, self.event_count, inputs, io)
        values = self._unpack(io)
        carried = self._carried
        vehicle.state = list(values[:carried])
        vehicle.thrust_actual = values[carried:carried + 3]
        return values[carried + 3:]


def _slot(token: str) -> tuple:
    """(name, width) of an input token: ``name`` or ``name[width]``."""
    name, _, width = token.partition("[")
    return name, int(width.rstrip("]")) if width else 1


def _names(library, symbol: str) -> tuple:
    """The space-separated names of the C string ``symbol``."""
    start = ctypes.addressof(ctypes.c_char.in_dll(library, symbol))
    return tuple(ctypes.string_at(start).decode().split())


@functools.lru_cache(maxsize=None)
def open_core(path: str) -> CompiledCore:
    """The library at ``path``, loaded once per process (instances share the code only)."""
    return CompiledCore(path)


def shipped_path(resources=None) -> Path:
    """Where the build puts the library: beside this module inside the FMU.

    ``resources`` is the FMU's resources folder (the slave's): the library is
    looked up there, under this module's package path, because a host that
    built the FMU in its own process may still hold this module as the
    builder imported it, from a folder since deleted. Without it: beside
    ``__file__``.
    """
    if resources:
        return Path(resources).joinpath(*__name__.split(".")[:-1], LIBRARY_FILE)
    return Path(__file__).resolve().with_name(LIBRARY_FILE)


def default_core(resources=None):
    """(core, "") with the library the build shipped (:func:`shipped_path`), or (None, why)."""
    try:
        return open_core(str(shipped_path(resources))), ""
    except CoreUnavailable as error:
        return None, str(error)


def _reopen(path: str) -> CompiledCore:
    """An FMU state's core: its library if still there, else the one shipped here.

    A state restored in another process (a resumed checkpoint) may find the FMU
    extracted elsewhere; its package's own library is the same build.
    """
    return open_core(path if Path(path).is_file() else str(shipped_path()))
