"""Every use of fmpy's private API, in one module, each checked by tests/integration/test_fmpy_api.py.

The project relies on two things fmpy does not document, tested with fmpy 0.3.20 ... 0.3.32
(pyproject.toml bounds the version below 0.4):

* ``FMU2Slave._functions``: the ctypes functions by FMI name, which the master's
  step loop calls directly with preallocated buffers (fmpy's public
  ``setReal``/``getReal`` build new ctypes arrays per call and raise on any status
  above fmi2Warning) -- :func:`raw_functions`;
* ``fmpy.ssp.simulation``'s module functions ``set_value``, ``instantiate_fmu``,
  ``do_step`` and ``get_value`` (and its component and connector objects), which
  :func:`ssp_runner_fixes` wraps for one run of ``simulate_ssp``.

If fmpy changes either, :func:`problems` says what is gone and the test fails.
"""

from __future__ import annotations

import contextlib
import inspect

from .start_values import choice_items

__all__ = ["raw_functions", "ssp_runner_fixes", "problems", "SSP_SIGNATURES"]

# fmpy.ssp.simulation function -> the leading parameters the wrappers pass on.
SSP_SIGNATURES = {"set_value": ("component", "name", "value"),
                  "instantiate_fmu": ("component", "ssp_unzipdir", "start_time"),
                  "do_step": ("component", "time", "step_size"),
                  "get_value": ("component", "name")}
RAW_FUNCTIONS = ("fmi2SetReal", "fmi2GetReal", "fmi2SetInteger", "fmi2GetInteger",
                 "fmi2SetBoolean", "fmi2GetBoolean", "fmi2DoStep")


def raw_functions(fmu) -> dict:
    """{FMI function name: ctypes function} of an instantiated fmpy FMU2Slave."""
    return fmu._functions


def problems(fmu=None) -> list:
    """What of the private API this module uses is missing in the installed fmpy."""
    from fmpy.ssp import simulation

    found = []
    for name, parameters in SSP_SIGNATURES.items():
        function = getattr(simulation, name, None)
        if function is None:
            found.append(f"fmpy.ssp.simulation.{name} is gone")
            continue
        actual = tuple(inspect.signature(function).parameters)[:len(parameters)]
        if actual != parameters:
            found.append(f"fmpy.ssp.simulation.{name}{actual} is not {name}{parameters}")
    if fmu is not None:
        functions = getattr(fmu, "_functions", None)
        if not isinstance(functions, dict):
            found.append("FMU2Slave._functions is gone")
        else:
            found += [f"FMU2Slave._functions has no {n}" for n in RAW_FUNCTIONS
                      if n not in functions]
    return found


@contextlib.contextmanager
def ssp_runner_fixes(sources: dict | None, exact_time: bool):
    """Patch fmpy.ssp.simulation for one run; restore it after.

    * ``set_value`` also sets String variables (fmpy raises on them), reads an
      SSV Boolean literal as such (fmpy compares it with 0.0, so "false" is True)
      and sets an Enumeration given by its item's name (an ``ssv:Enumeration``;
      fmpy would ``int()`` the name) with fmi2SetInteger of the item's value.
    * With ``sources`` ({(component, input): (component, output)}), the first
      ``do_step`` of each component gets the inputs a Jacobi host should give it:
      every source's output after initialization (snapshot before any step), as
      libcosim and our master do, instead of the runner's placeholder 0.0.
    * With ``exact_time``, ``doStep`` gets t_n = n h from the step count (the runner
      passes the accumulated sum t + h + h ..., e.g. 19.999999999999996 for 20).
    """
    from fmpy.ssp import simulation

    original_set_value = simulation.set_value
    original_instantiate = simulation.instantiate_fmu
    original_do_step = simulation.do_step
    instances = {}  # component name -> fmpy's component object
    snapshot = {}  # (component, output) -> value after initialization
    stepped = set()

    def set_value(component, name, value):
        variable = component.variables[name]
        items = dict(choice_items(variable) or ())
        if variable.type == "String":
            component.fmu.setString([variable.valueReference], [str(value)])
        elif variable.type == "Boolean" and isinstance(value, str):
            component.fmu.setBoolean([variable.valueReference], [value.strip() in ("true", "1")])
        elif items and isinstance(value, str) and not value.strip().lstrip("-").isdigit():
            # an ssv:Enumeration carries the item's name; fmpy would int() it
            if value.strip() not in items:
                raise ValueError(f"{component.name}.{name} = {value!r} is not one of "
                                 + ", ".join(f"{n!r} ({v})" for n, v in items.items()))
            component.fmu.setInteger([variable.valueReference], [items[value.strip()]])
        else:
            original_set_value(component, name, value)

    def instantiate_fmu(component, *args, **kwargs):
        original_instantiate(component, *args, **kwargs)
        instances[component.name] = component

    def do_step(component, time, step_size):
        if sources is not None and component.name not in stepped:
            if not snapshot:
                for source in set(sources.values()):
                    snapshot[source] = simulation.get_value(instances[source[0]], source[1])
            for connector in component.connectors:
                source = sources.get((component.name, connector.name))
                if connector.kind == "input" and source is not None:
                    connector.value = snapshot[source]
            stepped.add(component.name)
        if exact_time:
            time = round(time / step_size) * step_size
        original_do_step(component, time, step_size)

    simulation.set_value = set_value
    simulation.instantiate_fmu = instantiate_fmu
    simulation.do_step = do_step
    try:
        yield
    finally:
        simulation.set_value = original_set_value
        simulation.instantiate_fmu = original_instantiate
        simulation.do_step = original_do_step


