"""The compiled six-dof core's C source, generated from the Python core's own code.

Nothing here restates an equation. :func:`c_source` translates, operation for
operation (:mod:`.c_translation`):

- the right-hand side template of :mod:`.sixdof_rhs` with every term kept
  (``rhs_source(FULL_FOLD)``), its coefficients read from an array in the
  order of :data:`COEFFICIENTS` (the template's free names);
- ``kinematics_from_trig`` (:mod:`..common.kinematics`) and
  ``buoyancy_change_at`` (:mod:`.disturbances`), which it calls;
- the statements of :meth:`.sixdof.SixDofVehicle.advance` from its thrust map
  (``static_thrust_of`` of :mod:`.thrusters`) to the end of its RK4 loop, with
  the thrust lag, the wave and the buoyancy events inside it; then
  ``true_outputs_of`` (:mod:`.sixdof`, with ``down_rate`` and ``wrap_deg``) and
  the sensors' ``readings`` (:mod:`.sensors`) of those outputs, all as
  ``seasquirt_sixdof_advance``. Its inputs are the names those statements read
  and do not assign (the generator finds them, and checks that the states are
  the only names they update of those assigned before them), then the sensors'
  constants; :data:`.compiled_core.VARYING` and the states come first, packed
  by one call per sample.

The library also exports ``seasquirt_sixdof_rhs`` (one right-hand side, for the
tests) and the three name lists, which :mod:`.compiled_core` checks on loading.
seasquirt's build compiles the source with :data:`C_FLAGS` into the plant FMU
(``fmus.toml``: ``c_library``); see the plant readme, "Compiled core".
"""

import ast
import inspect
import math
import textwrap

from ..common import angles, kinematics
from . import disturbances, sensors, sixdof, thrusters
from .c_translation import (Call, Translator, TranslationError, c_literal, free_names,
                            function_to_c)
from .compiled_core import LIBRARY_FILE, VARYING
from .sixdof_rhs import FULL_FOLD, rhs_source

__all__ = ["LIBRARY_FILE", "C_FLAGS", "COEFFICIENTS", "c_source"]

# Same floats as Python's: no contraction of a * b + c into one FMA (GCC contracts
# by default where the target has FMA), no value-changing optimisation, and sin and
# cos called as the libm functions Python calls (GCC would otherwise merge the
# sin and cos of one angle into one sincos call, another libm entry point).
C_FLAGS = ("-O2", "-std=c99", "-ffp-contract=off", "-fno-fast-math",
           "-fno-builtin-sin", "-fno-builtin-cos")
_LIBM = {"sin": Call("sin"), "cos": Call("cos"), "tanh": Call("tanh"), "abs": Call("fabs")}
_RHS_ARITY = 15  # (u, v, w, p, q, r, depth, phi, theta, psi, t_v, t_p, t_s, buoyancy, yaw_torque)
_EXPORT = '__attribute__((visibility("default")))'
_STATES = ("u", "v", "w", "p", "q", "r", "n", "e", "d", "phi", "theta", "psi")
# the thrust constants the thrust map reads: arrays of static_thrust_constants' length
_ARRAYS = dict.fromkeys(("constants_v", "constants_p", "constants_s"),
                        len(thrusters.static_thrust_constants(thrusters.ThrusterParameters())))
# true_outputs_of's results, in its order, by their plant output names
_TRUE_OUTPUTS = ("depth", "depth_rate", "heading", "yaw_rate", "pitch", "roll", "surge_speed",
                 "north", "east")
_SENSED = tuple(name for name in VARYING if name == "gyro_bias" or name.startswith("n_"))
_OUTPUTS = ("tv0", "tp0", "ts0") + _TRUE_OUTPUTS + tuple(
    f"{name}_measured" for name in ("depth", "heading", "pitch", "roll", "yaw_rate"))


def _function(source: str, name: str) -> ast.FunctionDef:
    for node in ast.walk(ast.parse(textwrap.dedent(source))):
        if isinstance(node, ast.FunctionDef) and node.name == name:
            return node
    raise TranslationError(f"no function {name} in the source given")


def _rhs_function() -> ast.FunctionDef:
    return _function(rhs_source(FULL_FOLD), "rhs")


COEFFICIENTS = tuple(free_names(_rhs_function(), known=("sin", "cos", "tanh", "abs",
                                                         "kinematics_from_trig")))


