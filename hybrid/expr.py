"""The safe expression language of automaton files: Python syntax, a whitelist, sympy.

Expressions are parsed with :func:`ast.parse` and the tree is walked against a whitelist
of node types, operators, names and functions; the sympy expression is built node by
node.  Nothing is ever evaluated: no ``eval``, ``exec``, ``sympify``, ``parse_expr`` or
``sympy.S`` on the text (all of those execute code).

The grammar (see ``docs/FORMAT.md``):

* arithmetic: int and float literals, names, ``+ - * / **``, unary ``-``/``+``,
  parentheses and calls (positional arguments only) of the functions in
  :data:`FUNCTIONS`; ``pi`` is the only built-in constant;
* a float literal is the exact rational of the decimal as written (``0.1`` is 1/10,
  so ``0.1 + 0.2 - 0.3`` is exactly 0); compiled code uses its nearest double;
* conditions: comparisons ``< <= > >=`` (chains ``a < b < c`` mean ``a < b and b < c``)
  joined by ``and``, ``or``, ``not``, and the literals ``True``/``False``;
* ``where(condition, a, b)`` is the value ``a`` where the condition holds, else ``b``;
* a guard (``when``) is exactly one comparison; a scenario value is a distribution
  ``uniform(a, b)``, ``normal(mu, sigma)``, ``choice(a, b, ...)`` or an expression.

Every error is an :class:`~hybrid.errors.ExpressionError` with the 0-based column of the
offending token, the token, and what is allowed instead.
"""
from __future__ import annotations

__all__ = [
    "parse_expression", "parse_condition", "parse_guard", "parse_distribution",
    "to_source", "NUMPY_FUNCTIONS", "wrap", "sinc",
]

import ast
import difflib
import math
import re
import unicodedata
import warnings
from dataclasses import dataclass
from types import MappingProxyType
from typing import Callable, Mapping, NoReturn

import mpmath
import numpy as np
import sympy
from sympy.core.function import ArgumentIndexError
from sympy.printing.precedence import precedence
from sympy.printing.str import StrPrinter

from .errors import ExpressionError
from .model import Distribution, Guard

# --------------------------------------------------------------------------- limits
#: Longest expression text accepted (characters).
MAX_LENGTH = 10_000
#: Deepest nesting accepted (levels of the syntax tree; a left-associative chain such
#: as ``a + b - c * d`` counts as one level, so long sums and products are fine).
MAX_DEPTH = 100
#: Largest exact number (in bits) a power of numbers may produce, e.g. ``2**14000``
#: is refused: it would take long to compute and print and mean nothing physically.
MAX_POWER_BITS = 14_000
#: Largest exponent of a power of an irrational number (``sqrt(2)**1000``).
MAX_SYMBOLIC_EXPONENT = 1_000
#: Largest magnitude of a numeric exponent of a non-constant base (``x**1000``;
#: ``x**(10**10)`` is refused: expanding or differentiating it would never end).
MAX_EXPONENT = 1_000


#: Decimal digits of a sympy Float made from a Python float (53 bits).
_FLOAT_DIGITS = 15
#: Above this size wrap(a) of an exact number stays unevaluated (evalf still works).
_EXACT_WRAP_LIMIT = 2**40


# --------------------------------------------------------------------------- functions
def _wrap_mpf(value: mpmath.mpf, prec: int) -> mpmath.mpf:
    """``pi - mod(pi - value, 2*pi)`` of a real mpmath number, correct to ``prec`` bits.

    Works at a precision that covers the size of ``value`` (the multiple of 2*pi
    taken away) and the smallness of the result (cancellation near 2*k*pi).
    """
    if not value:
        return value
    size = max(0, int(mpmath.mag(value)))
    bits = prec + 20 + size
    for _ in range(8):
        with mpmath.workprec(bits):
            result = mpmath.pi - (mpmath.pi - value) % (2 * mpmath.pi)
        small = max(0, -int(mpmath.mag(result))) if result else prec
        need = prec + 20 + size + small
        if bits >= need:
            break
        bits = need
    return result


class wrap(sympy.Function):
    r"""The angle ``a`` mapped into :math:`(-\pi, \pi]`: ``pi - Mod(pi - a, 2*pi)``.

    Evaluates exactly at exact real numbers of moderate size (``wrap(4)`` is
    ``4 - 2*pi``), to a float at floats (``wrap(4.0)``, like ``sin(4.0)``), is
    idempotent (``wrap(wrap(a))`` is ``wrap(a)``) and has derivative 1 (everywhere
    but at the jumps).
    """

    nargs = 1

    @classmethod
    def eval(cls, a: sympy.Expr) -> sympy.Expr | None:
        if isinstance(a, wrap):
            return a
        if not (a.is_number and a.is_extended_real and a.is_finite):
            return None
        if a.has(sympy.Float):
            value = a if a.is_Float else a.evalf(_FLOAT_DIGITS)
            if not value.is_Float:
                return None
            if value.is_zero:
                return value
            return sympy.Float(_wrap_mpf(mpmath.mpf(value._mpf_), value._prec),
                               precision=value._prec)
        if abs(a).evalf(5) > _EXACT_WRAP_LIMIT:
            return None   # sympy's exact Mod is unreliable here; evalf still works
        return cls._eval_rewrite_as_Mod(a)

    def fdiff(self, argindex: int = 1) -> sympy.Expr:
        if argindex != 1:
            raise ArgumentIndexError(self, argindex)
        return sympy.S.One

    @staticmethod
    def _eval_rewrite_as_Mod(a: sympy.Expr, **kwargs) -> sympy.Expr:
        return sympy.pi - sympy.Mod(sympy.pi - a, 2 * sympy.pi)

    def _eval_evalf(self, prec: int) -> sympy.Float | None:
        a = self.args[0]
        if not a.is_number:
            return None
        size = abs(a).evalf(5)
        extra = 0
        if size.is_Float and size:
            extra = max(0, int(mpmath.mag(mpmath.mpf(size._mpf_))))
        value = a.evalf(mpmath.libmp.prec_to_dps(prec + extra + 20))
        if not value.is_Float:
            return None
        return sympy.Float(_wrap_mpf(mpmath.mpf(value._mpf_), prec), precision=prec)

    def _eval_is_extended_real(self) -> bool | None:
        return True if self.args[0].is_extended_real else None

    def _eval_is_finite(self) -> bool | None:
        return True if self.args[0].is_extended_real else None


