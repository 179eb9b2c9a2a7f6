"""Translate the float arithmetic of a few Python functions to C99, operation for operation.

The compiled six-dof core (:mod:`.sixdof_c`) is not a second copy of the
equations: its C is written by this module from the Python sources themselves
(the right-hand side template, the kinematics, the RK4 loop of ``advance``).
Every expression is emitted fully parenthesised in Python's own evaluation
order, so the C computes the same IEEE double operations in the same order.

The subset: float locals and parameters; ``+ - * /``, unary minus, one
comparison, ``x if c else y``, calls of libm functions and of other translated
functions; assignments to a name, to several names (``a = b = 0.0``), tuple
assignments (``a, b = x, y`` and ``a, b = f(...)``), ``*=`` and the like;
``if``/``elif``/``else``; ``for i in range(n)``; ``for a, b in table`` over a
*table* (a tuple of pairs, passed to C as ``const double *name, long
name_count``); an *array* (a tuple of fixed length, passed to C as ``const
double *name``) unpacked by ``a, b = name`` or passed on to a call; calls of
``math.name`` as of ``name``; ``break``; ``return`` of one value or of a tuple
(written to ``double *out``). Anything else raises :class:`TranslationError` naming the
construct and its line: the build then says the core cannot be generated.
"""

import ast
from dataclasses import dataclass

__all__ = ["TranslationError", "Call", "Translator", "c_literal", "function_to_c", "free_names"]

_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_COMPARISONS = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==",
                ast.NotEq: "!="}


class TranslationError(ValueError):
    """A construct outside the translated subset; the message names it and its line."""


@dataclass(frozen=True)
class Call:
    """How a Python callable is called from C.

    ``returns``: None for one double, n for a tuple of n (written to an out array);
    ``leading``: C arguments passed before the Python ones (``coefficients``);
    ``tables``: indices of the Python arguments that are tables;
    ``arrays``: indices of the Python arguments that are arrays (passed as pointers);
    ``arity``: the number of Python arguments the C function takes, None for any
    (``max(a, b)`` is translated, ``max(a, b, c)`` is not).
    """

    c_name: str
    returns: int | None = None
    leading: tuple = ()
    tables: tuple = ()
    arrays: tuple = ()
    arity: int | None = None


def c_literal(value) -> str:
    """A C double literal of exactly ``value`` (repr round-trips; ints become doubles)."""
    if isinstance(value, bool):
        return "1.0" if value else "0.0"
    if isinstance(value, (int, float)):
        text = repr(float(value))
        if text in ("inf", "-inf", "nan"):
            raise TranslationError(f"constant {text} has no C literal here")
        return text
    raise TranslationError(f"constant {value!r} is not a number")