def _advance_parts():
    """(the translated statements, the input names, the carried names) of
    ``SixDofVehicle.advance``: from its first thrust map to the end of its RK4 loop."""
    advance = _function(inspect.getsource(sixdof.SixDofVehicle.advance), "advance")
    where = "SixDofVehicle.advance"
    body = advance.body
    starts = [k for k, statement in enumerate(body) if any(
        isinstance(node, ast.Call) and ast.unparse(node.func) == "static_thrust_of"
        for node in ast.walk(statement))]
    loops = [k for k, statement in enumerate(body) if isinstance(statement, ast.For)]
    if not starts or len(loops) != 1 or loops[0] < starts[0]:
        raise TranslationError(f"{where}: expected the thrust map, then one RK4 loop")
    region = body[starts[0]:loops[0] + 1]
    plans = [statement for statement in body[:starts[0]] if isinstance(statement, ast.Assign)
             and ast.unparse(statement.value) == "self._step_plan(duration)"]
    if len(plans) != 1 or tuple(ast.unparse(t) for t in plans[0].targets[0].elts) != sixdof.PLAN:
        raise TranslationError(f"{where}: the plan is not unpacked into {sixdof.PLAN}")
    before = {node.id for statement in body[:starts[0]] for node in ast.walk(statement)
              if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)}
    nodes = [node for statement in region for node in ast.walk(statement)]
    stored = {node.id for node in nodes
              if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)}
    read = {ast.unparse(node) for node in nodes
            if (isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load))
            or (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name))}
    read -= {"rhs", "sin", "buoyancy_change_at", "static_thrust_of", "events", "self", "range"}
    carried = tuple(name for name in _STATES if name in stored & before)
    if set(carried) != stored & before or carried != _STATES:
        raise TranslationError(f"{where}: the translated statements update "
                               f"{sorted(stored & before)}, not the states {_STATES}")
    inputs = read - stored
    if not set(VARYING) <= inputs | set(_SENSED):
        raise TranslationError(f"{where}: the statements read {sorted(inputs)}, not all of "
                               f"{VARYING}")
    return region, tuple(sorted(inputs - set(VARYING))), carried


def _c_name(name: str) -> str:
    return name.replace(".", "_")  # self._buoyancy -> self__buoyancy


def _python_semantics() -> list:
    """C of the Python builtins the translated code calls, with Python's results.

    ``max(a, b)`` is ``b`` only when ``b > a`` (so max(-0.0, 0.0) is -0.0 and a
    NaN first stays), ``min`` alike with ``<``: not C's fmax and fmin.
    ``math.degrees(x)`` is CPython's ``x * (180.0 / pi)``. ``math.floor`` is C's
    floor: the same value for a finite argument (Python's int of it converts
    back exactly); the plant checks its outputs finite before they reach it.
    """
    return ["static double py_max(double a, double b) { return b > a ? b : a; }",
            "static double py_min(double a, double b) { return b < a ? b : a; }",
            f"static double py_degrees(double x) {{ return x * {c_literal(180.0 / math.pi)}; }}",
            ""]


def _translated(module_function, c_name, calls, **options) -> str:
    function = _function(inspect.getsource(module_function), module_function.__name__)
    return function_to_c(function, c_name=c_name, calls=calls, where=module_function.__name__,
                         **options)