class sinc(sympy.sinc):
    r"""The unnormalised sinc, :math:`\sin(a)/a` with value 1 at 0.

    sympy's own :class:`sympy.sinc` (evaluation at 0 and multiples of pi, series,
    ``rewrite(sin)``, numeric evaluation through mpmath) with a derivative that is
    defined at 0: ``Piecewise(((a*cos(a) - sin(a))/a**2, Ne(a, 0)), (0, True))``.

    Notes
    -----
    Differentiating the piecewise derivative again gives 0 at exactly ``a = 0``, not
    the true value -1/3 of the second derivative there (sympy issue 11402).
    """

    def _numpycode(self, printer) -> str:
        # sympy's NumPy printer would write numpy.sinc(a/pi); lambdify's namespace
        # resolves `sinc` to NUMPY_FUNCTIONS["sinc"], which divides by pi itself.
        return f"sinc({printer._print(self.args[0])})"

    def fdiff(self, argindex: int = 1) -> sympy.Expr:
        if argindex != 1:
            raise ArgumentIndexError(self, argindex)
        a = self.args[0]
        return sympy.Piecewise(((a * sympy.cos(a) - sympy.sin(a)) / a**2, sympy.Ne(a, 0)),
                               (sympy.S.Zero, True))


def _wrap_numpy(a):
    """Numeric :class:`wrap`: ``a`` itself inside (-pi, pi), else
    ``pi - mod(pi - a, 2*pi)``, never returning -pi.

    Angles already inside are returned exactly (the formula would round a small angle
    to a multiple of ulp(pi)), which is also the cheap common case.  (``np.mod``
    rounds to ``2*pi`` for tiny negative arguments, which would give -pi.)
    """
    a = np.asarray(a, dtype=float)
    inside = np.abs(a) < np.pi
    if inside.all():
        return a
    r = np.pi - np.mod(np.pi - a, 2 * np.pi)
    return np.where(inside, a, np.where(r > -np.pi, r, r + 2 * np.pi))


def _sinc_numpy(a):
    """Numeric :class:`sinc`: ``np.sinc`` is the normalised sin(pi x)/(pi x)."""
    return np.sinc(np.asarray(a) / np.pi)


#: Numeric implementations of the custom functions, keyed by sympy class name, for
#: ``sympy.lambdify(args, expr, modules=[NUMPY_FUNCTIONS, "numpy"])``.
NUMPY_FUNCTIONS: dict[str, Callable] = {"wrap": _wrap_numpy, "sinc": _sinc_numpy}


@dataclass(frozen=True)
class _Function:
    """A whitelisted function: arity bounds, how to write it, the sympy builder."""

    low: int
    high: int | None          # None: no upper bound
    usage: str
    build: Callable[..., sympy.Expr] | None   # None: built specially (where)


def _hypot(a: sympy.Expr, b: sympy.Expr) -> sympy.Expr:
    return sympy.sqrt(a**2 + b**2)


_FUNCTIONS: Mapping[str, _Function] = MappingProxyType({
    "sin": _Function(1, 1, "sin(a)", sympy.sin),
    "cos": _Function(1, 1, "cos(a)", sympy.cos),
    "tan": _Function(1, 1, "tan(a)", sympy.tan),
    "asin": _Function(1, 1, "asin(a)", sympy.asin),
    "acos": _Function(1, 1, "acos(a)", sympy.acos),
    "atan": _Function(1, 1, "atan(a)", sympy.atan),
    "atan2": _Function(2, 2, "atan2(y, x)", sympy.atan2),
    "sinh": _Function(1, 1, "sinh(a)", sympy.sinh),
    "cosh": _Function(1, 1, "cosh(a)", sympy.cosh),
    "tanh": _Function(1, 1, "tanh(a)", sympy.tanh),
    "exp": _Function(1, 1, "exp(a)", sympy.exp),
    "log": _Function(1, 1, "log(a)", sympy.log),
    "sqrt": _Function(1, 1, "sqrt(a)", sympy.sqrt),
    "abs": _Function(1, 1, "abs(a)", sympy.Abs),
    "sign": _Function(1, 1, "sign(a)", sympy.sign),
    "min": _Function(2, None, "min(a, b, ...)", sympy.Min),
    "max": _Function(2, None, "max(a, b, ...)", sympy.Max),
    "hypot": _Function(2, 2, "hypot(a, b)", _hypot),
    "sinc": _Function(1, 1, "sinc(a)", sinc),
    "wrap": _Function(1, 1, "wrap(a)", wrap),
    "where": _Function(3, 3, "where(condition, a, b)", None),
})

_DISTRIBUTIONS: Mapping[str, _Function] = MappingProxyType({
    "uniform": _Function(2, 2, "uniform(low, high)", None),
    "normal": _Function(2, 2, "normal(mean, std)", None),
    "choice": _Function(1, None, "choice(a, b, ...)", None),
})

#: The functions an expression may call.
FUNCTIONS: tuple[str, ...] = tuple(_FUNCTIONS)

_ALLOWED = ("numbers, names, + - * / **, parentheses and the functions "
            + " ".join(FUNCTIONS))
_CONDITIONS = "comparisons < <= > >= joined by and, or, not"
_GUARD_RULE = ("`when` must be one comparison lhs OP rhs with OP one of < <= > >= "
               "(or == for a surface crossed in either direction); put other "
               "conditions in `provided`")

_BINARY_SYMBOLS: Mapping[type, str] = MappingProxyType({
    ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**",
    ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.BitXor: "^",
    ast.BitOr: "|", ast.BitAnd: "&", ast.LShift: "<<", ast.RShift: ">>",
})
_COMPARE_SYMBOLS: Mapping[type, str] = MappingProxyType({
    ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==",
    ast.NotEq: "!=", ast.Is: "is", ast.IsNot: "is", ast.In: "in", ast.NotIn: "not",
})
_RELATIONS: Mapping[type, Callable[[sympy.Expr, sympy.Expr], sympy.Basic]] = \
    MappingProxyType({ast.Lt: sympy.Lt, ast.LtE: sympy.Le, ast.Gt: sympy.Gt,
                      ast.GtE: sympy.Ge})