class Translator:
    """Translate statements of one function body; collects the locals it assigns.

    Parameters
    ----------
    calls : dict
        Python name -> :class:`Call` of every callable the code may call.
    tables : set
        Names that are tables (tuples of pairs).
    arrays : set
        Names that are arrays (tuples of a fixed length).
    names : dict
        Python expression text (``"self._buoyancy"``) -> C identifier, for
        attributes and renamed names.
    where : str
        Names the source in error messages.
    """

    def __init__(self, calls: dict, *, tables=(), arrays=(), names=None, where="<source>"):
        self.calls = calls
        self.tables = set(tables)
        self.arrays = set(arrays)
        self.names = dict(names or {})
        self.where = where
        self.assigned = []  # double locals, first assignment order
        self.integers = []  # loop indices
        self._temporaries = 0

    # -- errors and names --------------------------------------------------------
    def fail(self, node, what):
        raise TranslationError(f"{self.where}, line {getattr(node, 'lineno', '?')}: {what} "
                               f"is outside the subset translated to C ({ast.unparse(node)!r})")

    def c_name(self, node) -> str:
        text = ast.unparse(node)
        if text in self.names:
            return self.names[text]
        if isinstance(node, ast.Name):
            return node.id
        self.fail(node, "this name")

    def _assign_name(self, node) -> str:
        if not isinstance(node, ast.Name):
            self.fail(node, "an assignment to something other than a name")
        name = self.c_name(node)
        if name not in self.assigned and name not in self.integers:
            self.assigned.append(name)
        return name

    def temporary(self) -> str:
        self._temporaries += 1
        return f"tmp_{self._temporaries}"

    # -- expressions -------------------------------------------------------------
    def expression(self, node) -> str:
        if isinstance(node, ast.Constant):
            return c_literal(node.value)
        if isinstance(node, (ast.Name, ast.Attribute)):
            if isinstance(node, ast.Name) and node.id in self.integers:
                return f"((double){node.id})"  # Python's int * float is float(int) * float
            return self.c_name(node)
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            return (f"({self.expression(node.left)} {_OPERATORS[type(node.op)]} "
                    f"{self.expression(node.right)})")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return f"(-{self.expression(node.operand)})"
        if isinstance(node, ast.Compare):
            if len(node.ops) != 1 or type(node.ops[0]) not in _COMPARISONS:
                self.fail(node, "a chained or non-arithmetic comparison")
            return (f"({self.expression(node.left)} {_COMPARISONS[type(node.ops[0])]} "
                    f"{self.expression(node.comparators[0])})")
        if isinstance(node, ast.IfExp):
            return (f"({self.truth(node.test)} ? {self.expression(node.body)} : "
                    f"{self.expression(node.orelse)})")
        if isinstance(node, ast.Call):
            call = self._call(node)
            if call.returns is not None:
                self.fail(node, "a tuple-valued call inside an expression")
            return f"{call.c_name}({', '.join(self._arguments(node, call))})"
        self.fail(node, f"the expression {type(node).__name__}")

    def truth(self, node) -> str:
        """A C condition true exactly when Python's ``bool(node)`` is."""
        if isinstance(node, ast.Name) and node.id in self.tables:
            return f"({node.id}_count > 0)"
        if isinstance(node, (ast.Compare, ast.Constant)):
            return self.expression(node)
        return f"({self.expression(node)} != 0.0)"  # a float: NaN is true in both

    def _call(self, node) -> Call:
        name = ast.unparse(node.func)  # f or math.f
        if (not isinstance(node.func, (ast.Name, ast.Attribute)) or name not in self.calls
                or node.keywords):
            self.fail(node, "a call of an unknown function or with keywords")
        return self.calls[name]

    def _arguments(self, node, call) -> list:
        if call.arity is not None and len(node.args) != call.arity:
            self.fail(node, f"a call with other than {call.arity} arguments")
        arguments = list(call.leading)
        for index, argument in enumerate(node.args):
            if index in call.tables:
                if not (isinstance(argument, ast.Name) and argument.id in self.tables):
                    self.fail(argument, "a table argument that is not a table")
                arguments += [argument.id, f"{argument.id}_count"]
            elif index in call.arrays:
                if not (isinstance(argument, ast.Name) and argument.id in self.arrays):
                    self.fail(argument, "an array argument that is not an array")
                arguments.append(self.c_name(argument))
            else:
                arguments.append(self.expression(argument))
        return arguments

    # -- statements ----------------------------------------------------------------
    def block(self, statements, indent: int) -> list:
        lines = []
        for statement in statements:
            lines += self.statement(statement, indent)
        return lines

    def statement(self, node, indent: int) -> list:
        pad = "    " * indent
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            return []  # a docstring
        if isinstance(node, ast.Assign):
            return [pad + line for line in self._assign(node)]
        if isinstance(node, ast.AugAssign) and type(node.op) in _OPERATORS:
            name = self._assign_name(node.target)
            return [f"{pad}{name} = ({name} {_OPERATORS[type(node.op)]} "
                    f"{self.expression(node.value)});"]
        if isinstance(node, ast.If):
            lines = [f"{pad}if {self.truth(node.test)} {{"] + self.block(node.body, indent + 1)
            if node.orelse:
                lines += [f"{pad}}} else {{"] + self.block(node.orelse, indent + 1)
            return lines + [f"{pad}}}"]
        if isinstance(node, ast.For) and not node.orelse:
            return self._for(node, indent)
        if isinstance(node, ast.Break):
            return [f"{pad}break;"]
        self.fail(node, f"the statement {type(node).__name__}")

    def _assign(self, node) -> list:
        value = node.value
        if len(node.targets) > 1:  # a = b = value: one evaluation, assigned to each
            if not all(isinstance(target, ast.Name) for target in node.targets):
                self.fail(node, "a chained assignment to something other than names")
            first = self._assign_name(node.targets[-1])
            lines = [f"{first} = {self.expression(value)};"]
            return lines + [f"{self._assign_name(t)} = {first};" for t in node.targets[:-1]]
        target = node.targets[0]
        if isinstance(target, ast.Name):
            return [f"{self._assign_name(target)} = {self.expression(value)};"]
        if not isinstance(target, ast.Tuple):
            self.fail(node, "this assignment target")
        names = [self._assign_name(element) for element in target.elts]
        if isinstance(value, ast.Name) and value.id in self.arrays:  # a, b = array
            return [f"{n} = {self.c_name(value)}[{k}];" for k, n in enumerate(names)]
        if isinstance(value, ast.Tuple) and len(value.elts) == len(names):
            # Python evaluates the whole right-hand side before it assigns
            temporaries = [self.temporary() for _ in names]
            lines = [f"const double {t} = {self.expression(e)};"
                     for t, e in zip(temporaries, value.elts)]
            return ["{"] + ["    " + line for line in lines] + [
                f"    {n} = {t};" for n, t in zip(names, temporaries)] + ["}"]
        if isinstance(value, ast.Call):
            call = self._call(value)
            if call.returns != len(names):
                self.fail(node, f"unpacking {len(names)} names from a call returning "
                                f"{call.returns}")
            out = self.temporary()
            arguments = ", ".join(self._arguments(value, call) + [out])
            return (["{", f"    double {out}[{call.returns}];",
                     f"    {call.c_name}({arguments});"]
                    + [f"    {n} = {out}[{k}];" for k, n in enumerate(names)] + ["}"])
        self.fail(node, "this tuple assignment")

    def _for(self, node, indent: int) -> list:
        pad = "    " * indent
        iterator = node.iter
        if (isinstance(iterator, ast.Call) and isinstance(iterator.func, ast.Name)
                and iterator.func.id == "range" and len(iterator.args) == 1
                and isinstance(node.target, ast.Name)):
            index = node.target.id
            if index not in self.integers:
                self.integers.append(index)
            bound = self.expression(iterator.args[0])
            head = [f"{pad}for ({index} = 0; {index} < (long){bound}; ++{index}) {{"]
            return head + self.block(node.body, indent + 1) + [f"{pad}}}"]
        if (isinstance(iterator, ast.Name) and iterator.id in self.tables
                and isinstance(node.target, ast.Tuple) and len(node.target.elts) == 2):
            index = f"{iterator.id}_row"
            if index not in self.integers:
                self.integers.append(index)
            first, second = (self._assign_name(element) for element in node.target.elts)
            table = iterator.id
            head = [f"{pad}for ({index} = 0; {index} < {table}_count; ++{index}) {{",
                    f"{pad}    {first} = {table}[2 * {index}];",
                    f"{pad}    {second} = {table}[2 * {index} + 1];"]
            return head + self.block(node.body, indent + 1) + [f"{pad}}}"]
        self.fail(node, "a loop other than over range(n) or over the pairs of a table")

    def declarations(self, exclude=()) -> list:
        """``double`` and ``long`` declarations of the locals assigned so far."""
        lines = [f"    long {name};" for name in self.integers]
        names = [name for name in self.assigned if name not in set(exclude)]
        for start in range(0, len(names), 8):
            lines.append("    double " + ", ".join(names[start:start + 8]) + ";")
        return lines


