"""The EKF's per-sample covariance arithmetic, written out once per filter shape.

The prediction's d and w rows and the Joseph update of :class:`.ekf.ExtendedKalmanFilter`
(ekf.py, "Notes") are fixed patterns over the packed index (:mod:`.ekf_packed`). As
loops over index tables, the interpreter spends more on the loop, the tuple
unpacking and the list subscripts of each entry than on its arithmetic. Here each
pattern is generated, when the filter is built, as one function of straight-line
statements whose operands are local variables (P, K and p unpacked once), as
dataclasses generate their ``__init__``: every entry is the same expression, term
for term and in the same order, as the loop it replaces, so the floats are the
same. A generated function's text is its ``source`` attribute.

The objects holding the functions pickle as their constructor's arguments (a
generated function cannot be pickled), so an FMU state with a filter in it
saves and restores as before.
"""

import math
from .ekf_model import FORWARD_ERROR, POSITION, RATE
from .ekf_packed import packed_index

__all__ = ["MeasurementUpdate", "CovariancePrediction", "CovarianceTests", "unrolled"]

_D, _W, _E = POSITION, RATE, FORWARD_ERROR


def unrolled(name: str, arguments, lines, namespace=None):
    """The function ``name(*arguments)`` whose body is ``lines``, compiled once.

    ``namespace`` holds the globals the lines read; the function's ``source``
    attribute is its text.
    """
    source = (f"def {name}({', '.join(arguments)}):\n"
              + "".join(f"    {line}\n" for line in lines))
    scope = dict(namespace or {})
    exec(compile(source, f"<unrolled {name}>", "exec"), scope)  # noqa: S102 - our own text
    function = scope[name]
    function.source = source
    return function


def _unpack(names, sequence: str) -> str:
    """The statement unpacking ``sequence`` into ``names`` (a trailing comma: any length)."""
    return f"{', '.join(names)}, = {sequence}"


class MeasurementUpdate:
    """The filter's update after the innovation (ekf.py, "Update"), H = e_d.

    With the parameters' process noise added to P's diagonal (in place: P is
    the prior), p = P[:, d], S = p_d + R and K = p / S (the held gains then
    +0.0), x += K y and the Joseph form entry by entry: entry m = (i, j)
    becomes v + ((S K_i K_j - K_i p_j) - K_j p_i).

    While the parameters are frozen their gains are +0.0, and an entry whose
    two gains are +0.0 becomes v + ((S 0 - 0 p_j) - 0 p_i) = v + 0.0 when S
    is positive and finite and p is finite: v itself unless v is a zero (-0.0
    + 0.0 is +0.0). :attr:`frozen` therefore computes only the other entries
    when those conditions hold and no held entry is zero, and every entry
    otherwise: the same floats either way, at well under half the work on the
    7- and 8-state filters (15 of 28 and 21 of 36 entries are held).

    Parameters
    ----------
    n : int
        The number of states.
    noisy : collection of int
        The states whose Q entry :attr:`adapting` adds to P's diagonal.
    noisy_frozen : collection of int
        The states whose Q entry :attr:`frozen` adds (c's with bias_when_frozen).
    held : collection of int
        The states whose gain :attr:`frozen` sets to +0.0.

    Attributes
    ----------
    adapting, frozen : function
        ``(P, Q, x, y, R) -> (the updated P as a new list, K, S)``; x is
        written in place, P's diagonal gains the noise (:func:`unrolled`).
    """

    def __init__(self, n, noisy, noisy_frozen, held):
        self.n = int(n)
        self.states = tuple(sorted(noisy)), tuple(sorted(noisy_frozen)), tuple(sorted(held))
        self.adapting = self._generate("adapting", self.states[0], ())
        self.frozen = self._generate("frozen", self.states[1], self.states[2])

    def _generate(self, name, noisy, held):
        n = self.n
        index = packed_index(n)
        entries = [(i, j) for i in range(n) for j in range(i, n)]
        column = [f"v{index[_D][j]}" for j in range(n)]  # p = P[:, d]
        lines = [f"P[{index[i][i]}] += Q[{i}]" for i in noisy]
        lines += [_unpack([f"v{m}" for m in range(len(entries))], "P"),
                  _unpack([f"x{i}" for i in range(n)], "x"),
                  f"S = {column[_D]} + R"]
        lines += [f"k{i} = {column[i]} / S" for i in range(n)]
        lines += [f"k{i} = 0.0" for i in held]
        lines.append(f"x[:] = [{', '.join(f'x{i} + k{i} * y' for i in range(n))}]")
        gains = f"[{', '.join(f'k{i}' for i in range(n))}]"
        updated = [f"v{m} + ((S * (k{i} * k{j}) - k{i} * {column[j]}) - k{j} * {column[i]})"
                   for m, (i, j) in enumerate(entries)]
        kept = [m for m, (i, j) in enumerate(entries) if i in held and j in held]
        if kept:
            lines += [f"if (0.0 < S < inf and isfinite(sum(({', '.join(column)},)))"
                      f" and 0.0 not in ({', '.join(f'v{m}' for m in kept)},)):",
                      "    return [" + ", ".join(f"v{m}" if m in kept else entry
                                                 for m, entry in enumerate(updated))
                      + f"], {gains}, S"]
        lines.append(f"return [{', '.join(updated)}], {gains}, S")
        return unrolled(name, ("P", "Q", "x", "y", "R"), lines,
                        {"inf": math.inf, "isfinite": math.isfinite})

    def __reduce__(self):
        return type(self), (self.n,) + self.states