#: Operators whose left operand does not add a nesting level (left-associative chains).
_CHAIN_OPS = (ast.Add, ast.Sub, ast.Mult, ast.Div)

_OPERATOR_ERRORS: Mapping[type, str] = MappingProxyType({
    ast.BitXor: "`^` is not a power (in Python it is bitwise xor); use ** as in x**2",
    ast.FloorDiv: "`//` (floor division) is not allowed; use / ",
    ast.Mod: "`%` (modulo) is not allowed; use wrap(a) for angles",
    ast.MatMult: "`@` (matrix product) is not allowed",
    ast.BitOr: "`|` is not allowed; join conditions with `or`",
    ast.BitAnd: "`&` is not allowed; join conditions with `and`",
    ast.LShift: "`<<` (bit shift) is not allowed",
    ast.RShift: "`>>` (bit shift) is not allowed",
    ast.Invert: "`~` is not allowed; negate a condition with `not`",
    ast.Eq: ("`==` is not allowed here: exact equality of real numbers practically "
             "never holds along a flow; use <= or >= (only a whole `when` may be "
             "`lhs == rhs`: a surface crossed in either direction)"),
    ast.NotEq: ("`!=` is not allowed: exact (in)equality of real numbers is not "
                "meaningful along a flow; use < or >"),
    ast.Is: "`is` is not allowed; use comparisons < <= > >=",
    ast.IsNot: "`is not` is not allowed; use comparisons < <= > >=",
    ast.In: "`in` is not allowed; use comparisons < <= > >=",
    ast.NotIn: "`not in` is not allowed; use comparisons < <= > >=",
})

_NODE_ERRORS: Mapping[type, str] = MappingProxyType({
    ast.Attribute: "attribute access is not allowed",
    ast.Subscript: "indexing (x[...]) is not allowed",
    ast.Slice: "slices are not allowed",
    ast.Lambda: "lambda is not allowed",
    ast.ListComp: "comprehensions are not allowed",
    ast.SetComp: "comprehensions are not allowed",
    ast.DictComp: "comprehensions are not allowed",
    ast.GeneratorExp: "generator expressions are not allowed",
    ast.List: "lists are not allowed",
    ast.Tuple: "tuples are not allowed (a stray comma?)",
    ast.Set: "sets are not allowed",
    ast.Dict: "dicts are not allowed",
    ast.JoinedStr: "f-strings are not allowed",
    ast.FormattedValue: "f-strings are not allowed",
    ast.Starred: "starred arguments (*args) are not allowed",
    ast.NamedExpr: "assignment expressions (:=) are not allowed",
    ast.IfExp: ("conditional expressions `a if c else b` are not allowed; "
                "use where(c, a, b)"),
    ast.Await: "await is not allowed",
    ast.Yield: "yield is not allowed",
    ast.YieldFrom: "yield is not allowed",
    ast.keyword: "keyword arguments are not allowed; pass arguments by position",
})
_ALLOWED_NODES = (ast.Expression, ast.Constant, ast.Name, ast.BinOp, ast.UnaryOp,
                  ast.Call, ast.Compare, ast.BoolOp)
_OPERATOR_NODES = (ast.expr_context, ast.operator, ast.unaryop, ast.cmpop, ast.boolop)


