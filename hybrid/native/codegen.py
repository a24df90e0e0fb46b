"""Sympy expressions of a compiled automaton -> Python source of its dispatchers.

The numba kernel evaluates one run at a time, so every expression of the file is
printed as *scalar* code, in six dispatchers with the C signature of
:func:`hybrid.native.cache.cfunc_signature` (compiled as C callbacks; the kernel
calls them by address):

* ``flow(q, t, w, ox, o_r, op, out)`` writes dx/dt of mode q at ``w[out:]``;
* ``guard(k, ...)`` and ``guard_rate(k, ...)`` return g_k and dg_k/dt along the
  source mode's flow;
* ``provided(k, ...)`` and ``invariant(q, ...)`` return 1 where the condition holds
  (also where there is none), 0 where not;
* ``reset(k, ..., out)`` writes the new state and registers at ``w[out:]``;

where ``w`` is the kernel's float work array and ``ox``, ``o_r``, ``op`` the offsets
of the run's state, registers and parameters in it.  Each dispatcher is one
if-chain over the modes or transitions with the expressions inline.

The printed expressions are those of :func:`hybrid.compile.compile_automaton`, term
for term: the same lets computed once each, the same common subexpressions
(``sympy.cse`` of the same renamed trees), the same order of operations, only on
floats instead of arrays, so that they round the same.  numpy's elementary functions
are called through their calibrated equivalents (``f_tanh``, ...:
:mod:`hybrid.native.parity`); numpy's fast paths are kept (``x**2`` is a square,
``x**-1`` a reciprocal, ``x**0.5`` a square root); NaN propagates through
``min``/``max``/``sign`` as in numpy (:mod:`hybrid.native.scalar`).  The source is our
own printout of sympy trees the loader already validated; no text of a file is ever
evaluated.
"""
from __future__ import annotations

__all__ = ["UnsupportedExpression", "automaton_source", "ScalarPrinter", "DISPATCHERS",
           "HELPERS"]

from typing import Sequence

import sympy
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter

from ..compile import CompiledAutomaton, _let_rates, _needed, _py, _rate, _rename
from ..model import symbol

#: Helpers of :mod:`hybrid.native.scalar` the printer may call (with their callees).
HELPERS = ("nan_max", "nan_min", "nan_sign", "wrap_angle", "sinc_unnormalised")


class UnsupportedExpression(Exception):
    """An expression the scalar printer cannot print (the backend then declines)."""


