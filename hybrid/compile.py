"""Compile a :class:`~hybrid.model.HybridAutomaton` into vectorised numpy functions.

Every compiled function works on a *batch* in component-major layout, so that each
variable is one contiguous row:

* ``t``: shape (n,) times,
* ``X``: shape (d, n) continuous states (row i is ``automaton.state[i]``),
* ``R``: shape (m, n) registers,
* ``P``: shape (k, n) parameters (one column per run, so a Monte-Carlo campaign can
  draw parameters per run).

Functions are generated as Python source from sympy (common subexpressions shared
via :func:`sympy.cse`) and compiled once; the source is the toolkit's own printout of
already-validated sympy trees, never text from a file.
"""
from __future__ import annotations

__all__ = ["CompiledAutomaton", "compile_automaton", "compile_expression", "NUMPY_NAMESPACE"]

import functools
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import sympy
from sympy.printing.numpy import NumPyPrinter

from . import expr as _expr
from .model import TIME, HybridAutomaton, symbol

NUMPY_NAMESPACE: dict[str, object] = {"numpy": np, "functools": functools, "math": math}

BatchFunction = Callable[..., np.ndarray]


class _Printer(NumPyPrinter):
    """NumPy printer with a cheap Piecewise (sympy's simplifies every condition), and
    exact numbers as float literals: the decimal 0.1 of a file (the rational 1/10)
    is the double 0.1, the correctly rounded ``p/q``."""

    def _print_Rational(self, expr):
        try:
            value = int(expr.p) / int(expr.q)   # int / int rounds correctly
        except OverflowError:
            return super()._print_Rational(expr)
        return repr(value)

    def _print_Integer(self, expr):
        if abs(expr.p) <= 2**53:
            return super()._print_Integer(expr)
        try:
            return repr(float(int(expr.p)))     # 1e300, not 301 digits
        except OverflowError:
            return super()._print_Integer(expr)

    def _print_Piecewise(self, expr):
        out = "numpy.nan"
        for value, cond in reversed(expr.args):
            if cond == sympy.true:
                out = self._print(value)
            else:
                out = (f"numpy.where({self._print(cond)}, {self._print(value)}, {out})")
        return out


def _printer() -> NumPyPrinter:
    return _Printer({"fully_qualified_modules": True, "inline": True,
                     "allow_unknown_functions": True})


def _namespace() -> dict[str, object]:
    return {**NUMPY_NAMESPACE, **_expr.NUMPY_FUNCTIONS}


@dataclass(frozen=True)
class _Layout:
    """Which row of which argument holds each name."""

    state: tuple[str, ...]
    registers: tuple[str, ...]
    parameters: tuple[str, ...]

    def unpack_lines(self, used: set[str]) -> list[str]:
        lines = []
        for array, names in (("X", self.state), ("R", self.registers),
                             ("P", self.parameters)):
            for i, name in enumerate(names):
                if name in used:
                    lines.append(f"    {_py(name)} = {array}[{i}]")
        return lines


def _py(name: str) -> str:
    # Names from files are identifiers without a leading double underscore; the
    # prefix keeps them clear of the generated code's own names.
    return f"v_{name}"


def _rename(exprs: Sequence[sympy.Basic]) -> tuple[list[sympy.Basic], set[str]]:
    used: set[str] = set()
    for e in exprs:
        used |= {s.name for s in e.free_symbols}
    mapping = {symbol(n): sympy.Symbol(_py(n), real=True) for n in used}
    return [e.xreplace(mapping) for e in exprs], used


Definitions = Sequence[tuple[sympy.Symbol, sympy.Basic]]


def _needed(exprs: Sequence[sympy.Basic], defs: Definitions) -> list:
    """The definitions ``exprs`` use, directly or through each other, in order."""
    index = {s: i for i, (s, _) in enumerate(defs)}
    need: set[sympy.Symbol] = set()
    stack = [s for e in exprs for s in e.free_symbols if s in index]
    while stack:
        s = stack.pop()
        if s not in need:
            need.add(s)
            stack += [u for u in defs[index[s]][1].free_symbols if u in index]
    return [(s, e) for s, e in defs if s in need]