# --------------------------------------------------------------------------- helpers
def _suggest(word: str, candidates) -> str:
    """`` did you mean 'x'?`` for the closest candidate, or ``""``."""
    close = difflib.get_close_matches(word, sorted(set(candidates)), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _listing(words, limit: int = 20) -> str:
    words = sorted(set(words))
    shown = ", ".join(words[:limit])
    return shown + (", ..." if len(words) > limit else "") if words else "(none)"


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


#: A decimal float literal as Python (or YAML) writes it: ``1.5``, ``.5``, ``5.``,
#: ``1e-9``, ``-2.5E+3``, ``1_000.5``.
_DECIMAL = re.compile(r"[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)"
                      r"(?:[eE][-+]?[0-9][0-9_]*)?")


def _underflows(value: float, text: str) -> bool:
    """Whether a literal ``text`` is not zero but its double ``value`` is (1e-400)."""
    if value != 0:
        return False
    mantissa = re.split(r"[eE]", text.strip(), maxsplit=1)[0]
    return bool(_DECIMAL.fullmatch(text.strip())) and bool(re.search(r"[1-9]", mantissa))


def _number(value: int | float, text: str = "") -> sympy.Expr:
    """The exact sympy number of a Python int or float.

    A float is the exact rational of the decimal as written: ``text`` (the literal's
    source) when it is a decimal literal of that float, else the float's shortest
    decimal, ``repr(value)`` (the same for any literal of up to 15 significant
    digits).  So ``0.1`` is 1/10 and ``1e-300`` is 1/10**300; simulation uses the
    nearest double of it, which is ``value`` again.

    Raises ExpressionError for a float that is not finite (``1e400``) or that is
    written non-zero but is zero as a double (``1e-400``).
    """
    if isinstance(value, int):
        return sympy.Integer(value)
    if not math.isfinite(value) or _underflows(value, text):
        raise ExpressionError(f"{text or repr(value)} is out of the range of floating "
                              "point", text)
    if value == 0:   # (and never Rational("0e999999999"), which computes 10**999999999)
        return sympy.S.Zero
    literal = text.strip().replace("_", "")
    if _DECIMAL.fullmatch(literal):
        number = sympy.Rational(literal)
        if number.p / number.q == value:   # int / int is correctly rounded
            return number
    return sympy.Rational(repr(value))


def _not_a_value(kind: str, value: object) -> ExpressionError:
    hint = (" (YAML reads yes/no/on/off/true/false as booleans; quote the value)"
            if isinstance(value, bool) else "")
    return ExpressionError(f"expected {kind}, got {type(value).__name__} {value!r}{hint}")


_UNDEFINED = (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)


def _not_a_double(number: sympy.Float) -> bool:
    """Whether a (53-bit) sympy Float lies outside the range of a float (1e-400)."""
    return number._prec <= 53 and sympy.Float(float(number)) != number


def _power_too_large(base: sympy.Expr, exponent: sympy.Expr) -> bool:
    """Whether ``base**exponent`` of exact numbers would be an absurdly large number.

    (``9**9**9`` would take minutes and gigabytes; a float power is computed in
    floating point and checked for its range afterwards.)
    """
    if not (base.is_number and exponent.is_Number) or base in (0, 1, -1):
        return False
    if base.is_Float or exponent.is_Float:
        return False
    if base.is_Rational:
        bits = max(abs(base.p), base.q).bit_length()
        return abs(exponent) * bits > MAX_POWER_BITS
    return abs(exponent) > MAX_SYMBOLIC_EXPONENT


def _float_power(base: sympy.Rational, exponent: sympy.Rational) -> sympy.Float:
    """``base**exponent`` of a fraction as a 53-bit Float, computed with enough
    bits that the rounding of ``base`` does not grow with the exponent."""
    bits = 80 + max(abs(exponent.p), exponent.q).bit_length()
    with mpmath.workprec(bits):
        power = (int(exponent.p) if exponent.q == 1
                 else mpmath.mpf(exponent.p) / exponent.q)
        value = (mpmath.mpf(base.p) / base.q) ** power
    return sympy.Float(value, precision=53)


# --------------------------------------------------------------------------- the parser
class _Parser:
    """Walks the tree of one expression text; every error points into that text.

    ``text`` is the text as written; ``source`` the part given to :func:`ast.parse`
    (without leading blanks, which Python would reject as an indentation), starting at
    character ``shift`` of ``text``.
    """

    def __init__(self, text: str, names: Mapping[str, sympy.Symbol]):
        self.text = text
        self.names = names
        self.source = text.lstrip(" \t\f")
        self.shift = len(text) - len(self.source)
        self.starts = [0] + [m.end() for m in re.finditer(r"\r\n|\r|\n", self.source)]
        # The one node where `==` is allowed: the top comparison of a `when` (a
        # surface crossed in either direction), set by parse(crossing=True).
        self.crossing_node: ast.AST | None = None

    # ------------------------------------------------------------ positions, errors
    def offset(self, lineno: int, col_bytes: int) -> int:
        """Character offset in ``text`` of an ast position (line, UTF-8 byte column)."""
        lineno = min(max(lineno, 1), len(self.starts))
        start = self.starts[lineno - 1]
        end = self.starts[lineno] if lineno < len(self.starts) else len(self.source)
        line = self.source[start:end].encode("utf-8")
        return self.shift + start + len(line[:col_bytes].decode("utf-8", errors="ignore"))

    def start(self, node: ast.AST) -> int:
        return self.offset(node.lineno, node.col_offset)

    def end(self, node: ast.AST) -> int:
        return self.offset(node.end_lineno, node.end_col_offset)

    def span(self, node: ast.AST) -> tuple[int, str]:
        """Column and token of a node: where to point and what to show."""
        if not hasattr(node, "lineno"):   # ast.arguments, ast.comprehension
            return 0, ""
        if isinstance(node, (ast.Attribute, ast.Subscript)):
            # point at the `.` or `[`, not at the object in front of it
            column = self.end(node.value)
            rest = self.text[column:self.end(node)]
            return column + (len(rest) - len(rest.lstrip(" \t)"))), rest.lstrip(" \t)")
        column = self.start(node)
        return column, self.text[column:self.end(node)]

    def operator(self, left: ast.AST, right: ast.AST, symbol: str) -> tuple[int, str]:
        """Column and token of the operator ``symbol`` between two operands."""
        low, high = self.end(left), self.start(right)
        found = self.text.find(symbol, low, high)
        return (found, symbol) if found >= 0 else (low, symbol)

    def fail(self, message: str, where: ast.AST | tuple[int, str]) -> NoReturn:
        column, token = self.span(where) if isinstance(where, ast.AST) else where
        raise ExpressionError(message, self.text, column, token)

    def binop_span(self, node: ast.BinOp) -> tuple[int, str]:
        return self.operator(node.left, node.right, _BINARY_SYMBOLS[type(node.op)])

    # ------------------------------------------------------------ parsing, screening
    def parse(self, crossing: bool = False) -> ast.expr:
        """The body of the parsed text, screened against the whitelist.

        ``crossing``: a top comparison ``lhs == rhs`` is allowed (a `when` crossed in
        either direction); ``==`` anywhere else stays an error.
        """
        try:
            with warnings.catch_warnings():   # e.g. "invalid decimal literal" for 1x
                warnings.simplefilter("ignore", SyntaxWarning)
                warnings.simplefilter("ignore", DeprecationWarning)
                tree = ast.parse(self.source, mode="eval")
        except SyntaxError as err:
            self.syntax_error(err)
        except (RecursionError, MemoryError):  # the parser's own "too complex"
            raise ExpressionError("expression too long or too deeply nested for the "
                                  "parser; split it into `let` definitions",
                                  self.text) from None
        except ValueError as err:  # null bytes before Python 3.12
            raise ExpressionError(f"syntax error: {err}", self.text) from None
        body = tree.body
        if crossing and isinstance(body, ast.Compare) and len(body.ops) == 1:
            self.crossing_node = body
        self.screen(tree)
        return tree.body

    def syntax_error(self, err: SyntaxError) -> NoReturn:
        if err.lineno and err.offset and err.offset > 0:
            lineno = min(max(err.lineno, 1), len(self.starts))
            column = self.shift + self.starts[lineno - 1] + err.offset - 1
        else:
            column = len(self.text)
        column = min(max(column, 0), len(self.text))
        message = (err.msg or "invalid syntax").removesuffix(" (<unknown>, line 1)")
        raise ExpressionError(f"syntax error: {message}; expected an expression of "
                              f"{_ALLOWED}", self.text, column,
                              self.text[column:column + 1]) from None

    def screen(self, tree: ast.Expression) -> None:
        """Reject every node, operator and constant outside the grammar.

        Walks the tree without recursion and reports the leftmost offence against the
        grammar (so that ``__import__('os').system`` is refused at ``__import__``);
        calls of unknown functions come after those (``f(x=1)``: keyword arguments).
        """
        offences: list[tuple[int, int, int, str, tuple[int, str]]] = []
        stack: list[tuple[ast.AST, int]] = [(tree.body, 1)]
        while stack:
            node, depth = stack.pop()
            if depth > MAX_DEPTH:
                self.fail(f"expression nested too deeply (more than {MAX_DEPTH} levels)",
                          node)
            problem = self.offence(node)
            if problem is not None:
                message, where = problem
                rank = 1 if isinstance(node, ast.Call) else 0
                offences.append((rank, where[0], len(offences), message, where))
            for child in ast.iter_child_nodes(node):
                if isinstance(child, _OPERATOR_NODES):
                    continue
                chained = (isinstance(node, ast.BinOp) and isinstance(node.op, _CHAIN_OPS)
                           and child is node.left)
                stack.append((child, depth if chained else depth + 1))
        if offences:
            *_, message, where = min(offences)
            self.fail(message, where)

    def offence(self, node: ast.AST) -> tuple[str, tuple[int, str]] | None:
        """What is wrong with one node by itself (not its context), or None."""
        if isinstance(node, ast.Name):
            if node.id.startswith("__"):
                return (f"names starting with '__' are not allowed ({node.id}); "
                        f"expressions may only use {_ALLOWED}"), self.span(node)
            return None
        if isinstance(node, ast.Constant):
            value = node.value
            if isinstance(value, (bool, int, float)):
                return None
            kinds = {str: "strings are not allowed", bytes: "bytes are not allowed",
                     complex: "complex numbers are not allowed"}
            message = kinds.get(type(value), f"{value!r} is not allowed")
            return f"{message}; expressions may only use {_ALLOWED}", self.span(node)
        if isinstance(node, ast.BinOp):
            if not isinstance(node.op, (*_CHAIN_OPS, ast.Pow)):
                message = _OPERATOR_ERRORS.get(type(node.op), "operator not allowed")
                return (f"{message}; the operators are + - * / **",
                        self.binop_span(node))
            return None
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.Invert):
                return _OPERATOR_ERRORS[ast.Invert], self.span(node)
            return None
        if isinstance(node, ast.Call):
            problem = self.call_offence(node)
            return None if problem is None else (problem, self.span(node.func))
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            for k, op in enumerate(node.ops):
                if node is self.crossing_node and isinstance(op, ast.Eq):
                    continue
                if type(op) not in _RELATIONS:
                    where = self.operator(operands[k], operands[k + 1],
                                          _COMPARE_SYMBOLS[type(op)])
                    return _OPERATOR_ERRORS[type(op)], where
            return None
        if isinstance(node, _ALLOWED_NODES):
            return None
        if not hasattr(node, "col_offset"):   # ast.arguments, ast.comprehension, ...
            return None
        if isinstance(node, ast.arg):
            return None                        # reported with its lambda
        message = _NODE_ERRORS.get(type(node), f"{type(node).__name__} is not allowed")
        return f"{message}; expressions may only use {_ALLOWED}", self.span(node)

    # ------------------------------------------------------------ arithmetic
    def checked(self, result: sympy.Basic, where: ast.AST | tuple[int, str]) -> sympy.Expr:
        """``result`` if it is a defined real value; an error at ``where`` if not."""
        if result.has(*_UNDEFINED):
            self.fail("the value is undefined or infinite here (division by zero?)",
                      where)
        if any(_not_a_double(number) for number in result.atoms(sympy.Float)):
            self.fail("number out of the range of floating point", where)
        if isinstance(result, sympy.Expr) and (result.is_extended_real is False
                                               or result.has(sympy.I)):
            # sqrt(-1), log(-1), asin(2), but also sqrt(-exp(x)) = I*exp(x/2)
            self.fail(f"the value {to_source(result)} is not a real number", where)
        return result

    def arith(self, node: ast.expr) -> sympy.Expr:
        """The sympy value of an arithmetic node."""
        if isinstance(node, ast.BinOp):
            return self.binop(node)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool):
                self.fail(f"{node.value} is a condition, not a number", node)
            literal = self.span(node)[1]
            if isinstance(node.value, float) and (not math.isfinite(node.value)
                                                  or _underflows(node.value, literal)):
                self.fail("number out of the range of floating point", node)
            return _number(node.value, literal)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.Not):
                self.fail("a condition (`not ...`) cannot be used as a number; "
                          "use where(condition, a, b)", node)
            value = self.arith(node.operand)
            return -value if isinstance(node.op, ast.USub) else value
        if isinstance(node, ast.Call):
            return self.call(node)
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            self.fail("a condition cannot be used as a number; "
                      "use where(condition, a, b)", node)
        self.fail(f"expected an expression of {_ALLOWED}", node)  # pragma: no cover

    def binop(self, node: ast.BinOp) -> sympy.Expr:
        if isinstance(node.op, ast.Pow):
            base, exponent = self.arith(node.left), self.arith(node.right)
            if _power_too_large(base, exponent) and base.is_Rational and base.q != 1 \
                    and exponent.is_Rational:
                # (1 + 1e-9)**10**10 has billions of digits exactly: a fraction to a
                # huge power is a float (correctly rounded; its range checked here).
                if base.is_negative and exponent.q != 1:
                    shown = self.text[self.start(node):self.end(node)]
                    self.fail(f"the value of `{shown}` is not a real number", node)
                return self.checked(_float_power(base, exponent), self.binop_span(node))
            if _power_too_large(base, exponent):
                shown = self.text[self.start(node):self.end(node)]
                self.fail(f"the power `{shown}` is too large to compute exactly (more "
                          f"than {MAX_POWER_BITS} bits, or an exponent of an irrational "
                          f"number above {MAX_SYMBOLIC_EXPONENT}; docs/FORMAT.md, "
                          "Limits)", self.binop_span(node))
            if exponent.is_Number and not base.is_number and \
                    abs(exponent) > MAX_EXPONENT:
                shown = self.text[self.start(node):self.end(node)]
                self.fail(f"the exponent {to_source(exponent)} of `{shown}` is larger in "
                          f"magnitude than {MAX_EXPONENT}, the limit for a non-constant "
                          "base (docs/FORMAT.md, Limits)", self.binop_span(node))
            return self.build(sympy.Pow, (base, exponent), self.binop_span(node))
        # A left-associative chain a + b - c * d / e ..., walked without recursion.
        spine = []
        while isinstance(node, ast.BinOp) and isinstance(node.op, _CHAIN_OPS):
            spine.append(node)
            node = node.left
        terms = [self.arith(node)]
        for link in reversed(spine):
            right = self.arith(link.right)
            if isinstance(link.op, ast.Add):
                terms.append(right)
            elif isinstance(link.op, ast.Sub):
                terms.append(-right)
            else:
                where = self.binop_span(link)
                left = self.build(sympy.Add, terms, where)
                terms = [self.build(sympy.Mul, (left, right), where)
                         if isinstance(link.op, ast.Mult) else
                         self.build(lambda a, b: a / b, (left, right), where)]
        return self.build(sympy.Add, terms, self.binop_span(spine[0]))

    def build(self, function: Callable[..., sympy.Basic], args,
              where: ast.AST | tuple[int, str]) -> sympy.Expr:
        """``function(*args)``, checked; sympy's own complaints become errors here."""
        try:
            result = function(*args)
        except (TypeError, ValueError, ArithmeticError) as err:
            self.fail(f"cannot compute this: {err}", where)
        return self.checked(result, where)

    def name(self, node: ast.Name) -> sympy.Expr:
        name = node.id
        if name in self.names:
            return self.names[name]
        if name == "pi":
            return sympy.pi
        if name in _FUNCTIONS:
            self.fail(f"{name!r} is a function; call it as {_FUNCTIONS[name].usage}", node)
        if name in _DISTRIBUTIONS:
            self.fail(f"{name!r} is a distribution, allowed only as a whole scenario "
                      f"value {_DISTRIBUTIONS[name].usage}", node)
        hint = _suggest(name, [*self.names, "pi", *_FUNCTIONS])
        self.fail(f"unknown name {name!r}{hint} (names: {_listing([*self.names, 'pi'])})",
                  node)

    def call_offence(self, node: ast.Call) -> str | None:
        """What is wrong with calling ``node.func``, or None for a whitelisted function."""
        if not isinstance(node.func, ast.Name):
            return f"only the functions {' '.join(FUNCTIONS)} can be called"
        name = node.func.id
        if name in _FUNCTIONS or name in _DISTRIBUTIONS or name.startswith("__"):
            return None   # distributions: see call(); dunder names: see offence()
        if name in self.names:
            return f"{name!r} is not a function; to multiply write {name}*(...)"
        hint = _suggest(name, _FUNCTIONS) or _suggest(name, self.names)
        return f"unknown function {name!r}{hint}; the functions are {' '.join(FUNCTIONS)}"

    def call(self, node: ast.Call) -> sympy.Expr:
        problem = self.call_offence(node)
        if problem is not None:   # pragma: no cover - screen() reports it first
            self.fail(problem, node.func)
        name = node.func.id
        if name in _DISTRIBUTIONS:
            self.fail(f"a distribution {_DISTRIBUTIONS[name].usage} is allowed only as "
                      f"the whole value of a scenario entry", node.func)
        function = _FUNCTIONS[name]
        self.arity(node, function)
        if function.build is None:   # where(condition, a, b)
            condition = self.cond(node.args[0])
            a, b = self.arith(node.args[1]), self.arith(node.args[2])
            return self.build(lambda: sympy.Piecewise((a, condition), (b, True)), (), node)
        args = [self.arith(arg) for arg in node.args]
        return self.build(function.build, args, node)

    def arity(self, node: ast.Call, function: _Function) -> None:
        count = len(node.args)
        if count < function.low or (function.high is not None and count > function.high):
            plural = "s" if function.low != 1 else ""
            wanted = f"{function.low} argument{plural}"
            if function.high is None:
                wanted = "at least " + wanted
            self.fail(f"{node.func.id}() takes {wanted}, as in {function.usage}; "
                      f"got {count}", node)

    # ------------------------------------------------------------ conditions
    def cond(self, node: ast.expr) -> sympy.Basic:
        """The sympy boolean of a condition node."""
        if isinstance(node, ast.Compare):
            operands = [self.arith(o) for o in (node.left, *node.comparators)]
            relations = [self.build(_RELATIONS[type(op)], (operands[k], operands[k + 1]),
                                    node)
                         for k, op in enumerate(node.ops)]
            return relations[0] if len(relations) == 1 else sympy.And(*relations)
        if isinstance(node, ast.BoolOp):
            join = sympy.And if isinstance(node.op, ast.And) else sympy.Or
            return join(*(self.cond(value) for value in node.values))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return sympy.Not(self.cond(node.operand))
        if isinstance(node, ast.Constant) and isinstance(node.value, bool):
            return sympy.true if node.value else sympy.false
        self.fail(f"expected a condition ({_CONDITIONS}, e.g. x > 0), "
                  f"got an arithmetic expression", node)


