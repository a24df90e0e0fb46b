"""Tests of the safe expression language (hybrid/expr/)."""
from __future__ import annotations

import ast
import builtins
import math
import os
import subprocess
from contextlib import ExitStack
from unittest import mock

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from hybrid.errors import ExpressionError
from hybrid.expr import (NUMPY_FUNCTIONS, parse_condition, parse_distribution,
                         parse_expression, parse_guard, sinc, to_source, wrap)
from hybrid.model import Distribution, Guard, symbol

NAMES = {n: symbol(n) for n in ("x", "y", "z", "h", "v", "g", "e", "t", "theta", "omega")}
x, y, z, h, v, g, theta = (NAMES[n] for n in ("x", "y", "z", "h", "v", "g", "theta"))
pi = sympy.pi


def numeric(expr, **point) -> float:
    return float(expr.subs({NAMES[k]: val for k, val in point.items()}).evalf())


def lambdify(expr, *args):
    return sympy.lambdify(args, expr, modules=[NUMPY_FUNCTIONS, "numpy"])


# --------------------------------------------------------------------- good expressions
GOOD = [
    ("2*x + y**2", 2 * x + y**2),
    ("-x", -x),
    ("+x", x),
    ("--x", x),
    ("x - y", x - y),
    ("x / y", x / y),
    ("x ** 2 ** 3", x**8),
    ("-x**2", -(x**2)),
    ("(x + 1) * (y - 2)", (x + 1) * (y - 2)),
    ("2.5 * v", sympy.Rational(5, 2) * v),
    ("1e-3", sympy.Rational(1, 1000)),
    ("7", sympy.Integer(7)),
    ("1/3", sympy.Rational(1, 3)),
    ("pi / 2", pi / 2),
    ("atan2(y, x)", sympy.atan2(y, x)),
    ("hypot(3, 4)", sympy.Integer(5)),
    ("hypot(x, y)", sympy.sqrt(x**2 + y**2)),
    ("sin(x) + cos(y) + tan(z)", sympy.sin(x) + sympy.cos(y) + sympy.tan(z)),
    ("asin(x) * acos(y) * atan(z)", sympy.asin(x) * sympy.acos(y) * sympy.atan(z)),
    ("sinh(x) - cosh(x) + tanh(x)", sympy.sinh(x) - sympy.cosh(x) + sympy.tanh(x)),
    ("exp(-x) * log(y)", sympy.exp(-x) * sympy.log(y)),
    ("sqrt(x)", sympy.sqrt(x)),
    ("abs(x)", sympy.Abs(x)),
    ("sign(v)", sympy.sign(v)),
    ("min(x, y)", sympy.Min(x, y)),
    ("max(x, y, 0)", sympy.Max(x, y, 0)),
    ("wrap(theta)", wrap(theta)),
    ("wrap(wrap(theta))", wrap(theta)),
    ("wrap(4)", 4 - 2 * pi),
    ("wrap(3*pi/2)", -pi / 2),
    ("wrap(-pi)", pi),
    ("sinc(x)", sinc(x)),
    ("sinc(0)", sympy.Integer(1)),
    ("sinc(pi)", sympy.Integer(0)),
    ("where(x > 0, x, -x)", sympy.Piecewise((x, x > 0), (-x, True))),
    ("where(x > 0 and y <= 1, 1, 2)",
     sympy.Piecewise((1, sympy.And(x > 0, y <= 1)), (2, True))),
    ("  x + 1", x + 1),
    ("(x +\n 1)", x + 1),
    ("exp(1)", sympy.E),
    ("0x10", sympy.Integer(16)),
    ("x" + "+x" * 999, 1000 * x),
]


def _short(value):
    """Readable test ids for long texts."""
    if isinstance(value, str) and len(value) > 30:
        return f"{value[:12]}...{len(value)}chars"
    return None


@pytest.mark.parametrize("text, expected", GOOD, ids=_short)
def test_good_expressions(text, expected):
    result = parse_expression(text, NAMES)
    assert isinstance(result, sympy.Basic)
    assert result == expected


@pytest.mark.parametrize("text, point, value", [
    ("wrap(3*pi/2)", {}, -math.pi / 2),
    ("wrap(4.0)", {}, 4.0 - 2 * math.pi),
    ("wrap(theta)", {"theta": 7.0}, 7.0 - 2 * math.pi),
    ("where(x > 0, x, -x)", {"x": 2.0}, 2.0),
    ("where(x > 0, x, -x)", {"x": -3.0}, 3.0),
    ("where(x > 0, x, -x)", {"x": 0.0}, 0.0),
    ("sinc(x)", {"x": 1.0}, math.sin(1.0)),
    ("hypot(x, y)", {"x": 3.0, "y": 4.0}, 5.0),
    ("min(x, y) + max(x, y)", {"x": 1.0, "y": 5.0}, 6.0),
    ("atan2(y, x)", {"x": -1.0, "y": 0.0}, math.pi),
    ("2**-1", {}, 0.5),
])
def test_values_at_points(text, point, value):
    assert numeric(parse_expression(text, NAMES), **point) == pytest.approx(value)


