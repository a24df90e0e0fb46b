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

The package has one module per part: :mod:`.limits` (text length, nesting, powers),
:mod:`.functions` (the whitelist; ``wrap``, ``sinc`` and their numpy versions),
:mod:`.grammar` (node and operator tables, their messages), :mod:`.literals` (numbers
as exact rationals), :mod:`.parser` (the tree walk) and :mod:`.printing`
(:func:`to_source`); the public parsers are here.
"""
from __future__ import annotations

__all__ = [
    "parse_expression", "parse_condition", "parse_guard", "parse_distribution",
    "to_source", "NUMPY_FUNCTIONS", "wrap", "sinc",
]

import ast
from typing import Mapping

import sympy

from ..model import Distribution, Guard
from .functions import _DISTRIBUTIONS, NUMPY_FUNCTIONS, sinc, wrap
from .grammar import _GUARD_RULE
from .literals import _is_number, _number
from .parser import _guarded, _not_a_value, _parser
from .printing import to_source

# Importable from here as before the split: the loader, tests and docs name them
# hybrid.expr.FUNCTIONS, hybrid.expr.MAX_EXPONENT, hybrid.expr._wrap_numpy, ...
from .functions import FUNCTIONS, _sinc_numpy, _wrap_numpy  # noqa: F401
from .limits import (MAX_DEPTH, MAX_EXPONENT, MAX_LENGTH,  # noqa: F401
                     MAX_POWER_BITS, MAX_SYMBOLIC_EXPONENT)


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