def generate_source(name: str, exprs: Sequence[sympy.Basic], layout: _Layout,
                    kind: str, defs: Definitions = ()) -> str:
    """Python source of a batch function evaluating ``exprs``.

    ``kind`` is ``"rows"`` (returns an array of shape (len(exprs), n)), ``"value"``
    (one expression, returns shape (n,)) or ``"bool"`` (one condition, shape (n,)).
    Value and condition functions broadcast: with ``t`` of shape (s, n), ``X`` of
    shape (d, s, n) and ``R``, ``P`` of shape (m, 1, n), (k, 1, n) they return (s, n).
    ``defs`` are named intermediate values (the file's lets, in order, and derived
    ones) that ``exprs`` may use: each needed one is computed once, as a variable, so
    nested lets never blow up into a tree.
    """
    needed = _needed(exprs, defs)
    renamed_all, used = _rename([e for _, e in needed] + list(exprs))
    renamed_defs, renamed = renamed_all[:len(needed)], renamed_all[len(needed):]
    replacements, reduced = sympy.cse(renamed, symbols=sympy.numbered_symbols("c_"),
                                      optimizations=None, order="none")
    p = _printer()
    lines = [f"def {name}(t, X, R, P):", "    n = t.shape[0]" if kind == "rows" else ""]
    if "t" in used:
        lines.append(f"    {_py('t')} = t")
    lines += layout.unpack_lines(used)
    for (sym, _), body in zip(needed, renamed_defs):
        lines.append(f"    {_py(sym.name)} = {p.doprint(body)}")
    for sym, sub in replacements:
        lines.append(f"    {sym} = {p.doprint(sub)}")
    if kind == "rows":
        lines.append(f"    out = numpy.empty(({len(reduced)}, n))")
        for i, e in enumerate(reduced):
            lines.append(f"    out[{i}] = {p.doprint(e)}")
        lines.append("    return out")
    else:
        dtype = "bool" if kind == "bool" else "float"
        lines.append(f"    return numpy.broadcast_to(numpy.asarray({p.doprint(reduced[0])},"
                     f" dtype={dtype}), t.shape)")
    return "\n".join(lines) + "\n"


def _compile(name: str, exprs: Sequence[sympy.Basic], layout: _Layout,
             kind: str, defs: Definitions = ()) -> BatchFunction:
    source = generate_source(name, exprs, layout, kind, defs)
    namespace = _namespace()
    code = compile(source, f"<hybrid.compile {name}>", "exec")
    exec(code, namespace)  # noqa: S102 - our own printout of a validated sympy tree
    fn = namespace[name]
    fn.source = source  # type: ignore[attr-defined]
    return fn