@pytest.mark.parametrize("value, expected", [
    (3, sympy.Integer(3)), (2.5, sympy.Rational(5, 2)),
    (-1e-9, sympy.Rational(-1, 10**9)), (0.1, sympy.Rational(1, 10)),
])
def test_numbers_as_python_values(value, expected):
    assert parse_expression(value, NAMES) == expected


def test_float_literal_is_the_exact_decimal():
    # A decimal literal is the exact rational of the decimal as written: sympy never
    # rounds while combining terms, and the nearest double is the literal's double.
    assert parse_expression("0.1", NAMES) == sympy.Rational(1, 10)
    assert float(parse_expression("0.1", NAMES)) == 0.1
    assert parse_expression("0.1 + 0.2", NAMES) == sympy.Rational(3, 10)
    assert parse_expression("0.1 + 0.2", NAMES) == parse_expression("0.3", NAMES)
    assert float(parse_expression("0.1 + 0.2", NAMES)) == 0.3


@pytest.mark.parametrize("text", ["-0.3*x + 0.1*x + 0.2*x",
                                  "-0.3*(x+1) + 0.1*(x+1) + 0.2*(x+1)",
                                  "0.1*x + 0.2*x - 0.3*x", "x*(0.1 + 0.2 - 0.3)"])
def test_decimal_like_terms_cancel_exactly(text):
    result = parse_expression(text, NAMES)
    assert result is sympy.S.Zero
    assert not result.atoms(sympy.Float)


@pytest.mark.parametrize("text, expected", [
    ("1e-300", sympy.Rational(1, 10**300)),
    ("5e-324", sympy.Rational(5, 10**324)),          # a subnormal double
    ("1_000.5", sympy.Rational(2001, 2)),
    (".5", sympy.Rational(1, 2)), ("5.", sympy.Integer(5)), ("1E5", sympy.Integer(10**5)),
    ("0.30000000000000004", sympy.Rational(30000000000000004, 10**17)),
    ("0.1234567890123456789", sympy.Rational(1234567890123456789, 10**19)),  # > a double
    ("0e999999999", sympy.Integer(0)),
    ("x**2.5", x ** sympy.Rational(5, 2)),
])
def test_decimal_literals_exactly(text, expected):
    assert parse_expression(text, NAMES) == expected


@pytest.mark.parametrize("text", ["1e400", "1e-400", "-2.5e-999", "1e200*1e200*1e-400"])
def test_decimal_literals_outside_the_float_range_are_refused(text):
    with pytest.raises(ExpressionError, match="range of floating point"):
        parse_expression(text, NAMES)


def test_yaml_numbers_are_exact_decimals():
    assert parse_expression(0.1, NAMES) == sympy.Rational(1, 10)
    assert parse_distribution(0.3, NAMES).args == (sympy.Rational(3, 10),)
    assert parse_expression(1e-300, NAMES) == sympy.Rational(1, 10**300)


DECIMALS = st.builds(
    lambda sign, digits, point, exponent: (
        f"{sign}{digits[:point]}.{digits[point:]}e{exponent}" if point is not None
        else f"{sign}{digits}e{exponent}"),
    st.sampled_from(["", "-"]),
    st.integers(1, 999_999).map(str),
    st.one_of(st.none(), st.integers(0, 6)),
    st.integers(-10, 10))


@settings(max_examples=200, deadline=None)
@given(DECIMALS)
def test_decimal_strings_parse_to_their_exact_rational(text):
    parsed = parse_expression(text, NAMES)
    assert parsed == sympy.Rational(text)
    assert float(parsed) == float(text)
    assert parse_expression(to_source(parsed), NAMES) == parsed
    f = lambdify(parsed * x, x)
    assert f(np.array([1.0]))[0] == float(text)


@pytest.mark.parametrize("text", ["0.1", "0.3", "1e-300", "0.30000000000000004",
                                  "2.5e-7", "123456.789", "1/3", "0.1 + 0.2"])
