"""The compiled six-dof core: loads the C library the build ships beside this module.

seasquirt's build generates the C (:mod:`.sixdof_c`) from the Python core's
own sources and compiles it into ``libsixdof_core.so`` in this package folder
inside the plant FMU. :func:`default_core` loads it; a build without a C
compiler ships none, and the plant then runs the Python core. The library
holds no state: each vehicle binds its own coefficient, event, input and
carried arrays (:meth:`CompiledCore.bind`), so plant instances in one process
share nothing but the code.
"""

import ctypes
import functools
import struct
from pathlib import Path

__all__ = ["LIBRARY_FILE", "CompiledCore", "CoreUnavailable", "default_core", "open_core",
           "shipped_path"]

# Not <module>.so: Python would take a file named after a module for its extension.
LIBRARY_FILE = "libsixdof_core.so"
_DOUBLES = ctypes.POINTER(ctypes.c_double)


class CoreUnavailable(RuntimeError):
    """The compiled core cannot be used; the message says why."""


class CompiledCore:
    """The loaded library: its name lists and its two functions.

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
            self.input_names = _names(library, "seasquirt_sixdof_inputs")
            self.carried_names = _names(library, "seasquirt_sixdof_carried")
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

    def bind(self, values: dict, events: tuple):
        """A function ``advance(inputs, carried) -> carried`` (a tuple) for one vehicle.

        ``values`` are its coefficients (:func:`.sixdof_rhs.rhs_values`),
        ``events`` its buoyancy events ((time [s], change [lbf]), ...). The
        inputs and carried values are the tuples ``SixDofVehicle.advance`` passes,
        in the order of :attr:`input_names` and :attr:`carried_names`.
        """
        coefficients = self.coefficients(values)
        table = (ctypes.c_double * max(1, 2 * len(events)))(
            *[number for event in events for number in event])
        event_count = ctypes.c_long(len(events))
        inputs = (ctypes.c_double * len(self.input_names))()
        carried = (ctypes.c_double * len(self.carried_names))()
        function = self._advance
        # struct packs and unpacks the doubles in one call each (the arrays are buffers):
        # a third of the cost of a ctypes slice assignment per element
        pack_inputs = struct.Struct(f"{len(self.input_names)}d").pack_into
        carried_form = struct.Struct(f"{len(self.carried_names)}d")
        pack_carried, unpack_carried = carried_form.pack_into, carried_form.unpack_from

        def advance(input_values, carried_values):
            pack_inputs(inputs, 0, *input_values)
            pack_carried(carried, 0, *carried_values)
            function(coefficients, table, event_count, inputs, carried)
            return unpack_carried(carried)

        return advance

    def rhs(self, values: dict, arguments) -> tuple:
        """One right-hand side f(u, ..., yaw_torque) in C (tests compare it with Python's)."""
        x = (ctypes.c_double * 15)(*arguments)
        out = (ctypes.c_double * 12)()
        self._rhs(self.coefficients(values), x, out)
        return tuple(out)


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