class ScalarPrinter(PythonCodePrinter):
    """Python printer for numba's nopython mode, with numpy's numeric semantics.

    Rationals print as the correctly rounded double (as :mod:`hybrid.compile` does),
    large integers as floats (numba integers are 64-bit), ``Min``/``Max``/``sign``
    through NaN-propagating helpers, ``Piecewise`` as nested conditional
    expressions ending in NaN, and the toolkit's ``wrap``/``sinc`` through their
    scalar forms.  Anything else unknown raises :class:`UnsupportedExpression`.
    """

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": True, "inline": True,
                          "allow_unknown_functions": False, "strict": True})
        #: The calibrated functions (``f_*``, hybrid.native.parity) printed.
        self.used: set[str] = set()

    def _print_Rational(self, expr) -> str:
        try:
            value = int(expr.p) / int(expr.q)   # int / int rounds correctly
        except OverflowError:
            raise UnsupportedExpression(f"rational {expr} out of double range") from None
        return repr(value)

    def _print_Integer(self, expr) -> str:
        if abs(expr.p) <= 2**53:
            return str(int(expr.p))
        try:
            return repr(float(int(expr.p)))
        except OverflowError:
            raise UnsupportedExpression(f"integer {expr} out of double range") from None

    def _print_Piecewise(self, expr) -> str:
        out = "math.nan"
        for value, cond in reversed(expr.args):
            if cond == sympy.true:
                out = f"({self._print(value)})"
            else:
                out = (f"(({self._print(value)}) if ({self._print(cond)}) "
                       f"else {out})")
        return out

    def _fold(self, helper: str, args) -> str:
        # functools.reduce(numpy.maximum, [a, b, c]) folds left: ((a, b), c).
        out = self._print(args[0])
        for a in args[1:]:
            out = f"{helper}({out}, {self._print(a)})"
        return out

    def _print_Max(self, expr) -> str:
        return self._fold("nan_max", expr.args)

    def _print_Min(self, expr) -> str:
        return self._fold("nan_min", expr.args)

    def _call(self, name: str, args) -> str:
        self.used.add(name)
        return f"{name}({', '.join(self._print(a) for a in args)})"

    def _print_Pow(self, expr, rational: bool = False) -> str:
        """As numpy evaluates the reference's printout (hybrid.compile): ``x**2`` is
        a square and ``x**(-1.0)`` a reciprocal (numpy's fast paths), 1/2 and -1/2
        are square roots, any other power is numpy's ``power`` (``f_pow``)."""
        b, e = expr.base, expr.exp
        prec = precedence(expr)
        if e == 2:
            return f"{self.parenthesize(b, prec, strict=False)}**2"
        if e == -1:
            return f"(1.0/{self.parenthesize(b, prec, strict=False)})"
        if e == sympy.S.Half:
            return f"math.sqrt({self._print(b)})"
        if e == -sympy.S.Half:
            return f"(1/math.sqrt({self._print(b)}))"
        exponent = repr(float(e)) if e.is_number else self._print(e)
        self.used.add("f_pow")
        return f"f_pow({self._print(b)}, {exponent})"

    def _print_sign(self, expr) -> str:
        return f"nan_sign({self._print(expr.args[0])})"

    def _print_wrap(self, expr) -> str:
        return f"wrap_angle({self._print(expr.args[0])})"

    def _print_sinc(self, expr) -> str:
        return f"sinc_unnormalised({self._print(expr.args[0])})"

    def _print_BooleanTrue(self, expr) -> str:
        return "True"

    def _print_BooleanFalse(self, expr) -> str:
        return "False"

    def _print_Exp1(self, expr) -> str:
        return "math.e"

    def _print_Pi(self, expr) -> str:
        return "math.pi"

    def _print_ImaginaryUnit(self, expr) -> str:
        raise UnsupportedExpression("complex number in an expression")

    def _print_DiracDelta(self, expr) -> str:   # pragma: no cover - removed by _rate
        raise UnsupportedExpression("DiracDelta")

    def emptyPrinter(self, expr) -> str:
        raise UnsupportedExpression(f"cannot print {type(expr).__name__}: {expr}")

    def _print_not_supported(self, expr) -> str:
        raise UnsupportedExpression(f"cannot print {type(expr).__name__}: {expr}")


#: sympy function class -> the calibrated function of hybrid.native.parity.
ELEMENTARY = {"sin": "f_sin", "cos": "f_cos", "tan": "f_tan", "asin": "f_asin",
              "acos": "f_acos", "atan": "f_atan", "atan2": "f_atan2", "sinh": "f_sinh",
              "cosh": "f_cosh", "tanh": "f_tanh", "exp": "f_exp", "log": "f_log"}


def _elementary(name: str):
    def _print(self, expr) -> str:
        if name == "f_log" and len(expr.args) != 1:
            raise UnsupportedExpression(f"log with a base: {expr}")
        return self._call(name, expr.args)
    return _print


for _cls, _name in ELEMENTARY.items():
    setattr(ScalarPrinter, f"_print_{_cls}", _elementary(_name))


def _body(exprs: Sequence[sympy.Basic], defs, state: Sequence[str],
          registers: Sequence[str], parameters: Sequence[str], case: str
          ) -> tuple[list[str], list[str]]:
    """Statement lines computing ``exprs`` and their printed results.

    The same structure as :func:`hybrid.compile.generate_source`: the needed
    definitions (lets, let rates) in order, then the common subexpressions of
    ``exprs``, then the expressions.  The file's names are read from the work array
    ``w`` at the offsets ``ox``, ``o_r``, ``op``; subexpressions are named after
    ``case`` so that cases of one dispatcher never share a (differently typed) name.
    """
    needed = _needed(exprs, defs)
    renamed_all, used = _rename([e for _, e in needed] + list(exprs))
    renamed_defs, renamed = renamed_all[:len(needed)], renamed_all[len(needed):]
    replacements, reduced = sympy.cse(renamed,
                                      symbols=sympy.numbered_symbols(f"c{case}_"),
                                      optimizations=None, order="none")
    p = ScalarPrinter()
    lines = []
    if "t" in used:
        lines.append(f"{_py('t')} = t")
    for offset, names in (("ox", state), ("o_r", registers), ("op", parameters)):
        for i, name in enumerate(names):
            if name in used:
                lines.append(f"{_py(name)} = w[{offset} + {i}]")
    for (sym, _), body in zip(needed, renamed_defs):
        lines.append(f"{_py(sym.name)} = {p.doprint(body)}")
    for sym, sub in replacements:
        lines.append(f"{sym} = {p.doprint(sub)}")
    return lines, [p.doprint(e) for e in reduced]