def test_compiled_decimals_are_the_nearest_doubles(text):
    from hybrid.compile import _Layout, _compile
    exact = parse_expression(text, NAMES)
    double = float(exact)
    assert double == float(sympy.Rational(exact))
    layout = _Layout(("x",), (), ())
    values = np.array([1.0, -2.0, 0.5])
    fn = _compile("f", [exact * x, exact + x], layout, "rows")
    out = fn(np.zeros(3), values.reshape(1, -1), np.zeros((0, 3)), np.zeros((0, 3)))
    np.testing.assert_array_equal(out[0], double * values)
    np.testing.assert_array_equal(out[1], double + values)
    assert f"{double!r}" in fn.source or double == 0


def test_pi_is_builtin_unless_shadowed():
    assert parse_expression("pi", {}) == sympy.pi
    assert parse_expression("pi", {"pi": symbol("pi")}) == symbol("pi")


def test_non_ascii_names_are_refused_with_their_column():
    # Python NFKC-folds identifiers (ſin -> sin), so expressions are ASCII only.
    names = {"θ": symbol("θ"), "x": symbol("x")}
    with pytest.raises(ExpressionError) as info:
        parse_expression("2*θ", names)
    assert info.value.column == 2 and info.value.token == "θ"
    assert "U+03B8" in str(info.value) and "column 3" in str(info.value)
    with pytest.raises(ExpressionError) as info:
        parse_expression("x + ω", names)
    assert info.value.column == 4 and info.value.token == "ω"


# --------------------------------------------------------------------- bad expressions
BAD = [
    # (text, message fragment, column, token)
    ("sn(x)", "did you mean 'sin'?", 0, "sn"),
    ("sin(xx)", "did you mean 'x'?", 4, "xx"),
    ("2*omgea", "did you mean 'omega'?", 2, "omgea"),
    ("x.__class__", "attribute", 1, ".__class__"),
    ("x[0]", "indexing", 1, "[0]"),
    ("lambda: 1", "lambda", 0, "lambda: 1"),
    ("[i for i in x]", "comprehension", 0, "[i for i in x]"),
    ("__import__('os').system('ls')", "'__'", 0, "__import__"),
    ("'abc'", "strings are not allowed", 0, "'abc'"),
    ("f'{x}'", "f-strings", 0, "f'{x}'"),
    ("x == 1", "use <= or >=", 2, "=="),
    ("x != 1", "`!=`", 2, "!="),
    ("x ^ 2", "use **", 2, "^"),
    ("a if b else c", "use where(c, a, b)", 0, "a if b else c"),
    ("f(x=1)", "keyword arguments", 2, "x=1"),
    ("sin(*x)", "starred", 4, "*x"),
    ("(y := 1)", ":=", 1, "y := 1"),
    ("min(x)", "at least 2 arguments", 0, "min(x)"),
    ("atan2(x)", "2 arguments", 0, "atan2(x)"),
    ("where(x > 0, 1)", "3 arguments", 0, "where(x > 0, 1)"),
    ("sin(x, y)", "1 argument", 0, "sin(x, y)"),
    ("eval(x)", "unknown function 'eval'", 0, "eval"),
    ("eval('1')", "strings are not allowed", 5, "'1'"),
    ("open(x)", "unknown function 'open'", 0, "open"),
    ("x // 2", "`//`", 2, "//"),
    ("x % 2", "`%`", 2, "%"),
    ("x @ y", "`@`", 2, "@"),
    ("x | y", "`|`", 2, "|"),
    ("x & y", "`&`", 2, "&"),
    ("x << 1", "`<<`", 2, "<<"),
    ("~x", "`~`", 0, "~x"),
    ("x > 0", "condition cannot be used as a number", 0, "x > 0"),
    ("not x", "cannot be used as a number", 0, "not x"),
    ("True", "condition, not a number", 0, "True"),
    ("None", "None", 0, "None"),
    ("1j", "complex", 0, "1j"),
    ("...", "not allowed", 0, "..."),
    ("(1, 2)", "tuple", 0, "(1, 2)"),
    ("(x > 0) + 1", "cannot be used as a number", 1, "x > 0"),
    ("x(2)", "not a function", 0, "x"),
    ("sin", "is a function", 0, "sin"),
    ("uniform(1, 2)", "distribution", 0, "uniform"),
    ("sin(x)(y)", "only the functions", 0, "sin(x)"),
    ("1/0", "division by zero", 1, "/"),
    ("x + log(0)", "undefined", 4, "log(0)"),
    ("sqrt(-1)", "not a real number", 0, "sqrt(-1)"),
    ("1e400", "range", 0, "1e400"),
    ("9**9**9", "too large", 1, "**"),
    ("x +", "syntax error", 3, ""),
    ("(x", "syntax error", 0, "("),
    ("", "empty", 0, ""),
    ("   ", "empty", 0, ""),
    ("  y ^ 2", "use **", 4, "^"),
    ("(x\n + 1) ^ 2", "use **", 9, "^"),
]


