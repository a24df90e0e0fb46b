"""The parser: :class:`_Parser` walks one text's syntax tree against the grammar and
builds the sympy value node by node; the checks before parsing and its helpers.
"""
from __future__ import annotations

__all__ = []

import ast
import difflib
import math
import re
import unicodedata
import warnings
from typing import Callable, Mapping, NoReturn

import mpmath
import sympy

from ..errors import ExpressionError
from .functions import _DISTRIBUTIONS, _FUNCTIONS, FUNCTIONS, _Function
from .grammar import (_ALLOWED, _ALLOWED_NODES, _BINARY_SYMBOLS, _CHAIN_OPS,
                      _COMPARE_SYMBOLS, _CONDITIONS, _NODE_ERRORS, _OPERATOR_ERRORS,
                      _OPERATOR_NODES, _RELATIONS)
from .limits import (MAX_DEPTH, MAX_EXPONENT, MAX_LENGTH, MAX_POWER_BITS,
                     MAX_SYMBOLIC_EXPONENT)
from .literals import _number, _underflows
from .printing import to_source


# --------------------------------------------------------------------------- helpers
def _suggest(word: str, candidates) -> str:
    """`` did you mean 'x'?`` for the closest candidate, or ``""``."""
    close = difflib.get_close_matches(word, sorted(set(candidates)), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _listing(words, limit: int = 20) -> str:
    words = sorted(set(words))
    shown = ", ".join(words[:limit])
    return shown + (", ..." if len(words) > limit else "") if words else "(none)"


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