#: The dispatchers: name, index argument, kind ("rows" writes ``w[out + i]``,
#: "value" returns a float, "bool" a boolean).
DISPATCHERS = (("flow", "q", "rows"), ("guard", "k", "value"),
               ("guard_rate", "k", "value"), ("provided", "k", "bool"),
               ("reset", "k", "rows"), ("invariant", "q", "bool"))
#: What a dispatcher returns for an index without a case: NaN for a value (never
#: asked for), True for a condition (no `provided`, no invariant).
_DEFAULT = {"rows": "return", "value": "return math.nan", "bool": "return 1"}


def _dispatcher(name: str, index: str, kind: str, cases: Sequence, layout) -> str:
    """``name(index, t, w, ox, o_r, op[, out])``: the case of ``index`` inline.

    ``cases[i]`` is ``(exprs, defs)`` of index i, or None (the default).
    """
    args = "t, w, ox, o_r, op, out" if kind == "rows" else "t, w, ox, o_r, op"
    lines = [f"def {name}({index}, {args}):"]
    first = True
    for i, case in enumerate(cases):
        if case is None:
            continue
        exprs, defs = case
        body, results = _body(exprs, defs, *layout, case=str(i))
        lines.append(f"    {'if' if first else 'elif'} {index} == {i}:")
        first = False
        if kind == "rows":
            body += [f"w[out + {j}] = {e}" for j, e in enumerate(results)]
        else:
            body.append(f"return float({results[0]})" if kind == "value" else
                        f"return 1 if ({results[0]}) else 0")
        lines += [f"        {line}" for line in body]
    lines.append(f"    {_DEFAULT[kind]}")
    return "\n".join(lines) + "\n"


def automaton_source(compiled: CompiledAutomaton
                     ) -> tuple[str, tuple[str, ...], tuple[str, ...]]:
    """Source of the automaton's dispatchers, the helpers and functions they call.

    Returns
    -------
    source : str
        Six functions (:data:`DISPATCHERS`), each one if-chain over the modes or
        transitions with the expressions inline.
    helpers : tuple of str
        Names of the :mod:`hybrid.native.scalar` helpers the source uses.
    elementary : tuple of str
        The calibrated elementary functions (``f_*``, :mod:`hybrid.native.parity`)
        the source and its helpers call.

    Raises
    ------
    UnsupportedExpression
        When some expression has no scalar printout.
    """
    a = compiled.automaton
    layout = (a.state, a.registers, a.parameter_names)
    lets = [(symbol(n), e) for n, e in a.lets]
    state_syms = [symbol(s) for s in a.state]
    mode_index = {m.name: k for k, m in enumerate(a.modes)}
    dots = [_let_rates(lets, state_syms, m.flow) for m in a.modes]
    cases: dict[str, list] = {name: [] for name, _, _ in DISPATCHERS}
    cases["flow"] = [(list(m.flow), lets) for m in a.modes]
    cases["invariant"] = [None if m.invariant is None else ([m.invariant], lets)
                          for m in a.modes]
    for tr in a.transitions:
        if tr.nondeterministic:
            for name in ("guard", "guard_rate", "provided", "reset"):
                cases[name].append(None)
            continue
        g = tr.guard.function
        q = mode_index[tr.source]
        cases["guard"].append(([g], lets))
        cases["guard_rate"].append(([_rate(g, state_syms, a.modes[q].flow, dots[q])],
                                    lets + dots[q]))
        cases["provided"].append(None if tr.provided is None else ([tr.provided], lets))
        assigned = dict(tr.reset)
        cases["reset"].append(([assigned.get(n, symbol(n))
                                for n in (*a.state, *a.registers)], lets))
    source = "\n\n".join(_dispatcher(name, index, kind, cases[name], layout)
                          for name, index, kind in DISPATCHERS)
    helpers = tuple(h for h in HELPERS if f"{h}(" in source)
    elementary = sorted({n for n in ELEMENTARY.values() if f"{n}(" in source}
                        | ({"f_pow"} if "f_pow(" in source else set())
                        | ({"f_sin"} if "sinc_unnormalised" in helpers else set()))
    return source, helpers, tuple(elementary)