def c_source() -> str:
    """The C99 source of the compiled core (module docstring)."""
    calls = dict(_LIBM, kinematics_from_trig=Call("kinematics_from_trig", returns=6),
                 buoyancy_change_at=Call("buoyancy_change_at", tables=(0,)),
                 rhs=Call("sixdof_rhs", returns=12, leading=("coefficients",)),
                 static_thrust_of=Call("static_thrust_of", arrays=(1,)),
                 down_rate=Call("down_rate"), wrap_deg=Call("wrap_deg"),
                 wrap_period=Call("wrap_period"))
    calls.update({f"math.{name}": call for name, call in _LIBM.items() if name != "abs"})
    calls.update({"math.fmod": Call("fmod"), "math.floor": Call("floor"),
                  "math.degrees": Call("py_degrees", arity=1), "max": Call("py_max", arity=2),
                  "min": Call("py_min", arity=2)})
    helpers = [_translated(kinematics.kinematics_from_trig, "kinematics_from_trig", calls),
               _translated(disturbances.buoyancy_change_at, "buoyancy_change_at", calls,
                           tables=("events",)),
               _translated(thrusters.static_thrust_of, "static_thrust_of", calls,
                           arrays=("constants",)),
               _translated(kinematics.down_rate, "down_rate", calls),
               _translated(angles.wrap_period, "wrap_period", calls),
               _translated(angles.wrap_deg, "wrap_deg", calls),
               _translated(sixdof.true_outputs_of, "true_outputs_of", calls),
               _translated(sensors.readings, "readings", calls)]
    rhs_c = function_to_c(
        _rhs_function(), c_name="sixdof_rhs", calls=calls,
        leading_parameters=("const double *coefficients",),
        prelude=[f"    const double {name} = coefficients[{k}];"
                 for k, name in enumerate(COEFFICIENTS)],
        where="the right-hand side template")
    region, bound, carried = _advance_parts()
    if not set(sixdof.PLAN) <= set(bound):
        raise TranslationError(f"SixDofVehicle.advance: the loop does not read the plan "
                               f"{sixdof.PLAN}")
    # the plan in its order, so that one pack writes it when the duration changes
    # the states after VARYING: one pack writes both per call
    inputs = (VARYING + carried + sixdof.PLAN
              + tuple(name for name in bound if name not in sixdof.PLAN)
              + tuple(sensors.READING_PARAMETERS))
    translator = Translator(calls, tables=("events",), arrays=_ARRAYS,
                            names={name: _c_name(name) for name in inputs if "." in name},
                            where="SixDofVehicle.advance")
    body = translator.block(region, 1)
    arguments = ", ".join(f"x[{k}]" for k in range(_RHS_ARITY))
    tokens = [f"{name}[{_ARRAYS[name]}]" if name in _ARRAYS else name for name in inputs]
    true_arguments = [argument.arg for argument in _function(
        inspect.getsource(sixdof.true_outputs_of), "true_outputs_of").args.args]
    reading_arguments = [argument.arg for argument in _function(
        inspect.getsource(sensors.readings), "readings").args.args]
    # readings' true values: true_outputs_of's results of the same names
    reading_c = [f"true_values[{_TRUE_OUTPUTS.index(name)}]" if name in _TRUE_OUTPUTS
                 else _c_name(name) for name in reading_arguments]
    lines = [
        "/* The compiled six-dof core, generated by seasquirt_fmus.plant.sixdof_c from the",
        " * Python core's sources (the right-hand side template, the kinematics, the thrust",
        " * map and RK4 loop of SixDofVehicle.advance, the true outputs, the sensors'",
        " * readings). Do not edit: regenerate. */",
        "#include <math.h>", "",
        f"{_EXPORT} const char seasquirt_sixdof_coefficients[] = \"{' '.join(COEFFICIENTS)}\";",
        f"{_EXPORT} const char seasquirt_sixdof_inputs[] = \"{' '.join(tokens)}\";",
        f"{_EXPORT} const char seasquirt_sixdof_carried[] = \"{' '.join(carried)}\";",
        f"{_EXPORT} const char seasquirt_sixdof_outputs[] = \"{' '.join(_OUTPUTS)}\";", "",
        *_python_semantics(), *helpers, rhs_c,
        f"{_EXPORT} void seasquirt_sixdof_rhs(const double *coefficients, const double *x, "
        f"double *out)",
        "{", f"    sixdof_rhs(coefficients, {arguments}, out);", "}", "",
        f"{_EXPORT} int seasquirt_sixdof_advance(const double *coefficients, "
        f"const double *events, long events_count, const double *inputs, double *io)",
        "{"]
    offset = 0
    for name in inputs:
        if name in _ARRAYS:
            lines.append(f"    const double *{name} = inputs + {offset};")
            offset += _ARRAYS[name]
        else:
            kind = "double" if name in carried else "const double"  # the states change
            lines.append(f"    {kind} {_c_name(name)} = inputs[{offset}];")
            offset += 1
    lines += ["    double true_values[9], sensed[5];"]
    lines += translator.declarations(exclude=carried)
    lines += body
    lines += [f"    io[{k}] = {name};" for k, name in enumerate(carried)]
    # the outputs: SixDofVehicle.thrust_actual, true_outputs(), then the sensors' readings
    lines += [f"    true_outputs_of({', '.join(true_arguments)}, true_values);",
              f"    readings({', '.join(reading_c)}, sensed);"]
    results = ["tv0", "tp0", "ts0"] + [f"true_values[{k}]" for k in range(9)] + [
        f"sensed[{k}]" for k in range(5)]
    lines += [f"    io[{len(carried) + k}] = {value};" for k, value in enumerate(results)]
    lines += ["    return 0;", "}", ""]
    return "\n".join(lines)