def _parser(text: object, names: Mapping[str, sympy.Symbol], kind: str) -> _Parser:
    """A parser for ``text`` after the checks that need no parsing."""
    if not isinstance(text, str):
        raise _not_a_value(kind, text)
    if not text.strip():
        raise ExpressionError(f"empty text; expected {kind}", text)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression too long ({len(text)} characters; "
                              f"at most {MAX_LENGTH})", text[:80] + "...")
    _check_ascii(text)
    return _Parser(text, names)


def _check_ascii(text: str) -> None:
    """Refuse any non-ASCII character before :func:`ast.parse` sees the text.

    Python NFKC-folds identifiers (``ſin`` is ``sin``, ``𝑥`` is ``x``), so a name that
    looks different would silently mean another; expressions are ASCII only.
    """
    for column, char in enumerate(text):
        if ord(char) > 127:
            name = unicodedata.name(char, "")
            what = f"U+{ord(char):04X}" + (f" {name}" if name else "")
            raise ExpressionError(
                f"non-ASCII character {char!r} ({what}) at column {column + 1}: "
                "expressions use ASCII only (letters, digits, _, operators); Python "
                "would fold some such names into others (e.g. ſin into sin)", text,
                column, char)


def _guarded(run: Callable[[], object], text: object):
    """``run()``, with a RecursionError (never expected) turned into an error."""
    try:
        return run()
    except RecursionError:
        raise ExpressionError("expression too complex", str(text)[:200]) from None