@pytest.mark.parametrize("text, fragment, column, token", BAD)
def test_bad_expressions(text, fragment, column, token):
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, NAMES)
    err = info.value
    assert fragment in err.message
    assert err.column == column
    assert err.token == token
    assert err.text == text


def test_error_messages_say_what_is_allowed():
    with pytest.raises(ExpressionError, match="functions sin cos"):
        parse_expression("x.real", NAMES)
    with pytest.raises(ExpressionError, match=r"names: .*x"):
        parse_expression("q", NAMES)


@pytest.mark.parametrize("value", [None, [1, 2], {"a": 1}, True, math.nan, math.inf])
def test_non_text_values(value):
    with pytest.raises(ExpressionError):
        parse_expression(value, NAMES)


def test_yaml_booleans_get_a_hint():
    with pytest.raises(ExpressionError, match="YAML"):
        parse_expression(True, NAMES)


@pytest.mark.parametrize("text", [
    "(" * 5000 + "x" + ")" * 5000,
    "(" * 4000 + "x" + ")" * 4000,
    "-" * 9999 + "x",
    "not " * 2000 + "x > 0",
    "x**" * 3000 + "x",
    "x+" * 4999 + "x",
    "sin(" * 2000 + "x" + ")" * 2000,
    "x" * 10_001,
    "[" * 5000,
], ids=_short)
def test_huge_and_deep_input_is_an_expression_error(text):
    for parse in (parse_expression, parse_condition, parse_guard, parse_distribution):
        with pytest.raises(ExpressionError):
            parse(text, NAMES)


def test_depth_limit_is_about_100():
    assert parse_expression("(" * 90 + "x" + ")" * 90, NAMES) == x
    assert parse_expression("sin(" * 50 + "x" + ")" * 50, NAMES) is not None
    with pytest.raises(ExpressionError, match="nested too deeply"):
        parse_expression("sin(" * 150 + "x" + ")" * 150, NAMES)


def test_attack_does_not_run(tmp_path):
    target = tmp_path / "pwned_xyz"
    attacks = [
        f"__import__('os').system('touch {target}')",
        f"eval(\"__import__('os').system('touch {target}')\")",
        f"open('{target}', 'w')",
        "(lambda: __import__('os'))()",
        "().__class__.__bases__[0].__subclasses__()",
        "[c for c in ().__class__.__base__.__subclasses__()]",
        "getattr(x, '__class__')",
        "x.__globals__['__builtins__']['exec']('1')",
    ]
    for text in attacks:
        for parse in (parse_expression, parse_condition, parse_guard, parse_distribution):
            with _no_code_execution(), pytest.raises(ExpressionError):
                parse(text, NAMES)
    assert not target.exists()


# --------------------------------------------------------- hypothesis: hostile text
FRAGMENTS = [
    "__import__", "os", "system", ".", "(", ")", "lambda", ":", "[", "]", "{", "}",
    "x", "y", "h", "'", '"', "'ls'", "eval", "exec", "open", "getattr", "globals",
    "__builtins__", "__class__", "__subclasses__", ",", "1", "2.5", "0", "1e400", "1j",
    "+", "-", "*", "**", "/", "//", "%", "^", "~", "@", "=", ":=", "==", "<", ">=",
    " ", "\n", "\t", "#", "\\", "if", "else", "for", "in", "not", "and", "or", "is",
    "True", "None", "...", "sin", "where", "min", "uniform", "wrap", "sinc", "pi",
    "f'", "{x}", "yield", "await", "import", "*x", "**x", "x=1", "(((", ")))", "θ",
    "\x00",
]
HOSTILE = st.lists(st.sampled_from(FRAGMENTS), max_size=25).map("".join)


_COMPILE = builtins.compile


def _forbidden(*args, **kwargs):
    raise AssertionError("the parser tried to execute code")


def _compile_to_ast_only(source, filename, mode, flags=0, *args, **kwargs):
    """compile() as ast.parse uses it (to a tree) is fine; to code it is not."""
    if not flags & ast.PyCF_ONLY_AST:
        raise AssertionError("the parser tried to compile code")
    return _COMPILE(source, filename, mode, flags, *args, **kwargs)


