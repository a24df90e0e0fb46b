"""The compiled expression: :class:`Program` evaluates one expression as intervals over
boxes, as floats at points, or with mpmath at one point.
"""
from __future__ import annotations

__all__ = ["UnsupportedExpression", "Program", "compile_program", "interval_of"]

from dataclasses import dataclass
from typing import Sequence

import mpmath
import numpy as np
import sympy

from .arithmetic import _add, _mul, _powi, _powr
from .booleans import _REL, _cmp
from .functions import (_MONO, _MONO_CLASSES, _atan2_interval, _cosh, _monotone,
                        _sin_cos, _tan)
from .rounding import _INF
from .sinc import (_sinc_interval, _sinc_mp, _sinc_numeric, is_sinc, normalize_functions,
                   sinc_d)
from .wrap import _wrap_interval, _wrap_mp, _wrap_numeric, is_wrap


class UnsupportedExpression(ValueError):
    """An expression with a construct the interval evaluator does not know."""


@dataclass(frozen=True)
class _Op:
    kind: str
    args: tuple[int, ...] = ()
    data: object = None


class Program:
    """A compiled sympy expression: distinct sub-expressions in evaluation order.

    Parameters
    ----------
    expr : sympy.Basic
        The expression (real-valued; booleans only inside ``Piecewise``).
    variables : sequence of sympy.Symbol
        The variables, in the column order of the boxes / points.

    Raises
    ------
    UnsupportedExpression
        For free symbols not in ``variables`` and unknown functions.
    """

    def __init__(self, expr: sympy.Basic, variables: Sequence[sympy.Symbol]):
        self.expr = expr
        self.variables = tuple(variables)
        self._index = {v: k for k, v in enumerate(self.variables)}
        self.ops: list[_Op] = []
        self._memo: dict[sympy.Basic, int] = {}
        self.root = self._compile(expr)

    # ------------------------------------------------------------- compilation
    def _emit(self, node, op: _Op) -> int:
        self.ops.append(op)
        self._memo[node] = len(self.ops) - 1
        return len(self.ops) - 1

    def _compile(self, node: sympy.Basic) -> int:
        if node in self._memo:
            return self._memo[node]
        c = self._compile
        if node.is_Symbol:
            if node not in self._index:
                raise UnsupportedExpression(f"free symbol {node} has no value or domain")
            return self._emit(node, _Op("var", (), self._index[node]))
        if node.is_Number or node in (sympy.pi, sympy.E) or isinstance(node, sympy.NumberSymbol):
            if node.is_Number and not node.is_real:
                raise UnsupportedExpression(f"non-real number {node}")
            return self._emit(node, _Op("const", (), node))
        if node is sympy.true or node is sympy.false:
            return self._emit(node, _Op("bool", (), bool(node)))
        if node.is_Add:
            return self._emit(node, _Op("add", tuple(c(a) for a in node.args)))
        if node.is_Mul:
            return self._emit(node, _Op("mul", tuple(c(a) for a in node.args)))
        if node.is_Pow:
            base, e = node.args
            if e.is_Integer:
                return self._emit(node, _Op("powi", (c(base),), int(e)))
            if e.is_Rational:
                return self._emit(node, _Op("powr", (c(base),), e))
            if base == sympy.E:
                return self._emit(node, _Op("fn", (c(e),), "exp"))
            return self._emit(node, _Op("fn", (c(e * sympy.log(base)),), "exp"))
        cls = type(node)
        if cls in _MONO_CLASSES:
            return self._emit(node, _Op("fn", (c(node.args[0]),), _MONO_CLASSES[cls]))
        if isinstance(node, sympy.erf):
            return self._emit(node, _Op("fn", (c(node.args[0]),), "erf"))
        if isinstance(node, sympy.sin):
            return self._emit(node, _Op("sin", (c(node.args[0]),)))
        if isinstance(node, sympy.cos):
            return self._emit(node, _Op("cos", (c(node.args[0]),)))
        if isinstance(node, sympy.tan):
            return self._emit(node, _Op("tan", (c(node.args[0]),)))
        if isinstance(node, sympy.cosh):
            return self._emit(node, _Op("cosh", (c(node.args[0]),)))
        if isinstance(node, sympy.Abs):
            return self._emit(node, _Op("abs", (c(node.args[0]),)))
        if isinstance(node, sympy.sign):
            return self._emit(node, _Op("sign", (c(node.args[0]),)))
        if isinstance(node, sympy.Heaviside):
            return self._emit(node, _Op("heaviside", (c(node.args[0]),)))
        if isinstance(node, (sympy.Min, sympy.Max)):
            kind = "min" if isinstance(node, sympy.Min) else "max"
            return self._emit(node, _Op(kind, tuple(c(a) for a in node.args)))
        if isinstance(node, sympy.atan2):
            return self._emit(node, _Op("atan2", (c(node.args[0]), c(node.args[1]))))
        if isinstance(node, sinc_d):
            return self._emit(node, _Op("sinc", (c(node.args[1]),), int(node.args[0])))
        if is_sinc(node):
            return self._emit(node, _Op("sinc", (c(node.args[0]),), 0))
        if is_wrap(node):
            return self._emit(node, _Op("wrap", (c(node.args[0]),)))
        if isinstance(node, sympy.Piecewise):
            args = []
            for value, cond in node.args:
                args += [c(value), c(cond)]
            return self._emit(node, _Op("piecewise", tuple(args)))
        if type(node) in _REL:
            return self._emit(node, _Op("cmp", (c(node.lhs), c(node.rhs)), _REL[type(node)]))
        if isinstance(node, sympy.And):
            return self._emit(node, _Op("and", tuple(c(a) for a in node.args)))
        if isinstance(node, sympy.Or):
            return self._emit(node, _Op("or", tuple(c(a) for a in node.args)))
        if isinstance(node, sympy.Not):
            return self._emit(node, _Op("not", (c(node.args[0]),)))
        raise UnsupportedExpression(f"cannot evaluate {type(node).__name__}: {node}")

    # ------------------------------------------------------------- intervals
    def interval(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Enclosures over boxes.

        Parameters
        ----------
        lo, hi : ndarray, shape (N, n)
            Lower and upper corners of N boxes, columns in ``variables`` order.

        Returns
        -------
        (ndarray, ndarray), each shape (N,)
            Lower and upper bounds, rigorous (outward rounded).
        """
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        n = lo.shape[0]
        vals: list = [None] * len(self.ops)
        for k, op in enumerate(self.ops):
            vals[k] = self._interval_op(op, vals, lo, hi, n)
        out_lo, out_hi = vals[self.root]
        return (np.broadcast_to(out_lo, (n,)).astype(float),
                np.broadcast_to(out_hi, (n,)).astype(float))

    def _interval_op(self, op: _Op, v, lo, hi, n):
        kind = op.kind
        a = [v[i] for i in op.args]
        if kind == "var":
            return lo[:, op.data], hi[:, op.data]
        if kind == "const":
            return _const_interval(op.data)
        if kind == "bool":
            return np.bool_(op.data), np.bool_(not op.data)
        if kind == "add":
            acc = a[0]
            for b in a[1:]:
                acc = _add(acc, b)
            return acc
        if kind == "mul":
            acc = a[0]
            for b in a[1:]:
                acc = _mul(acc, b)
            return acc
        if kind == "powi":
            return _powi(a[0], op.data)
        if kind == "powr":
            return _powr(a[0], float(op.data), op.data)
        if kind == "fn":
            name = op.data
            if name == "erf":
                from scipy.special import erf
                return _monotone(erf, a[0], exact_at=(0.0, 0.0), rng=(-1.0, 1.0))
            fn, _, exact, inc, dom, rng = _MONO[name]
            return _monotone(fn, a[0], exact_at=exact, increasing=inc, domain=dom, rng=rng)
        if kind in ("sin", "cos"):
            return _sin_cos(a[0], kind)
        if kind == "tan":
            return _tan(a[0])
        if kind == "cosh":
            return _cosh(a[0])
        if kind == "abs":
            x_lo, x_hi = a[0]
            out_lo = np.where(x_lo >= 0, x_lo, np.where(x_hi <= 0, -x_hi, 0.0))
            out_hi = np.maximum(np.abs(x_lo), np.abs(x_hi))
            return out_lo, out_hi
        if kind == "sign":
            x_lo, x_hi = a[0]
            out_lo = np.where(x_lo > 0, 1.0, np.where(x_lo >= 0, 0.0, -1.0))
            out_hi = np.where(x_hi < 0, -1.0, np.where(x_hi <= 0, 0.0, 1.0))
            return out_lo, out_hi
        if kind == "heaviside":
            x_lo, x_hi = a[0]
            return (np.where(x_lo > 0, 1.0, 0.0), np.where(x_hi < 0, 0.0, 1.0))
        if kind in ("min", "max"):
            f = np.minimum if kind == "min" else np.maximum
            out_lo, out_hi = a[0]
            for b in a[1:]:
                out_lo, out_hi = f(out_lo, b[0]), f(out_hi, b[1])
            return out_lo, out_hi
        if kind == "atan2":
            return _atan2_interval(a[0], a[1])
        if kind == "sinc":
            return _sinc_interval(a[0], op.data)
        if kind == "wrap":
            return _wrap_interval(a[0])
        if kind == "piecewise":
            out_lo = np.full(n, _INF)
            out_hi = np.full(n, -_INF)
            reach = np.ones(n, dtype=bool)
            for j in range(0, len(a), 2):
                (vlo, vhi), (may_t, may_f) = a[j], a[j + 1]
                active = reach & may_t
                out_lo = np.where(active, np.minimum(out_lo, vlo), out_lo)
                out_hi = np.where(active, np.maximum(out_hi, vhi), out_hi)
                reach = reach & may_f
            out_lo = np.where(reach, -_INF, out_lo)   # no branch certainly taken
            out_hi = np.where(reach, _INF, out_hi)
            return out_lo, out_hi
        if kind == "cmp":
            return _cmp(a[0], a[1], op.data)
        if kind == "and":
            t, f = a[0]
            for b in a[1:]:
                t, f = t & b[0], f | b[1]
            return t, f
        if kind == "or":
            t, f = a[0]
            for b in a[1:]:
                t, f = t | b[0], f & b[1]
            return t, f
        if kind == "not":
            return a[0][1], a[0][0]
        raise UnsupportedExpression(kind)

    # ------------------------------------------------------------- floats
    def numeric(self, points: np.ndarray) -> np.ndarray:
        """Float values at points (shape (N, n)); NaN where undefined."""
        x = np.asarray(points, dtype=float)
        n = x.shape[0]
        vals: list = [None] * len(self.ops)
        with np.errstate(all="ignore"):
            for k, op in enumerate(self.ops):
                vals[k] = self._numeric_op(op, vals, x)
        return np.broadcast_to(np.asarray(vals[self.root], dtype=float), (n,)).copy()

    def _numeric_op(self, op: _Op, v, x):
        kind = op.kind
        a = [v[i] for i in op.args]
        if kind == "var":
            return x[:, op.data]
        if kind == "const":
            return float(op.data)
        if kind == "bool":
            return np.bool_(op.data)
        if kind == "add":
            return sum(a[1:], a[0])
        if kind == "mul":
            out = a[0]
            for b in a[1:]:
                out = out * b
            return out
        if kind == "powi":
            return np.power(np.asarray(a[0], dtype=float), float(op.data))
        if kind == "powr":
            return np.power(np.asarray(a[0], dtype=float), float(op.data))
        if kind == "fn":
            if op.data == "erf":
                from scipy.special import erf
                return erf(a[0])
            return _MONO[op.data][0](a[0])
        simple = {"sin": np.sin, "cos": np.cos, "tan": np.tan, "cosh": np.cosh,
                  "abs": np.abs, "sign": np.sign, "wrap": _wrap_numeric}
        if kind in simple:
            return simple[kind](a[0])
        if kind == "heaviside":
            return np.where(a[0] > 0, 1.0, np.where(a[0] < 0, 0.0, 0.5))
        if kind == "min":
            return np.minimum.reduce(np.broadcast_arrays(*a))
        if kind == "max":
            return np.maximum.reduce(np.broadcast_arrays(*a))
        if kind == "atan2":
            return np.arctan2(a[0], a[1])
        if kind == "sinc":
            return _sinc_numeric(a[0], op.data)
        if kind == "piecewise":
            out = np.full(x.shape[0], np.nan)
            done = np.zeros(x.shape[0], dtype=bool)
            for j in range(0, len(a), 2):
                take = ~done & np.asarray(a[j + 1], dtype=bool)
                out = np.where(take, a[j], out)
                done = done | take
            return out
        if kind == "cmp":
            ops = {"<": np.less, "<=": np.less_equal, ">": np.greater,
                   ">=": np.greater_equal, "==": np.equal, "!=": np.not_equal}
            return ops[op.data](a[0], a[1])
        if kind == "and":
            return np.logical_and.reduce(np.broadcast_arrays(*a))
        if kind == "or":
            return np.logical_or.reduce(np.broadcast_arrays(*a))
        if kind == "not":
            return np.logical_not(a[0])
        raise UnsupportedExpression(kind)

    # ------------------------------------------------------------- mpmath
    def mp(self, point: Sequence, dps: int = 50):
        """The value at one point with mpmath at ``dps`` digits (point given exactly).

        Parameters
        ----------
        point : sequence of float, int or mpmath.mpf, in ``variables`` order
        dps : int

        Returns
        -------
        mpmath.mpf, or None where undefined (complex, division by zero, no branch).
        """
        with mpmath.workdps(dps):
            x = [mpmath.mpf(p) for p in point]
            vals: list = [None] * len(self.ops)
            try:
                for k, op in enumerate(self.ops):
                    vals[k] = self._mp_op(op, vals, x, dps)
            except (ZeroDivisionError, ValueError, _Undefined):
                return None
            out = vals[self.root]
            if isinstance(out, mpmath.mpc):
                return None
            return +out

    def _mp_op(self, op: _Op, v, x, dps):
        kind = op.kind
        a = [v[i] for i in op.args]
        if kind == "var":
            return x[op.data]
        if kind == "const":
            return _mp_const(op.data, dps)
        if kind == "bool":
            return bool(op.data)
        if kind == "add":
            return mpmath.fsum(a)
        if kind == "mul":
            out = mpmath.mpf(1)
            for b in a:
                out *= b
            return out
        if kind == "powi":
            return a[0] ** op.data
        if kind == "powr":
            if a[0] < 0 or (a[0] == 0 and op.data < 0):
                raise _Undefined()
            return a[0] ** _mp_const(op.data, dps)
        if kind == "fn":
            fn = _MONO[op.data][1]
            if op.data == "log" and a[0] <= 0:
                raise _Undefined()
            if op.data in ("asin", "acos", "atanh") and abs(a[0]) > 1:
                raise _Undefined()
            return fn(a[0])
        simple = {"sin": mpmath.sin, "cos": mpmath.cos, "tan": mpmath.tan,
                  "cosh": mpmath.cosh, "abs": abs, "sign": mpmath.sign, "wrap": _wrap_mp}
        if kind in simple:
            return simple[kind](a[0])
        if kind == "heaviside":
            return mpmath.mpf(1) if a[0] > 0 else (mpmath.mpf(0) if a[0] < 0
                                                   else mpmath.mpf(0.5))
        if kind == "min":
            return min(a)
        if kind == "max":
            return max(a)
        if kind == "atan2":
            return mpmath.atan2(a[0], a[1])
        if kind == "sinc":
            return _sinc_mp(a[0], op.data)
        if kind == "piecewise":
            for j in range(0, len(a), 2):
                if a[j + 1]:
                    return a[j]
            raise _Undefined()
        if kind == "cmp":
            l, r = a
            return {"<": l < r, "<=": l <= r, ">": l > r, ">=": l >= r, "==": l == r,
                    "!=": l != r}[op.data]
        if kind == "and":
            return all(a)
        if kind == "or":
            return any(a)
        if kind == "not":
            return not a[0]
        raise UnsupportedExpression(kind)


class _Undefined(Exception):
    pass


def _const_interval(value: sympy.Basic) -> tuple[float, float]:
    """A float interval around an exact sympy number (a point if it is a float)."""
    f = float(value)
    exact = sympy.Rational(value) if value.is_Float else value
    if exact.is_Rational and sympy.Rational(f) == exact:
        return f, f
    return float(np.nextafter(f, -_INF)), float(np.nextafter(f, _INF))


def _mp_const(value: sympy.Basic, dps: int):
    """An mpmath number for an exact sympy number."""
    if value.is_Integer:
        return mpmath.mpf(int(value))
    if value.is_Rational:
        return mpmath.mpf(int(value.p)) / int(value.q)
    if value.is_Float:
        return mpmath.mpf(value._mpf_)
    if value == sympy.pi:
        return +mpmath.pi
    if value == sympy.E:
        return +mpmath.e
    return mpmath.mpf(sympy.N(value, dps + 10)._mpf_)


def compile_program(expr: sympy.Basic, variables: Sequence[sympy.Symbol]) -> Program:
    """Compile ``expr`` over ``variables`` (see :class:`Program`)."""
    return Program(normalize_functions(expr), variables)


def interval_of(expr: sympy.Basic, variables: Sequence[sympy.Symbol],
                lo: Sequence[float], hi: Sequence[float]) -> tuple[float, float]:
    """Enclosure of ``expr`` over one box (convenience).

    Parameters
    ----------
    expr : sympy.Basic
    variables : sequence of sympy.Symbol
    lo, hi : sequence of float, the box corners in ``variables`` order

    Returns
    -------
    (float, float)
    """
    prog = compile_program(expr, variables)
    l, h = prog.interval(np.asarray([lo], dtype=float).reshape(1, -1),
                         np.asarray([hi], dtype=float).reshape(1, -1))
    return float(l[0]), float(h[0])