# --------------------------------------------------------------------------- public API
def parse_expression(text: str | int | float,
                     names: Mapping[str, sympy.Symbol]) -> sympy.Expr:
    """Parse an arithmetic expression.

    Parameters
    ----------
    text : str, int or float
        The expression as written, or a number (YAML reads ``2.5`` as a float).
    names : mapping of str to sympy.Symbol
        Every name the expression may use; ``pi`` is always allowed too.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ExpressionError
        If the text is not in the grammar, uses an unknown name or function, or its
        value is undefined (``1/0``) or not real (``sqrt(-1)``).

    Examples
    --------
    >>> from hybrid.model import symbol
    >>> parse_expression("2*x + hypot(3, 4)", {"x": symbol("x")})
    2*x + 5
    """
    if _is_number(text):
        return _number(text, str(text))

    def run() -> sympy.Expr:
        parser = _parser(text, names, "an expression")
        return parser.arith(parser.parse())
    return _guarded(run, text)


def parse_condition(text: str | bool, names: Mapping[str, sympy.Symbol]) -> sympy.Basic:
    """Parse a condition: comparisons ``< <= > >=`` joined by ``and``, ``or``, ``not``.

    Parameters
    ----------
    text : str or bool
        The condition as written; ``True``/``False`` (also as Python bools) are allowed.
    names : mapping of str to sympy.Symbol

    Returns
    -------
    sympy.Basic
        A sympy boolean: relationals (Lt, Le, Gt, Ge) joined by And/Or/Not, or
        ``sympy.true``/``sympy.false``.

    Raises
    ------
    ExpressionError
    """
    if isinstance(text, bool):
        return sympy.true if text else sympy.false

    def run() -> sympy.Basic:
        parser = _parser(text, names, "a condition")
        return parser.cond(parser.parse())
    return _guarded(run, text)