@dataclass(frozen=True)
class CompiledAutomaton:
    """Numeric functions of an automaton, over batches (see module docstring).

    Attributes
    ----------
    flows : per mode, ``f(t, X, R, P) -> (d, n)``.
    guards : per transition, ``g(t, X, R, P) -> (n,)``; the condition holds iff g <= 0
        (< 0 when strict).
    guard_rates : per transition, ``dg/dt`` along the *source* mode's flow, (n,).
    either : per transition, whether its guard is a surface crossed in either
        direction (``when: lhs == rhs``): it fires where g changes sign, never on
        entry.
    provided : per transition, ``(t, X, R, P) -> bool (n,)`` or None.
    resets : per transition, ``(t, X, R, P) -> (d + m, n)``: new state and registers.
    invariants : per mode, ``(t, X, R, P) -> bool (n,)`` or None.
    lyapunov : per mode, ``(t, X, R, P) -> (n,)`` or None.
    initial_state : ``(P) -> (d, n)``; initial_registers : ``(X, P) -> (m, n)``.
    transitions_from : per mode, the indices of its *deterministic* transitions (guard
        crossings), in priority order; switching transitions are in
        ``switching_from``.
    switching_from : per mode, the indices of its switching transitions.
    switching_rates, switching_dwells : per transition, ``(t, X, R, P) -> (n,)`` of
        its ``switching.rate`` [1/s] and ``switching.dwell`` [s] (expressions of
        parameters), or None for a deterministic transition.
    """

    automaton: HybridAutomaton
    flows: tuple[BatchFunction, ...]
    guards: tuple[BatchFunction, ...]
    guard_rates: tuple[BatchFunction, ...]
    strict: tuple[bool, ...]
    provided: tuple[BatchFunction | None, ...]
    resets: tuple[BatchFunction, ...]
    invariants: tuple[BatchFunction | None, ...]
    lyapunov: tuple[BatchFunction | None, ...]
    initial_state_fn: BatchFunction
    initial_registers_fn: BatchFunction
    parameter_fn: BatchFunction
    transitions_from: tuple[tuple[int, ...], ...]
    targets: tuple[int, ...]
    sources: tuple[int, ...]
    switching_from: tuple[tuple[int, ...], ...] = ()
    switching_rates: tuple[BatchFunction | None, ...] = ()
    switching_dwells: tuple[BatchFunction | None, ...] = ()
    either: tuple[bool, ...] = ()

    @property
    def has_switching(self) -> bool:
        """Whether some transition fires at random instants (``switching:``)."""
        return any(self.switching_from)

    @property
    def dim(self) -> int:
        return len(self.automaton.state)

    @property
    def n_registers(self) -> int:
        return len(self.automaton.registers)

    @property
    def n_parameters(self) -> int:
        return len(self.automaton.parameters)

    def parameter_matrix(self, n: int, overrides: dict[str, np.ndarray] | None = None
                         ) -> np.ndarray:
        """Parameters of ``n`` runs, shape (k, n).

        ``overrides`` maps parameter names to arrays of shape (n,) (e.g. scenario
        draws); parameters derived from them are recomputed per run.
        """
        a = self.automaton
        base = np.array(a.parameter_values, dtype=float).reshape(-1, 1)
        P = np.repeat(base, n, axis=1) if n else np.zeros((len(a.parameters), 0))
        if not overrides:
            return P
        for i, name in enumerate(a.parameter_names):
            if name in overrides:
                P[i] = np.broadcast_to(np.asarray(overrides[name], float), (n,))
            else:
                # Re-derive in file order so derived parameters follow the draws.
                P[i] = self.parameter_fn(np.zeros(n), np.zeros((0, n)), np.zeros((0, n)),
                                         P)[i]
        return P

    def initial_state(self, P: np.ndarray) -> np.ndarray:
        n = P.shape[1]
        return self.initial_state_fn(np.zeros(n), np.zeros((self.dim, n)),
                                     np.zeros((self.n_registers, n)), P)

    def initial_registers(self, X: np.ndarray, P: np.ndarray) -> np.ndarray:
        n = P.shape[1]
        return self.initial_registers_fn(np.zeros(n), X, np.zeros((self.n_registers, n)),
                                         P)


def compile_expression(automaton: HybridAutomaton, text: str) -> BatchFunction:
    """A batch function ``(t, X, R, P) -> (n,)`` of an expression of the automaton.

    ``text`` is in the file's expression language (a let's name, ``hypot(x - ox1, y -
    oy1)``, a condition such as ``d <= dmin`` gives a boolean function), so any
    quantity can be evaluated along a trace with :meth:`hybrid.trace.Segment.evaluate`.

    Raises ExpressionError for text outside the language or with unknown names.
    """
    names = automaton.symbols
    lets = [(symbol(n), e) for n, e in automaton.lets]
    try:
        e, kind = _expr.parse_expression(text, names), "value"
    except Exception as first:  # a condition is not an expression: try that grammar
        try:
            e, kind = _expr.parse_condition(text, names), "bool"
        except Exception:
            raise first from None
    layout = _Layout(automaton.state, automaton.registers, automaton.parameter_names)
    return _compile("expression", [e], layout, kind, lets)


def _dot(name: str) -> sympy.Symbol:
    # Leading double underscores: never a name of a file (the loader refuses them).
    return symbol(f"__dot_{name}")


def _rate(expr: sympy.Basic, state: Sequence[sympy.Symbol], flow: Sequence[sympy.Basic],
          dots: Definitions) -> sympy.Basic:
    """d expr / dt along ``flow``, lets kept as symbols: d/dt L is the symbol of its
    definition in ``dots``."""
    out = sympy.diff(expr, TIME) + sum(sympy.diff(expr, s) * f for s, f in zip(state, flow))
    for d, _ in dots:
        let = symbol(d.name[len("__dot_"):])
        out += sympy.diff(expr, let) * d
    # d/dx sign(x) and d/dx Heaviside(x) are 0 wherever they exist (the rate is used
    # only away from such jumps): sympy's DiracDelta has no numeric form
    return out.replace(sympy.DiracDelta, lambda *args: sympy.S.Zero)