class CovariancePrediction:
    """The covariance part of the filter's ``predict`` without the thruster lag (ekf.py, "Notes").

    With m_d = P g_d and m_w = P g_w over the nonzero entries of the Jacobian's
    rows g_d = [F+c, 0, 0, 0, b1, 1, T (, -b1)] and g_w = [0, w, w|w|, F+c, b2,
    0, a1 + 2 a2 |w| (, -b2)], P's d and w rows and columns become m_d and m_w
    outside the d, w block and the block g . m plus Q_d, Q_w: P is written in
    place. The e_f column (, ...) enters only while the command is past the
    forward dead band, last in every sum.

    Parameters
    ----------
    n : int
        The number of states (7, or 8 with e_f).

    Attributes
    ----------
    inactive : function
        ``(P, Q, forcing, b1, T, g_w, g_ww, b2, g_66)``: without the e_f column.
    active : function or None
        The same with ``e_d, e_w`` (the e_f column) last; None without e_f.
    """

    def __init__(self, n):
        self.n = int(n)
        arguments = ("P", "Q", "forcing", "b1", "T", "g_w", "g_ww", "b2", "g_66")
        self.inactive = unrolled("inactive", arguments, self._lines(False))
        self.active = (unrolled("active", arguments + ("e_d", "e_w"), self._lines(True))
                       if n > _E else None)

    def _lines(self, active: bool):
        n = self.n
        index = packed_index(n)
        row_d = [("forcing", 0), ("b1", 4), ("", _D), ("T", _W)]
        row_w = [("g_w", 1), ("g_ww", 2), ("forcing", 3), ("b2", 4), ("g_66", _W)]
        if active:
            row_d.append(("e_d", _E))
            row_w.append(("e_w", _E))

        def dot(row, column):
            """g . column over the row's nonzero entries, in the row's order."""
            return " + ".join(f"{factor} * {column(k)}" if factor else column(k)
                              for factor, k in row)

        lines = [_unpack([f"v{m}" for m in range(n * (n + 1) // 2)], "P")]
        for name, row in (("d", row_d), ("w", row_w)):
            lines += [f"{name}{j} = {dot(row, lambda k, j=j: f'v{index[k][j]}')}"
                      for j in range(n)]
        for i in range(n):
            if i not in (_D, _W):
                lines += [f"P[{index[_D][i]}] = d{i}", f"P[{index[_W][i]}] = w{i}"]
        lines += [f"P[{index[_D][_D]}] = {dot(row_d, lambda k: f'd{k}')} + Q[{_D}]",
                  f"P[{index[_D][_W]}] = {dot(row_d, lambda k: f'w{k}')}",
                  f"P[{index[_W][_W]}] = {dot(row_w, lambda k: f'w{k}')} + Q[{_W}]"]
        return lines

    def __reduce__(self):
        return type(self), (self.n,)


class CovarianceTests:
    """The guards' tests of a finite packed P (ekf_guards.py).

    Parameters
    ----------
    n : int
        The number of states.

    Attributes
    ----------
    nonpositive_diagonal : function
        ``P -> bool``: True when a diagonal entry is <= 0 (``min`` of them <= 0,
        as comparisons of constant subscripts: the builtin's call costs about
        twice as much).
    positive_definite : function
        ``P -> bool``: :func:`.ekf_packed.cholesky_succeeds` written out, L's
        entries in locals; each of its ``sum(map(mul, a, b))`` is ``0.0 + a0 b0 +
        a1 b1 + ...``, the additions Python 3.11's ``sum`` makes (from its int 0,
        left to right), so every pivot is the same float (about a seventh of
        the loops' instructions).
    """

    def __init__(self, n):
        self.n = int(n)
        index = packed_index(n)
        self.nonpositive_diagonal = unrolled("nonpositive_diagonal", ("P",), [
            f"return not ({' and '.join(f'P[{index[i][i]}] > 0.0' for i in range(n))})"])

        def minus_dot(entry, i, j):
            """P[i, j] - sum(L[i][k] L[j][k] for k < j), as cholesky_succeeds has it."""
            if not j:
                return f"v{entry}"  # v - 0 is v
            return f"(v{entry} - (0.0 + {' + '.join(f'l{i}_{k} * l{j}_{k}' for k in range(j))}))"

        lines = [_unpack([f"v{m}" for m in range(n * (n + 1) // 2)], "P")]
        for j in range(n):
            lines += [f"pivot = {minus_dot(index[j][j], j, j)}",
                      "if not pivot > 0.0:  # also catches NaN",
                      "    return False",
                      "root = sqrt(pivot)"]
            lines += [f"l{i}_{j} = {minus_dot(index[i][j], i, j)} / root" for i in range(j + 1, n)]
        self.positive_definite = unrolled("positive_definite", ("P",), lines + ["return True"],
                                          {"sqrt": math.sqrt})

    def __reduce__(self):
        return type(self), (self.n,)