def parse_guard(text: str, names: Mapping[str, sympy.Symbol]) -> Guard:
    """Parse a ``when`` condition: exactly one comparison ``lhs OP rhs``.

    Parameters
    ----------
    text : str
    names : mapping of str to sympy.Symbol

    Returns
    -------
    Guard
        ``function = lhs - rhs`` for ``<``/``<=`` and ``rhs - lhs`` for ``>``/``>=``,
        so that the guard holds iff ``function <= 0`` (``< 0`` when ``strict``);
        for ``==``, ``function = lhs - rhs`` with ``either`` set: the transition fires
        when ``function`` changes sign along a flow, in either direction.

    Raises
    ------
    ExpressionError
        If the text is not one comparison (``and``, ``or``, ``not``, chains) or not in
        the grammar.
    """
    if not isinstance(text, str):
        raise _not_a_value("one comparison lhs OP rhs", text)

    def run() -> Guard:
        parser = _parser(text, names, "one comparison lhs OP rhs")
        body = parser.parse(crossing=True)
        if not (isinstance(body, ast.Compare) and len(body.ops) == 1):
            parser.fail(_GUARD_RULE, body)
        lhs, rhs = parser.arith(body.left), parser.arith(body.comparators[0])
        op = body.ops[0]
        if isinstance(op, (ast.Lt, ast.LtE, ast.Eq)):
            function = lhs - rhs
        else:
            function = rhs - lhs
        function = parser.checked(function, body)
        return Guard(function=function, strict=isinstance(op, (ast.Lt, ast.Gt)),
                     text=text, either=isinstance(op, ast.Eq))
    return _guarded(run, text)


def parse_distribution(text: str | int | float,
                       names: Mapping[str, sympy.Symbol]) -> Distribution:
    """Parse a scenario value: ``uniform(a, b)``, ``normal(mu, sigma)``,
    ``choice(a, b, ...)`` or a plain expression (kind ``"fixed"``).

    Parameters
    ----------
    text : str, int or float
    names : mapping of str to sympy.Symbol
        The names the arguments may use.

    Returns
    -------
    Distribution
        ``kind`` and ``args`` (sympy expressions); a plain expression ``e`` gives
        ``Distribution("fixed", (e,))``.

    Raises
    ------
    ExpressionError
        For a wrong number of arguments, ``uniform(a, b)`` with numbers ``a >= b``,
        ``normal(mu, sigma)`` with a number ``sigma <= 0``, or any expression error.
    """
    if _is_number(text):
        return Distribution("fixed", (_number(text, str(text)),), str(text))

    def run() -> Distribution:
        parser = _parser(text, names, "a distribution or an expression")
        body = parser.parse()
        if not (isinstance(body, ast.Call) and isinstance(body.func, ast.Name)
                and body.func.id in _DISTRIBUTIONS):
            return Distribution("fixed", (parser.arith(body),), text)
        kind = body.func.id
        parser.arity(body, _DISTRIBUTIONS[kind])
        args = tuple(parser.arith(arg) for arg in body.args)
        if kind == "uniform" and (args[1] - args[0]).is_positive is False:
            parser.fail(f"uniform(low, high) needs low < high; got low = "
                        f"{to_source(args[0])}, high = {to_source(args[1])}", body)
        if kind == "normal" and args[1].is_positive is False:
            parser.fail(f"normal(mean, std) needs std > 0; got std = "
                        f"{to_source(args[1])}",
                        body.args[1])
        return Distribution(kind, args, text)
    return _guarded(run, text)


# --------------------------------------------------------------------------- printing
#: Most significant digits of an exact number printed as a decimal rather than p/q
#: (2**-100 is a finite decimal of 70 digits).
_DECIMAL_DIGITS = 30