def _let_rates(lets: Definitions, state: Sequence[sympy.Symbol],
               flow: Sequence[sympy.Basic]) -> list:
    """Definitions of every let's time derivative along ``flow``, in let order."""
    dots: list[tuple[sympy.Symbol, sympy.Basic]] = []
    for name_sym, definition in lets:
        dots.append((_dot(name_sym.name), _rate(definition, state, flow, dots)))
    return dots


def compile_automaton(automaton: HybridAutomaton) -> CompiledAutomaton:
    """Compile every expression of ``automaton`` once (lets expanded).

    Parameters
    ----------
    automaton : HybridAutomaton

    Returns
    -------
    CompiledAutomaton
    """
    a = automaton
    layout = _Layout(a.state, a.registers, a.parameter_names)
    lets = [(symbol(n), e) for n, e in a.lets]
    state_syms = [symbol(s) for s in a.state]
    mode_index = {m.name: k for k, m in enumerate(a.modes)}
    # Time derivatives of the lets along each mode's flow, as definitions too (chain
    # rule through the lets, which stay named), for the guards' rates.
    dots = [_let_rates(lets, state_syms, m.flow) for m in a.modes]

    flows = tuple(_compile(f"flow_{k}", list(m.flow), layout, "rows", lets)
                  for k, m in enumerate(a.modes))
    guards, rates, provided, resets = [], [], [], []
    for k, tr in enumerate(a.transitions):
        g = tr.guard.function
        guards.append(_compile(f"guard_{k}", [g], layout, "value", lets))
        q = mode_index[tr.source]
        rate = _rate(g, state_syms, a.modes[q].flow, dots[q])
        rates.append(_compile(f"guard_rate_{k}", [rate], layout, "value",
                              lets + dots[q]))
        provided.append(None if tr.provided is None else
                        _compile(f"provided_{k}", [tr.provided], layout, "bool", lets))
        assigned = dict(tr.reset)
        new = [assigned.get(n, symbol(n)) for n in (*a.state, *a.registers)]
        resets.append(_compile(f"reset_{k}", new, layout, "rows", lets))
    invariants = tuple(None if m.invariant is None else
                       _compile(f"invariant_{k}", [m.invariant], layout, "bool", lets)
                       for k, m in enumerate(a.modes))
    lyap = tuple(None if m.lyapunov is None else
                 _compile(f"lyapunov_{k}", [m.lyapunov], layout, "value", lets)
                 for k, m in enumerate(a.modes))
    init_state = _compile("initial_state", list(a.initial.state), layout, "rows")
    init_regs = list(a.initial.registers) if a.registers else []
    # Initial registers may use lets of the initial state.
    init_registers = _compile("initial_registers", init_regs, layout, "rows", lets)
    params = _compile("parameters", [e for _, e in a.parameters], layout, "rows")
    sw_rates = tuple(None if tr.switching is None else
                     _compile(f"switching_rate_{k}", [tr.switching.rate], layout, "value")
                     for k, tr in enumerate(a.transitions))
    sw_dwells = tuple(None if tr.switching is None else
                      _compile(f"switching_dwell_{k}", [tr.switching.dwell], layout,
                               "value")
                      for k, tr in enumerate(a.transitions))
    # Guard-crossing machinery (event location, firing on entry) only ever sees the
    # deterministic transitions; switching ones are scheduled by their clocks.
    deterministic = tuple(tuple(k for k in a.transitions_from(m.name)
                                if not a.transitions[k].nondeterministic)
                          for m in a.modes)
    switching = tuple(tuple(k for k in a.transitions_from(m.name)
                            if a.transitions[k].nondeterministic) for m in a.modes)
    return CompiledAutomaton(
        automaton=a, flows=flows, guards=tuple(guards), guard_rates=tuple(rates),
        strict=tuple(tr.guard.strict for tr in a.transitions),
        provided=tuple(provided), resets=tuple(resets), invariants=invariants,
        lyapunov=lyap, initial_state_fn=init_state, initial_registers_fn=init_registers,
        parameter_fn=params,
        transitions_from=deterministic,
        targets=tuple(mode_index[tr.target] for tr in a.transitions),
        sources=tuple(mode_index[tr.source] for tr in a.transitions),
        switching_from=switching, switching_rates=sw_rates, switching_dwells=sw_dwells,
        either=tuple(tr.guard.either for tr in a.transitions),
    )
