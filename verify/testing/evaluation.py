"""Values at one point: the batch arrays of a point, expressions as batch functions,
and V and V-dot of a mode (:func:`lyapunov_rate`).
"""
from __future__ import annotations

__all__ = ["lyapunov_rate"]

import math
from typing import Mapping

import numpy as np
import sympy

from hybrid import HybridAutomaton, ModelError
from hybrid.expr import NUMPY_FUNCTIONS
from hybrid.model import TIME, symbol

from .cache import _context, _Context


def _point_arrays(ctx: _Context, point: Mapping[str, float],
                  registers: Mapping[str, float] | None = None, t: float | None = None,
                  parameters: Mapping[str, float] | None = None, mode: str | None = None):
    """Batch arrays (t (1,), X (d,1), R (m,1), P (k,1)) of one point."""
    a = ctx.automaton
    missing = [n for n in a.state if n not in point]
    if missing:
        raise ValueError(f"the state needs every state variable of {a.name}; missing "
                         f"{', '.join(missing)}")
    X = np.array([[float(point[n])] for n in a.state], float).reshape(len(a.state), 1)
    fixed: dict[str, float] = {}
    if mode is not None and a.registers:
        key = ("fixed registers", mode)
        if key not in ctx.cache:
            try:
                from .. import lyapunov as _lyap
                box = _lyap.lyapunov_options(a).domain_for(mode)
                ctx.cache[key] = {n: float(b[0]) for n, b in box.items()
                                  if n in a.registers and b[0] == b[1]}
            except ModelError:
                ctx.cache[key] = {}
        fixed = ctx.cache[key]
    R = np.array([[float(point.get(n, (registers or {}).get(n, fixed.get(n, d))))]
                  for n, d in zip(a.registers, a.register_defaults)],
                 float).reshape(len(a.registers), 1)
    P = ctx.compiled.parameter_matrix(1, {k: np.array([float(v)]) for k, v in
                                          (parameters or {}).items()} or None)
    tt = np.array([float(point.get("t", 0.0 if t is None else t))])
    return tt, X, R, P


def _batch(a: HybridAutomaton, expr: sympy.Expr):
    """expr (lets expanded) as a batch function f(t, X, R, P) -> (n,)."""
    syms = [TIME] + [symbol(n) for n in (*a.state, *a.registers, *a.parameter_names)]
    f = sympy.lambdify(syms, a.expand(expr), modules=[NUMPY_FUNCTIONS, "numpy"])

    def fn(t, X, R, P):
        return np.broadcast_to(np.asarray(f(t, *X, *R, *P), float), np.shape(t))
    return fn


def _gradient(ctx: _Context, q: int):
    """dV_q/dx (per state variable) and dV_q/dt as batch functions, or None."""
    key = ("gradient", q)
    if key not in ctx.cache:
        a = ctx.automaton
        try:
            v = a.expand(a.modes[q].lyapunov)
            parts = [sympy.diff(v, symbol(n)) for n in a.state] + [sympy.diff(v, TIME)]
            if any(p.has(sympy.Derivative, sympy.Subs) for p in parts):
                raise ValueError("unevaluated derivative")
            ctx.cache[key] = [_batch(a, p) for p in parts]
        except Exception:  # noqa: BLE001 - fall back on finite differences
            ctx.cache[key] = None
    return ctx.cache[key]


def lyapunov_rate(automaton, mode: str, state: Mapping[str, float], *,
                  registers: Mapping[str, float] | None = None, t: float | None = None,
                  parameters: Mapping[str, float] | None = None) -> tuple[float, float]:
    """(V, V-dot) of ``mode`` at ``state``: V-dot = grad V . f + dV/dt with the compiled
    flow and the symbolic gradient of V (central differences if sympy cannot
    differentiate it).

    ``state`` holds every state variable and may hold registers and ``t``; other
    registers take the value the lyapunov check's domain fixes ([a, a]), else their
    default (``registers:``), as the analyzer does.  ``parameters`` overrides
    parameter values.
    """
    ctx = _context(automaton)
    a, c = ctx.automaton, ctx.compiled
    q = a.mode_index(mode)
    if c.lyapunov[q] is None:
        raise ValueError(f"mode {mode!r} of {a.name} has no lyapunov candidate")
    tt, X, R, P = _point_arrays(ctx, state, registers, t, parameters, mode)
    with np.errstate(all="ignore"):
        V = float(np.asarray(c.lyapunov[q](tt, X, R, P))[0])
        f = np.asarray(c.flows[q](tt, X, R, P), float)[:, 0]
        grad = _gradient(ctx, q)
        if grad is not None:
            g = np.array([float(np.asarray(fn(tt, X, R, P))[0]) for fn in grad])
        else:
            g = _numeric_gradient(c.lyapunov[q], tt, X, R, P)
    vdot = float(np.dot(g[:-1], f) + g[-1]) if np.all(np.isfinite(g)) else math.nan
    return V, vdot


def _numeric_gradient(fn, tt, X, R, P) -> np.ndarray:
    d = X.shape[0]
    h = 1e-6 * (1.0 + np.abs(np.r_[X[:, 0], tt]))
    out = np.empty(d + 1)
    for i in range(d + 1):
        Xp, Xm, tp, tm = X.copy(), X.copy(), tt.copy(), tt.copy()
        if i < d:
            Xp[i] += h[i]
            Xm[i] -= h[i]
        else:
            tp += h[i]
            tm -= h[i]
        out[i] = (float(fn(tp, Xp, R, P)[0]) - float(fn(tm, Xm, R, P)[0])) / (2 * h[i])
    return out
