"""The grammar's tables: which nodes and operators are allowed, and the error messages
for those that are not.
"""
from __future__ import annotations

__all__ = []

import ast
from types import MappingProxyType
from typing import Callable, Mapping

import sympy

from .functions import FUNCTIONS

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