def function_to_c(function: ast.FunctionDef, *, c_name: str, calls: dict, tables=(),
                  arrays=(), leading_parameters=(), prelude=(), where="<source>") -> str:
    """A ``static`` C function of a Python function (see the module docstring).

    ``leading_parameters`` are C parameters before the Python ones; ``prelude``
    lines of C open the body (the coefficients read from their array).
    """
    translator = Translator(calls, tables=tables, arrays=arrays, where=where)
    parameters = list(leading_parameters)
    python_parameters = [argument.arg for argument in function.args.args]
    for name in python_parameters:
        if name in tables:
            parameters += [f"const double *{name}", f"long {name}_count"]
        else:
            parameters.append(f"const double *{name}" if name in arrays else f"double {name}")
    body = function.body
    last = body[-1]
    if not isinstance(last, ast.Return) or last.value is None:
        translator.fail(last, "a function that does not end in a return of a value")
    lines = translator.block(body[:-1], 1)
    if isinstance(last.value, ast.Tuple):
        parameters.append("double *out")
        returned = [f"    out[{k}] = {translator.expression(element)};"
                    for k, element in enumerate(last.value.elts)]
        result_type = "void"
    else:
        returned = [f"    return {translator.expression(last.value)};"]
        result_type = "double"
    for node in ast.walk(function):
        if isinstance(node, ast.Return) and node is not last:
            translator.fail(node, "a return before the end of the function")
    declarations = translator.declarations(exclude=python_parameters)
    return "\n".join([f"static {result_type} {c_name}({', '.join(parameters)})", "{"]
                     + list(prelude) + declarations + lines + returned + ["}"]) + "\n"


def free_names(function: ast.FunctionDef, known=()) -> list:
    """Names a function reads that are neither its parameters, nor assigned, nor ``known``.

    Sorted; for the right-hand side, the coefficients it reads.
    """
    bound = {argument.arg for argument in function.args.args} | set(known)
    for node in ast.walk(function):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            bound.add(node.id)
    return sorted({node.id for node in ast.walk(function)
                   if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load)
                   and node.id not in bound})