def _no_code_execution() -> ExitStack:
    """Within: eval, exec, compile-to-code, os.system, os.popen, Popen all fail."""
    stack = ExitStack()
    for owner, name in [(builtins, "eval"), (builtins, "exec"), (os, "system"),
                        (os, "popen"), (subprocess, "Popen")]:
        stack.enter_context(mock.patch.object(owner, name, _forbidden))
    stack.enter_context(mock.patch.object(builtins, "compile", _compile_to_ast_only))
    return stack


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(HOSTILE)
def test_hostile_text_never_executes(text):
    for parse in (parse_expression, parse_condition, parse_guard, parse_distribution):
        try:
            with _no_code_execution():
                result = parse(text, NAMES)
        except ExpressionError as err:
            assert isinstance(err.column, int) and 0 <= err.column <= len(text)
            assert isinstance(str(err), str)
        else:
            assert isinstance(result, (sympy.Basic, Guard, Distribution))


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=40))
def test_arbitrary_text_gives_a_value_or_an_expression_error(text):
    for parse in (parse_expression, parse_condition):
        try:
            with _no_code_execution():
                result = parse(text, NAMES)
        except ExpressionError:
            pass
        else:
            assert isinstance(result, sympy.Basic)


# --------------------------------------------------------- hypothesis: round trip
LEAVES = st.one_of(
    st.sampled_from(["x", "y", "pi"]),
    st.integers(0, 5).map(str),
    st.sampled_from([0.5, 2.5, 0.1, 1e-3, 3.75, 1e20]).map(repr),
)
COMPARISONS = st.sampled_from(["<", "<=", ">", ">="])


def _extend(children):
    unary = st.tuples(st.sampled_from(["sin", "cos", "exp", "sqrt", "abs", "wrap", "sinc"]),
                      children).map(lambda t: f"{t[0]}({t[1]})")
    negation = children.map(lambda c: f"-({c})")
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "**"]),
                       children).map(lambda t: f"({t[0]}) {t[1]} ({t[2]})")
    binary_call = st.tuples(st.sampled_from(["min", "max", "atan2"]), children,
                            children).map(lambda t: f"{t[0]}({t[1]}, {t[2]})")
    where = st.tuples(children, COMPARISONS, children, children, children).map(
        lambda t: f"where({t[0]} {t[1]} {t[2]}, {t[3]}, {t[4]})")
    return st.one_of(unary, negation, binary, binary_call, where)


EXPRESSIONS = st.recursive(LEAVES, _extend, max_leaves=10)


def _parse_or_reject(parse, text):
    try:
        return parse(text, NAMES)
    except ExpressionError:
        assume(False)   # 1/0, sqrt(-1), huge powers: not round-trip material


SAMPLE_X = np.array([-1.3, 0.4, 2.2, 0.0])
SAMPLE_Y = np.array([0.7, 2.1, -0.6, 0.0])


def _same_values(a, b) -> bool:
    with np.errstate(all="ignore"):
        va, vb = (np.broadcast_to(lambdify(e, x, y)(SAMPLE_X, SAMPLE_Y), SAMPLE_X.shape)
                  for e in (a, b))
    return bool(np.allclose(va, vb, rtol=1e-9, equal_nan=True))


def _assert_round_trip(parse, first, text):
    source = to_source(first)
    again = parse(source, NAMES)
    if again != first:
        # sympy's automatic evaluation is not always idempotent (abs(-abs(x)) gives
        # Abs(Abs(x)), which evaluates to Abs(x) when built again) and it folds a
        # `where` inside a condition of a `where` into ITE(...), outside the grammar.
        # Then the text must mean the same, and reading it back is stable from then on.
        assert parse(to_source(again), NAMES) == again, (text, source)
        if parse is parse_expression:
            assert _same_values(first, again), (text, source)


