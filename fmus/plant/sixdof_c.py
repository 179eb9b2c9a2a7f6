"""The compiled six-dof core's C source, generated from the Python core's own code.

Nothing here restates an equation. :func:`c_source` translates, operation for
operation (:mod:`.c_translation`):

- the right-hand side template of :mod:`.sixdof_rhs` with every term kept
  (``rhs_source(FULL_FOLD)``), its coefficients read from an array in the
  order of :data:`COEFFICIENTS` (the template's free names);
- ``kinematics_from_trig`` (:mod:`..common.kinematics`) and
  ``buoyancy_change_at`` (:mod:`.disturbances`), which it calls;
- the RK4 loop of :meth:`.sixdof.SixDofVehicle.advance`, the thrust lag, the
  wave and the buoyancy events inside it, as ``seasquirt_sixdof_advance``.
  Its inputs and carried values are the two tuples ``advance`` passes to the
  compiled core, in that order; the generator checks that they are exactly the
  names the loop reads and the names it both reads and updates.

The library also exports ``seasquirt_sixdof_rhs`` (one right-hand side, for the
tests) and the three name lists, which :mod:`.compiled_core` checks on loading.
seasquirt's build compiles the source with :data:`C_FLAGS` into the plant FMU
(``fmus.toml``: ``c_library``); see the plant readme, "Compiled core".
"""

import ast
import inspect
import textwrap

from ..common import kinematics
from . import disturbances, sixdof
from .c_translation import Call, Translator, TranslationError, free_names, function_to_c
from .compiled_core import LIBRARY_FILE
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
    """(the RK4 loop, the input names, the carried names) of ``SixDofVehicle.advance``."""
    advance = _function(inspect.getsource(sixdof.SixDofVehicle.advance), "advance")
    loops = [node for node in ast.walk(advance) if isinstance(node, ast.For)]
    calls = [node for node in ast.walk(advance) if isinstance(node, ast.Assign)
             and isinstance(node.value, ast.Call) and isinstance(node.value.func, ast.Name)
             and node.value.func.id == "compiled"]
    where = "SixDofVehicle.advance"
    if len(loops) != 1 or len(calls) != 1:
        raise TranslationError(f"{where}: expected one RK4 loop and one call of the compiled "
                               f"core, found {len(loops)} and {len(calls)}")
    loop, call = loops[0], calls[0]
    inputs, carried = (tuple(ast.unparse(element) for element in argument.elts)
                       for argument in call.value.args)
    if tuple(ast.unparse(element) for element in call.targets[0].elts) != carried:
        raise TranslationError(f"{where}: the compiled core's results are unpacked into other "
                               f"names than the carried values it is given")
    before = set()
    for statement in advance.body:
        if isinstance(statement, ast.If) and any(node is call for node in ast.walk(statement)):
            break
        before |= {node.id for node in ast.walk(statement)
                   if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)}
    stored = {node.id for node in ast.walk(loop)
              if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)}
    read = {ast.unparse(node) for node in ast.walk(loop)
            if (isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load))
            or (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name))}
    read -= {"rhs", "sin", "buoyancy_change_at", "events", "self", "range"}
    expected_inputs = read - stored
    expected_carried = stored & before
    if set(inputs) != expected_inputs or set(carried) != expected_carried:
        raise TranslationError(
            f"{where}: the compiled core is given inputs {sorted(inputs)} and carried values "
            f"{sorted(carried)}, but the loop reads {sorted(expected_inputs)} and updates "
            f"{sorted(expected_carried)}")
    return loop, inputs, carried


def _c_name(name: str) -> str:
    return name.replace(".", "_")  # self._buoyancy -> self__buoyancy


def c_source() -> str:
    """The C99 source of the compiled core (module docstring)."""
    calls = dict(_LIBM, kinematics_from_trig=Call("kinematics_from_trig", returns=6),
                 buoyancy_change_at=Call("buoyancy_change_at", tables=(0,)),
                 rhs=Call("sixdof_rhs", returns=12, leading=("coefficients",)))
    kinematics_c = function_to_c(
        _function(inspect.getsource(kinematics.kinematics_from_trig), "kinematics_from_trig"),
        c_name="kinematics_from_trig", calls=calls, where="kinematics_from_trig")
    events_c = function_to_c(
        _function(inspect.getsource(disturbances.buoyancy_change_at), "buoyancy_change_at"),
        c_name="buoyancy_change_at", calls=calls, tables=("events",),
        where="buoyancy_change_at")
    rhs_c = function_to_c(
        _rhs_function(), c_name="sixdof_rhs", calls=calls,
        leading_parameters=("const double *coefficients",),
        prelude=[f"    const double {name} = coefficients[{k}];"
                 for k, name in enumerate(COEFFICIENTS)],
        where="the right-hand side template")
    loop, inputs, carried = _advance_parts()
    translator = Translator(calls, tables=("events",),
                            names={name: _c_name(name) for name in inputs if "." in name},
                            where="SixDofVehicle.advance")
    body = translator.statement(loop, 1)
    arguments = ", ".join(f"x[{k}]" for k in range(_RHS_ARITY))
    lines = [
        "/* The compiled six-dof core, generated by seasquirt_fmus.plant.sixdof_c from the",
        " * Python core's sources (the right-hand side template, the kinematics, the RK4",
        " * loop of SixDofVehicle.advance). Do not edit: regenerate. */",
        "#include <math.h>", "",
        f"{_EXPORT} const char seasquirt_sixdof_coefficients[] = \"{' '.join(COEFFICIENTS)}\";",
        f"{_EXPORT} const char seasquirt_sixdof_inputs[] = \"{' '.join(inputs)}\";",
        f"{_EXPORT} const char seasquirt_sixdof_carried[] = \"{' '.join(carried)}\";", "",
        kinematics_c, events_c, rhs_c,
        f"{_EXPORT} void seasquirt_sixdof_rhs(const double *coefficients, const double *x, "
        f"double *out)",
        "{", f"    sixdof_rhs(coefficients, {arguments}, out);", "}", "",
        f"{_EXPORT} int seasquirt_sixdof_advance(const double *coefficients, "
        f"const double *events, long events_count, const double *inputs, double *carried)",
        "{"]
    lines += [f"    const double {_c_name(name)} = inputs[{k}];" for k, name in enumerate(inputs)]
    lines += [f"    double {name} = carried[{k}];" for k, name in enumerate(carried)]
    lines += translator.declarations(exclude=carried)
    lines += body
    lines += [f"    carried[{k}] = {name};" for k, name in enumerate(carried)]
    lines += ["    return 0;", "}", ""]
    return "\n".join(lines)
