"""Error coordinates: whether a declared inverse is shown to invert them (symbolically,
modulo 2 pi for angles).
"""
from __future__ import annotations

__all__ = []

from typing import Sequence

import numpy as np
import sympy

from .. import interval as iv
from .evaluation import certain_value
from .simplify import _identically_zero, _rationalize, _simplify, _unwrap_in_trig, _unwrap_integer_wraps
from .tuning import DEFAULT_HALF_WIDTH, INVERSE_SAMPLES


def _periodic(exprs: Sequence[sympy.Expr], x: sympy.Symbol) -> bool:
    """Whether every expression is shown to be 2 pi-periodic in ``x``: shifting x by
    2 pi leaves it unchanged, where wrap(a) with a of integer slope in x is unchanged
    by the shift."""
    def shifted(e):
        keep = {}
        for w in e.atoms(sympy.Function):
            if iv.is_wrap(w):
                k = sympy.expand(w.args[0]).coeff(x)
                if k.is_integer and not sympy.expand(w.args[0] - k * x).has(x):
                    keep[w] = sympy.Dummy("w")
        back = {d: w for w, d in keep.items()}
        return e.xreplace(keep).xreplace({x: x + 2 * sympy.pi}).xreplace(back)
    return all(_identically_zero(shifted(e) - e) for e in exprs if e.has(x))


def _check_inverse(phi, z, inv, flow, state, consts, box_names) -> str | None:
    """Why the declared inverse is not shown to invert the error coordinates, or None.

    Shown means psi(phi(x)) - x simplifies to 0 for every state variable with an
    inverse, or to a multiple of 2 pi for an angle: a variable in which the flow and the
    error coordinates are 2 pi-periodic.  When it is not shown, sample states look for a
    place where the inverse is certainly wrong, to say so."""
    if not inv:
        return None
    back = dict(zip(z, phi))
    wrong = []
    for x, e in inv.items():
        d = _rationalize((e.xreplace(back) - x).xreplace(consts))
        if _identically_zero(d):
            continue
        shift = _rationalize(_unwrap_integer_wraps(_unwrap_in_trig(d)))
        try:
            shift = _simplify(shift, thorough=True)
        except (TypeError, ValueError):
            pass
        if shift.is_number and x in state:
            k = shift / (2 * sympy.pi)
            periodic_in = [f.xreplace(consts) for f in flow] + \
                [p.xreplace(consts) for p in phi]
            if sympy.nsimplify(k).is_integer and _periodic(periodic_in, x):
                continue
        wrong.append((x, d))
    if not wrong:
        return None
    names = ", ".join(str(x) for x, _ in wrong)
    rng = np.random.default_rng(0)
    for x, d in wrong:
        vs = sorted(d.free_symbols, key=str)
        try:
            prog = iv.compile_program(d, vs)
        except iv.UnsupportedExpression:
            continue
        for _ in range(INVERSE_SAMPLES):
            pt = [float(rng.uniform(*box_names.get(str(v), (-DEFAULT_HALF_WIDTH,
                                                            DEFAULT_HALF_WIDTH))))
                  for v in vs]
            val = certain_value(prog, pt)
            if val is not None and val != 0:
                where = ", ".join(f"{v} = {p:.4g}" for v, p in zip(vs, pt)) or \
                    "every state"
                return (f"the inverse does not invert the error coordinates: "
                        f"psi(phi(x)) - {x} = {float(val):.4g} at {where}; nothing "
                        "proved or refuted in these coordinates counts")
    return (f"the inverse of {names} was not shown to invert the error coordinates "
            "(psi(phi(x)) - x did not simplify to 0, or to a multiple of 2 pi for an "
            "angle); nothing proved or refuted in these coordinates counts")