@settings(max_examples=100, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(EXPRESSIONS)
def test_round_trip_expressions(text):
    _assert_round_trip(parse_expression, _parse_or_reject(parse_expression, text), text)


CONDITIONS = st.recursive(
    st.tuples(EXPRESSIONS, COMPARISONS, EXPRESSIONS).map(lambda t: f"{t[0]} {t[1]} {t[2]}"),
    lambda c: st.one_of(
        st.tuples(c, st.sampled_from(["and", "or"]), c).map(
            lambda t: f"({t[0]}) {t[1]} ({t[2]})"),
        c.map(lambda s: f"not ({s})")),
    max_leaves=4)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(CONDITIONS)
def test_round_trip_conditions(text):
    _assert_round_trip(parse_condition, _parse_or_reject(parse_condition, text), text)


@settings(max_examples=100, deadline=None)
@given(st.floats(min_value=0, allow_nan=False, allow_infinity=False))
def test_round_trip_floats_exactly(value):
    parsed = parse_expression(repr(value), NAMES)
    again = parse_expression(to_source(parsed), NAMES)
    assert again == parsed
    assert float(again) == value


@pytest.mark.parametrize("expr, text", [
    (sympy.Float(0.1) * x, "0.1*x"),
    (sympy.Rational(1, 10) * x, "0.1*x"),
    (sympy.Rational(-3, 10) * x * y, "-0.3*x*y"),
    (sympy.Rational(3, 10) * x / y, "0.3*x/y"),
    (sympy.Rational(3, 10) / x, "0.3/x"),
    (x - sympy.Rational(3, 10), "x - 0.3"),
    (x ** sympy.Rational(5, 2), "x**2.5"),
    (sympy.Rational(1, 10**300), "1e-300"),
    (sympy.Rational(15, 10**6), "1.5e-05"),
    (sympy.Integer(10**20), "1e+20"),
    (sympy.Integer(1000), "1000"),
    (sympy.Rational(1, 3), "1/3"),
    (x / 3, "x/3"),
    (x**sympy.Rational(1, 3), "x**(1/3)"),
    (sympy.sqrt(x), "sqrt(x)"),
    (1 / sympy.sqrt(x), "1/sqrt(x)"),
    (sympy.E, "exp(1)"),
    (sympy.Abs(x), "abs(x)"),
    (sympy.Min(x, y), "min(x, y)"),
    (sympy.Max(x, 1), "max(1, x)"),
    (wrap(x) + sinc(y), "sinc(y) + wrap(x)"),
    (sympy.Piecewise((x, x > 0), (-x, True)), "where(x > 0, x, -x)"),
    (sympy.Piecewise((1, x > 0), (2, y > 0), (3, True)),
     "where(x > 0, 1, where(y > 0, 2, 3))"),
    (sympy.And(x > 0, sympy.Or(y < 1, y > 2)), "x > 0 and (y > 2 or y < 1)"),
    (sympy.Not(sympy.And(x > 0, y > 0)), "not (x > 0 and y > 0)"),
    (sympy.true, "True"),
    (True, "True"),
    (2.5, "2.5"),
])
def test_to_source(expr, text):
    assert to_source(expr) == text


@pytest.mark.parametrize("text", [
    "-(y + 4)*where(y <= pi, 3.75, 1)",
    "2*(x + 1)*y",
    "-(x + 1)/y",
    "2/3*(x + 1)*(y - 1)",
    "-2.5*(x - 1)*sin(y)",
    "x - 2*(y + 1)*x",
    "(x + 1)**-2",
    "(-2)**x",
    "-2**x",
    "x**-0.5",
    "x**y**2",
    "(x**y)**2.5",
    "1/(2*x)",
    "sqrt(x + 1)/3",
    "exp(-x/2)*wrap(3*y)",
    "where(x < 1, where(y > 0, 1, 2), 3)",
    "0.30000000000000004 + 1e-300*x",
    "min(x, y, 2) - max(abs(x), sign(y))",
])
def test_round_trip_cases(text):
    first = parse_expression(text, NAMES)
    assert parse_expression(to_source(first), NAMES) == first, to_source(first)


@pytest.mark.parametrize("expr", [
    sympy.Eq(x, 1), sympy.Ne(x, 1), sympy.Heaviside(x - y),
    sympy.diff(sinc(x), x), sympy.diff(sympy.Max(x, y), x),
])
def test_to_source_of_sympy_only_objects_is_in_the_grammar(expr):
    text = to_source(expr)
    boolean = isinstance(expr, sympy.logic.boolalg.Boolean)
    parse = parse_condition if boolean else parse_expression
    again = parse(text, NAMES)
    for point in [(0.5, 0.25), (1.0, 1.0), (0.0, 0.0), (-2.0, 3.0)]:
        values = {x: point[0], y: point[1]}
        assert bool(sympy.simplify(expr.subs(values)) == sympy.simplify(again.subs(values)))


def test_to_source_rejects_non_sympy():
    with pytest.raises(TypeError):
        to_source("x + 1")


# --------------------------------------------------------------------- wrap, sinc
def test_wrap_derivative_is_one():
    assert sympy.diff(wrap(x), x) == 1
    assert sympy.diff(wrap(x**2), x) == 2 * x


def test_sinc_derivative():
    d = sympy.diff(sinc(x), x)
    assert d.subs(x, 0) == 0
    assert d.subs(x, 1) == sympy.cos(1) - sympy.sin(1)
    assert sympy.diff(sinc(x), x) == sympy.Piecewise(
        ((x * sympy.cos(x) - sympy.sin(x)) / x**2, sympy.Ne(x, 0)), (0, True))


def test_sinc_evaluates_at_numbers():
    assert sinc(0) == 1
    assert float(sinc(1).evalf()) == pytest.approx(math.sin(1))
    assert float(sinc(sympy.Float(0.5))) == pytest.approx(math.sin(0.5) / 0.5)
    assert sinc(x).rewrite(sympy.sin) == sympy.Piecewise(
        (sympy.sin(x) / x, sympy.Ne(x, 0)), (1, True))


def test_wrap_evaluates_into_the_half_open_interval():
    for value in [4, -4, 100, sympy.Rational(7, 2), 3 * pi, -pi, pi, 2 * pi]:
        w = wrap(value)
        assert w.is_number and -pi < w <= pi
    assert wrap(sympy.Float(4.0)) == pytest.approx(4.0 - 2 * math.pi)
    assert float(wrap(sympy.Float(-1e-17))) == -1e-17
    huge = wrap(sympy.Integer(10)**300)      # left unevaluated; evalf works
    assert -math.pi < float(huge.evalf()) <= math.pi
    assert float(wrap(x).subs(x, 7).evalf()) == pytest.approx(7 - 2 * math.pi)


def test_lambdify_sinc():
    f = lambdify(sinc(x), x)
    np.testing.assert_allclose(f(np.array([0.0, 1e-300, 1.0, np.pi])),
                               [1.0, 1.0, math.sin(1.0), 0.0], atol=1e-15)


def test_lambdify_wrap():
    f = lambdify(wrap(x), x)
    np.testing.assert_allclose(f(np.array([np.pi, -np.pi, 3 * np.pi, 0.5])),
                               [np.pi, np.pi, np.pi, 0.5], rtol=1e-15)
    values = f(np.array([-1e-17 - np.pi, 1e6, -1e6, 7.0]))
    assert np.all(values > -np.pi) and np.all(values <= np.pi)


def test_lambdify_derivatives():
    f = lambdify(sympy.diff(sinc(x), x), x)
    with np.errstate(invalid="ignore", divide="ignore"):
        np.testing.assert_allclose(f(np.array([0.0, 1.0])),
                                   [0.0, math.cos(1) - math.sin(1)], atol=1e-15)
    expr = wrap(x**2) * sinc(x) + sympy.Max(x, y)
    grad = lambdify(sympy.diff(expr, x), x, y)
    value = lambdify(expr, x, y)
    at, step = np.array([0.5, 1.3, 2.0]), 1e-6
    numeric_grad = (value(at + step, 0.0) - value(at - step, 0.0)) / (2 * step)
    np.testing.assert_allclose(grad(at, 0.0), numeric_grad, rtol=1e-6)


def test_lambdify_parsed_expression():
    expr = parse_expression("where(x > 0, sinc(x), wrap(x)) + hypot(x, 1)", NAMES)
    f = lambdify(expr, x)
    at = np.array([-4.0, 0.0, 2.0])
    expected = [2 * math.pi - 4.0 + math.hypot(4, 1), 1.0,
                math.sin(2) / 2 + math.hypot(2, 1)]
    np.testing.assert_allclose(f(at), expected)


# --------------------------------------------------------------------- conditions
CONDITIONS_TABLE = [
    ("x > 0", sympy.Gt(x, 0)),
    ("x <= y + 1", sympy.Le(x, y + 1)),
    ("x >= 1 and y < 2", sympy.And(x >= 1, y < 2)),
    ("x > 0 or not y > 0", sympy.Or(x > 0, y <= 0)),
    ("not (x > 0 and y > 0)", sympy.Not(sympy.And(x > 0, y > 0))),
    ("0 < x < 1", sympy.And(sympy.Lt(0, x), x < 1)),
    ("0 <= x < y <= 1", sympy.And(sympy.Le(0, x), x < y, y <= 1)),
    ("True", sympy.true),
    ("False", sympy.false),
    ("1 < 2", sympy.true),
]


@pytest.mark.parametrize("text, expected", CONDITIONS_TABLE)
def test_conditions(text, expected):
    assert parse_condition(text, NAMES) == expected


@pytest.mark.parametrize("value, expected", [(True, sympy.true), (False, sympy.false)])
def test_condition_bools(value, expected):
    assert parse_condition(value, NAMES) is expected


@pytest.mark.parametrize("text, fragment, column", [
    ("x", "expected a condition", 0),
    ("x + 1", "expected a condition", 0),
    ("x > 0 and y", "expected a condition", 10),
    ("x == 0", "use <= or >=", 2),
    ("x > 0 and y != 1", "`!=`", 12),
    ("(x > 0) + 1", "expected a condition", 0),
    ("x > 0 if y else x < 0", "where", 0),
    (3, "expected a condition", 0),
])
def test_bad_conditions(text, fragment, column):
    with pytest.raises(ExpressionError) as info:
        parse_condition(text, NAMES)
    assert fragment in info.value.message
    assert info.value.column == column


# --------------------------------------------------------------------- guards
@pytest.mark.parametrize("text, function, strict", [
    ("h <= 0", h, False),
    ("h < 0", h, True),
    ("x > 1", 1 - x, True),
    ("x >= 1", 1 - x, False),
    ("v*t < 2*g", v * NAMES["t"] - 2 * g, True),
    ("0 >= h", h, False),
    ("wrap(theta) > pi/2", pi / 2 - wrap(theta), True),
])
def test_guards(text, function, strict):
    guard = parse_guard(text, NAMES)
    assert guard == Guard(function=function, strict=strict, text=text)


@pytest.mark.parametrize("text, fragment", [
    ("h <= 0 and v < 0", "put other conditions in `provided`"),
    ("h <= 0 or v < 0", "one comparison"),
    ("0 < x < 1", "one comparison"),
    ("not h > 0", "one comparison"),
    ("h", "one comparison"),
    ("True", "one comparison"),
    ("h == 0 == v", "`==` is not allowed here"),
    ("v <= (h == 0)", "`==` is not allowed here"),
    ("h != 0", "use < or >"),
    ("hh <= 0", "did you mean 'h'?"),
    (True, "one comparison"),
])
def test_bad_guards(text, fragment):
    with pytest.raises(ExpressionError) as info:
        parse_guard(text, NAMES)
    assert fragment in info.value.message


@pytest.mark.parametrize("text, function", [
    ("h == 0", "h"), ("v == h", "-h + v"), ("  h*v == 1 ", "h*v - 1")])
def test_an_equality_guard_is_a_surface_crossed_either_way(text, function):
    guard = parse_guard(text, NAMES)
    assert guard.either and not guard.strict
    assert str(guard.function) == function


# --------------------------------------------------------------------- distributions
@pytest.mark.parametrize("text, kind, args", [
    ("uniform(5, 15)", "uniform", (5, 15)),
    ("uniform(-g, g)", "uniform", (-g, g)),
    ("normal(0, 0.1)", "normal", (0, sympy.Rational(1, 10))),
    ("normal(h, g/10)", "normal", (h, g / 10)),
    ("choice(1, 2, 3)", "choice", (1, 2, 3)),
    ("choice(pi)", "choice", (pi,)),
    ("2*g", "fixed", (2 * g,)),
    ("hypot(3, 4)", "fixed", (5,)),
    (3, "fixed", (3,)),
    (0.5, "fixed", (sympy.Rational(1, 2),)),
])
def test_distributions(text, kind, args):
    dist = parse_distribution(text, NAMES)
    assert dist.kind == kind
    assert dist.args == args
    assert dist.text == str(text)


@pytest.mark.parametrize("text, fragment, column", [
    ("uniform(15, 5)", "low < high", 0),
    ("uniform(1, 1)", "low < high", 0),
    ("uniform(pi, 3)", "low < high", 0),
    ("uniform(1)", "2 arguments", 0),
    ("uniform(1, 2, 3)", "2 arguments", 0),
    ("normal(0, -1)", "std > 0", 10),
    ("normal(0, 0)", "std > 0", 10),
    ("normal(0)", "2 arguments", 0),
    ("choice()", "at least 1 argument", 0),
    ("uniform(1, 2) + 1", "whole value", 0),
    ("uniform(1, q)", "unknown name 'q'", 11),
    ("gauss(0, 1)", "unknown function 'gauss'", 0),
    ("uniform(1, 2", "syntax error", 7),
])
def test_bad_distributions(text, fragment, column):
    with pytest.raises(ExpressionError) as info:
        parse_distribution(text, NAMES)
    assert fragment in info.value.message
    assert info.value.column == column


@settings(max_examples=300, deadline=None)
@given(a=st.floats(-1e6, 1e6, allow_nan=False), pad=st.lists(
    st.floats(-50, 50, allow_nan=False), max_size=4))
def test_numeric_wrap_lands_in_the_half_open_interval_elementwise(a, pad):
    from hybrid.expr import NUMPY_FUNCTIONS
    wrap_np = NUMPY_FUNCTIONS["wrap"]
    r = wrap_np(np.array([a]))[0]
    assert -math.pi < r <= math.pi
    # Congruent to a modulo 2 pi (to the rounding of a / 2 pi) ...
    k = (a - r) / (2 * math.pi)
    assert abs(k - round(k)) < 1e-9 * max(1.0, abs(k))
    # ... exactly a when already inside, and the same value in any batch.
    if -math.pi < a < math.pi:
        assert r == a
    assert wrap_np(np.array([a] + pad))[0] == r
    assert wrap_np(np.array(-math.pi)) == math.pi
