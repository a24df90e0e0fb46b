"""Which registers keep one value along every run, for the proofs that replace
registers by numbers.

A register is constant along flows, but a reset may change it and ``initial.registers``
may start it away from its default.  A proof that replaces a register by a number is
about the automaton only when the register has that number along every run: its
initial value (at the nominal parameters) when no transition resets it.  Any other
register -- reset by a transition, or started from a value that depends on the
initial state -- has no single value, and a proof must take it as a variable over a
domain the check gives (``checks.lyapunov.domain``), or claim nothing.
"""
from __future__ import annotations

__all__ = ["RegisterValues", "register_values", "registers_in"]

from dataclasses import dataclass
from typing import Iterable

import sympy

from hybrid import HybridAutomaton
from hybrid.model import TIME, symbol



@dataclass(frozen=True)
class RegisterValues:
    """``values``: register name -> its value along every run (exact); ``varying``:
    register name -> why it has no single value, in words."""

    values: dict
    varying: dict

    def value(self, name: str) -> sympy.Expr | None:
        return self.values.get(name)

    def reason(self, names: Iterable[str]) -> str | None:
        """Why the registers ``names`` cannot be replaced by numbers, or None."""
        bad = [f"register {r} {self.varying[r]}" for r in names if r in self.varying]
        if not bad:
            return None
        return ("; ".join(bad) + ": it has no single value along the runs, so it is "
                "not replaced by a number; give it a domain in checks.lyapunov.domain "
                "(the proof then holds for every value in it)")


def register_values(automaton: HybridAutomaton, params: dict) -> RegisterValues:
    """The value of each register that has one along every run (see the module
    docstring), and why the others have none; ``params``: parameter symbol -> exact
    nominal value (:func:`verify.lyapunov.problem.exact_parameters`)."""
    resets: dict[str, list[str]] = {}
    for tr in automaton.transitions:
        for var, expr in tr.reset:
            if var in automaton.registers and sympy.expand(expr - symbol(var)) != 0:
                resets.setdefault(var, []).append(tr.name)
    starts = automaton.initial.registers or tuple(
        sympy.nsimplify(d) for d in automaton.register_defaults)
    values, varying = {}, {}
    for r, start in zip(automaton.registers, starts):
        if r in resets:
            varying[r] = f"is reset by {', '.join(resets[r])}"
            continue
        value = sympy.expand(automaton.expand(start).xreplace(params))
        if value.free_symbols - {TIME} or value.has(TIME) or not value.is_number:
            varying[r] = f"starts at {start}, which depends on the initial state"
            continue
        values[r] = value
    return RegisterValues(values, varying)


def registers_in(automaton: HybridAutomaton, exprs: Iterable, *,
                 expand: bool = True) -> list[str]:
    """The registers the expressions use (lets expanded unless ``expand`` is False:
    expressions in a proof's own variables, where an error coordinate may bear a
    let's name), in register order.

    The walk visits each distinct subexpression once: an expression built of shared
    parts (a let used twice in the next, 40 deep) is a small graph but a tree of 2**40
    nodes, which ``free_symbols`` would walk in full.
    """
    if not automaton.registers:
        return []
    wanted = {symbol(r) for r in automaton.registers}
    found: set = set()
    seen: set[int] = set()
    alive: list = []           # the visited nodes stay alive, so their ids stay theirs
    stack = [automaton.expand(e) if expand else e for e in exprs
             if e is not None and not isinstance(e, bool)]
    while stack and found != wanted:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        alive.append(node)
        if node in wanted:
            found.add(node)
        stack.extend(getattr(node, "args", ()))
    return [r for r in automaton.registers if symbol(r) in found]