def _decimal_text(number: sympy.Rational) -> str | None:
    """The exact decimal of a rational, as Python writes floats (``0.3``, ``1e-300``,
    ``-2.5e+20``), or None if it is not a finite decimal of a few digits (1/3)."""
    p, q = int(number.p), int(number.q)
    twos = (q & -q).bit_length() - 1
    fives, rest = 0, q >> twos
    while rest % 5 == 0:
        rest //= 5
        fives += 1
    if rest != 1:
        return None
    places = max(twos, fives)                  # number = m / 10**places
    m = abs(p) * (10**places // q)
    digits = str(m)
    stripped = digits.rstrip("0")
    exponent = len(digits) - len(stripped) - places   # number = stripped * 10**exponent
    digits = stripped
    if len(digits) > _DECIMAL_DIGITS:
        return None
    sign = "-" if p < 0 else ""
    point = len(digits) + exponent             # digits before the decimal point
    if -4 <= point - 1 < 16:                   # the range where repr is positional
        if exponent >= 0:
            return f"{sign}{digits}{'0' * exponent}"
        if point > 0:
            return f"{sign}{digits[:point]}.{digits[point:]}"
        return f"{sign}0.{'0' * -point}{digits}"
    mantissa = digits[0] + (f".{digits[1:]}" if len(digits) > 1 else "")
    return f"{sign}{mantissa}e{point - 1:+03d}"


class _SourcePrinter(StrPrinter):
    """Prints sympy expressions and conditions in the file syntax.

    Exact numbers that are finite decimals print as decimals (3/10 as ``0.3``, which
    reads back as exactly 3/10), other rationals as fractions (``1/3``).
    """

    def _print_Float(self, expr: sympy.Float) -> str:
        if expr._prec <= 53 and math.isfinite(float(expr)):
            return repr(float(expr))     # shortest text that reads back exactly
        return super()._print_Float(expr)

    def _print_Rational(self, expr: sympy.Rational) -> str:
        return _decimal_text(expr) or super()._print_Rational(expr)

    def _print_Integer(self, expr: sympy.Integer) -> str:
        text = super()._print_Integer(expr)
        if len(text.lstrip("-")) > 16 and text.endswith("000"):   # 10**20 as 1e+20
            short = _decimal_text(expr)
            if short is not None and len(short) < len(text):
                return short
        return text

    def _print_Mul(self, expr: sympy.Mul) -> str:
        # Read back, "2*(y + 4)*z" is (2*(y + 4))*z and sympy distributes 2*(y + 4):
        # keep the coefficient apart as 2*((y + 4)*z) (or -((y + 4)*z)).
        coeff, rest = expr.as_coeff_Mul()
        if (coeff != 1 and isinstance(rest, sympy.Mul)
                and any(isinstance(factor, sympy.Add) for factor in rest.args)):
            inner = super()._print_Mul(rest)
            return f"-({inner})" if coeff == -1 else f"{self._print(coeff)}*({inner})"
        if coeff.is_Rational and not coeff.is_Integer:
            # a decimal coefficient as 0.3*x, not sympy's 3*x/10
            decimal = _decimal_text(abs(coeff))
            if decimal is not None:
                sign = "-" if coeff.is_negative else ""
                inner = self.parenthesize(rest, precedence(expr), strict=True)
                if inner.startswith("1/"):
                    return f"{sign}{decimal}{inner[1:]}"
                return f"{sign}{decimal}*{inner}"
        return super()._print_Mul(expr)

    def _print_Pow(self, expr: sympy.Pow, rational: bool = False) -> str:
        e = expr.exp
        if e.is_Rational and not e.is_Integer and e.is_positive and e != sympy.S.Half:
            decimal = _decimal_text(e)
            if decimal is not None:   # x**2.5, not x**(5/2)
                return f"{self.parenthesize(expr.base, precedence(expr))}**{decimal}"
        return super()._print_Pow(expr, rational)

    def _print_Exp1(self, expr) -> str:
        return "exp(1)"

    def _print_Abs(self, expr: sympy.Abs) -> str:
        return f"abs({self._print(expr.args[0])})"

    def _print_Min(self, expr: sympy.Min) -> str:
        return f"min({self.stringify(expr.args, ', ')})"

    def _print_Max(self, expr: sympy.Max) -> str:
        return f"max({self.stringify(expr.args, ', ')})"

    def _print_Piecewise(self, expr: sympy.Piecewise) -> str:
        *pieces, (last, default) = expr.args
        if default is not sympy.true:
            return super()._print_Piecewise(expr)
        out = self._print(last)
        for value, condition in reversed(pieces):
            out = f"where({self._print(condition)}, {self._print(value)}, {out})"
        return out

    def _print_Heaviside(self, expr) -> str:
        a = self._print(expr.args[0])
        middle = self._print(expr.args[1]) if len(expr.args) > 1 else "1/2"
        return f"where({a} > 0, 1, where({a} < 0, 0, {middle}))"

    def _print_Relational(self, expr) -> str:
        lhs, rhs = self._print(expr.lhs), self._print(expr.rhs)
        if expr.rel_op == "==":
            return f"({lhs} <= {rhs} and {lhs} >= {rhs})"
        if expr.rel_op == "!=":
            return f"({lhs} < {rhs} or {lhs} > {rhs})"
        return f"{lhs} {expr.rel_op} {rhs}"

    def _operand(self, expr: sympy.Basic) -> str:
        text = self._print(expr)
        return f"({text})" if isinstance(expr, (sympy.And, sympy.Or)) else text

    def _print_And(self, expr: sympy.And) -> str:
        return " and ".join(self._operand(a) for a in expr.args)

    def _print_Or(self, expr: sympy.Or) -> str:
        return " or ".join(self._operand(a) for a in expr.args)

    def _print_ITE(self, expr) -> str:
        # sympy folds where(...) inside a condition of where(...) into ITE(c, a, b)
        c, a, b = (self._print(arg) for arg in expr.args)
        return f"(({c}) and ({a}) or not ({c}) and ({b}))"

    def _print_Not(self, expr: sympy.Not) -> str:
        return f"not ({self._print(expr.args[0])})"

    def _print_BooleanTrue(self, expr) -> str:
        return "True"

    def _print_BooleanFalse(self, expr) -> str:
        return "False"


def to_source(expr: sympy.Basic | bool | int | float) -> str:
    """Print an expression or condition back in the file syntax.

    For every expression the parser produces, ``parse_expression(to_source(e), names)``
    equals ``e`` (likewise for conditions).  sympy objects outside the grammar that
    sympy may produce (``Eq``, ``Ne``, ``ITE``, ``Heaviside``) are printed as equivalent
    expressions of the grammar (reading those back gives an equal value, not always
    the same sympy tree); anything else falls back to sympy's own spelling.

    Parameters
    ----------
    expr : sympy.Basic, bool, int or float

    Returns
    -------
    str
    """
    if isinstance(expr, bool):
        return "True" if expr else "False"
    if _is_number(expr):
        expr = _number(expr)
    if not isinstance(expr, sympy.Basic):
        raise TypeError(f"to_source expects a sympy expression, got {type(expr).__name__}")
    return _SourcePrinter().doprint(expr)
