"""Tests of hybrid.loader: the file format of docs/FORMAT.md, its errors and spans."""
from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hybrid.errors import HybridError, ModelError
from hybrid.loader import _read_yaml, load, loads
from hybrid.model import Guard, symbol

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).parent.parent

S = symbol
h, v, g, e, n = (S(x) for x in ("h", "v", "g", "e", "n"))


def same(a, b) -> bool:
    """Two sympy expressions are equal (up to algebra)."""
    return sympy.simplify(sympy.expand(a - b)) == 0


# --------------------------------------------------------------------------- good files

def test_bouncing_ball_loads_to_the_expected_model():
    a = load(DATA / "bouncing_ball.yaml")
    assert a.name == "bouncing-ball"
    assert a.description == "A ball dropped from rest; restitution e."
    assert a.state == ("h", "v")
    assert a.parameter_names == ("g", "e", "h0")
    assert a.parameter_values == pytest.approx((9.81, 0.8, 10.0))
    assert a.registers == ("n",) and a.register_defaults == (0.0,)
    assert [name for name, _ in a.lets] == ["E"]
    assert same(a.lets[0][1], v**2 / 2 + g * h)

    (fall,) = a.modes
    assert fall.name == "fall"
    assert same(fall.flow[0], v) and same(fall.flow[1], -g)
    assert fall.lyapunov == S("E")
    assert fall.invariant.subs({h: 0}) == sympy.true
    assert fall.invariant.subs({h: -1}) == sympy.false

    (bounce,) = a.transitions
    assert (bounce.name, bounce.source, bounce.target) == ("bounce", "fall", "fall")
    assert isinstance(bounce.guard, Guard)
    assert same(bounce.guard.function, h) and bounce.guard.strict is False
    assert bounce.provided.subs({v: -1}) == sympy.true
    assert [var for var, _ in bounce.reset] == ["v", "n"]
    reset = dict(bounce.reset)
    assert same(reset["v"], -e * v) and same(reset["n"], n + 1)

    assert a.initial.mode == "fall"
    assert a.initial.state[0] == S("h0") and a.initial.state[1] == 0
    assert a.initial.registers == (0,)
    assert a.scenario.state[0][0] == "h"
    assert a.scenario.state[0][1].kind == "uniform"
    assert tuple(float(x) for x in a.scenario.state[0][1].args) == (5.0, 15.0)
    assert a.scenario.parameters[0][0] == "e"
    assert dict(a.checks) == {"zeno": {"horizon": 20}}

    # spans: 1-based lines of the fixture
    assert a.source == str(DATA / "bouncing_ball.yaml")
    assert a.span("name").line == 1
    assert a.span("modes.fall.flow.v").line == 10
    assert a.span("modes.fall.flow.v").column == 21
    assert a.span("transitions.0.when").line == 17
    assert a.span("transitions.0.reset.n").line == 19
    assert a.span("initial.state.h").line == 22
    assert a.span("checks.zeno.horizon").line == 30
    assert a.span("checks.zeno.horizon").column == 19
    assert a.span("scenario.state.h").line == 26
    assert a.span("modes.fall").line == 9           # a mapping: the key's line


def test_thermostat_mode_names_on_off_stay_strings():
    a = load(DATA / "thermostat.yaml")
    assert a.mode_names == ("on", "off")
    assert [t.name for t in a.transitions] == ["on->off#1", "off->on#1"]
    upward = a.transitions[0].guard                   # T >= Thigh: upward crossing
    assert same(upward.function, S("Thigh") - S("T"))
    assert a.parameter_dict["Tmid"] == pytest.approx(20.0)
    assert a.simulation.horizon == 100.0 and a.simulation.max_jumps == 500
    assert a.simulation.event_tol == pytest.approx(1e-9)
    kinds = [(name, d.kind) for name, d in a.scenario.parameters]
    assert kinds == [("H", "normal"), ("Tout", "choice")]      # in file order
    assert a.checks["convergence"]["mode"] == "on"
    assert a.span("checks.convergence.target").line == 39


def test_y_is_a_state_variable_not_a_boolean():
    a = load(DATA / "unicycle.yaml")
    assert a.state == ("x", "y", "theta")
    assert a.registers == ("n", "no")
    assert same(a.modes[0].flow[1], S("v") * sympy.sin(S("theta")))
    assert a.plot.xy == ("x", "y")
    assert a.plot.circles[0].label == "reference circle"
    assert a.plot.circles[0].r == S("r0")
    assert a.simulation.max_step == math.inf
    assert a.simulation.max_jumps_per_instant == 10
    assert a.simulation.rtol == pytest.approx(1e-9)
    assert a.simulation.method == "dopri5"           # the default
    assert loads(BASE + "simulation: {method: dop853}\n").simulation.method == "dop853"
    assert [t.name for t in a.transitions] == ["stop", "turn->drive#1", "turn->drive#2"]
    # resets in state order, then register order
    assert [var for var, _ in a.transitions[0].reset] == ["y", "n"]
    assert a.parameter_dict["r0"] == pytest.approx(2.0)
    assert a.checks["lyapunov"]["domain"]["y"] == [-1, 1]
    assert a.span("checks.lyapunov.domain.y").line == 47
    assert a.span("checks.lyapunov.domain.y.1").line == 47
    assert a.initial.registers[0] == 0            # n: default of `registers:`
    assert a.initial.registers[1] == S("rho") + 1


def test_checks_are_kept_raw_and_read_only_at_top_level():
    a = load(DATA / "unicycle.yaml")
    with pytest.raises(TypeError):
        a.checks["zeno"] = {}                                      # type: ignore[index]
    assert isinstance(a.checks["mlf"], dict)
    assert a.checks["mlf"]["relax"] == 0.0


def test_yaml_scalars_follow_the_core_schema():
    a = loads(textwrap.dedent("""\
        name: s
        state: [yes, no, on, off, Y, N]
        parameters: {p: 1e-9, q: 010, r: 0x10, s: 1_000}
        modes:
          m: {flow: {yes: 1, no: 1, on: 1, off: 1, Y: 1, N: 1}}
        initial: {mode: m, state: {yes: 0, no: 0, on: 0, off: 0, Y: 0, N: 0}}
        """))
    assert a.state == ("yes", "no", "on", "off", "Y", "N")
    assert a.parameter_values == pytest.approx((1e-9, 10, 16, 1000))


def test_derived_parameters_follow_overrides():
    text = textwrap.dedent("""\
        name: derived
        state: [x]
        parameters: {a: 2, b: a*3}
        modes:
          m: {flow: {x: -b*x}}
        initial: {mode: m, state: {x: a}}
        """)
    assert loads(text).parameter_dict == {"a": 2.0, "b": 6.0}
    changed = loads(text, overrides={"a": 5})
    assert changed.parameter_dict == {"a": 5.0, "b": 15.0}
    with pytest.raises(ModelError, match="did you mean 'a'"):
        loads(text, overrides={"aa": 1})


def test_load_with_overrides(tmp_path):
    a = load(DATA / "bouncing_ball.yaml", overrides={"e": 0.5})
    assert a.parameter_dict["e"] == 0.5


def test_default_transition_names_count_per_pair():
    a = loads(textwrap.dedent("""\
        name: pairs
        state: [x]
        modes:
          a: {flow: {x: 1}}
          b: {flow: {x: -1}}
        transitions:
          - {from: a, to: b, when: x >= 1}
          - {from: b, to: a, when: x <= 0}
          - {from: a, to: b, when: t >= 5}
          - {name: special, from: a, to: b, when: x >= 2}
          - {from: a, to: b, when: x >= 3}
        initial: {mode: a, state: {x: 0}}
        """))
    assert [t.name for t in a.transitions] == ["a->b#1", "b->a#1", "a->b#2", "special",
                                               "a->b#4"]


def test_quoted_values_with_commas_in_flow_mappings_are_fine():
    a = loads(textwrap.dedent("""\
        name: q
        state: [h]
        parameters: {lo: 1}
        modes:
          m: {flow: {h: "max(h, lo)"}}
        initial: {mode: m, state: {h: 1}}
        scenario:
          state: {h: "uniform(5, 15)"}
        """))
    assert a.scenario.state[0][1].kind == "uniform"
    assert a.modes[0].flow[0] == sympy.Max(h, S("lo"))


# --------------------------------------------------------------------------- bad files

BASE = """\
name: ball
state: [h, v]
parameters: {g: 9.81, e: 0.8}
modes:
  fall:
    flow: {h: v, v: -g}
transitions:
  - from: fall
    to: fall
    when: h <= 0
    reset: {v: -e*v}
initial:
  mode: fall
  state: {h: 1, v: 0}
"""


def variant(old: str, new: str, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


BAD = [
    ("missing name", variant("name: ball\n", ""), 1,
     ["missing the required key 'name'"]),
    ("missing modes", variant("modes:\n  fall:\n    flow: {h: v, v: -g}\n", ""), 1,
     ["'modes'"]),
    ("unknown top-level key", variant("transitions:", "transitons:"), 7,
     ["unknown key 'transitons'", "did you mean 'transitions'"]),
    ("not a mapping", "- just\n- a list\n", 1, ["must be a mapping"]),
    ("empty file", "# nothing\n", 1, ["empty"]),
    ("flow missing a variable", variant("{h: v, v: -g}", "{h: v}"), 6,
     ["missing v", "every state variable"]),
    ("flow with an extra variable", variant("{h: v, v: -g}", "{h: v, v: -g, w: 1}"), 6,
     ["'w'", "not a state variable"]),
    ("flow of a register", variant("modes:", "registers: {k: 0}\nmodes:") .replace(
        "{h: v, v: -g}", "{h: v, v: -g, k: 1}"), 7, ["'k'", "register"]),
    ("unknown key in a mode", variant("    flow:", "    invariant: h >= 0\n    lyapnov: h\n"
                                      "    flow:"), 7,
     ["unknown key 'lyapnov'", "did you mean 'lyapunov'"]),
    ("unknown mode in to", variant("to: fall", "to: fal"), 9,
     ["no mode 'fal'", "did you mean 'fall'"]),
    ("unknown mode in initial", variant("mode: fall", "mode: falls"), 13,
     ["no mode 'falls'", "did you mean 'fall'"]),
    ("when with and", variant("when: h <= 0", "when: h <= 0 and v < 0"), 10,
     ["exactly one comparison", "provided", "v < 0"]),
    ("when with or", variant("when: h <= 0", "when: h <= 0 or v < 0"), 10,
     ["exactly one comparison", "or"]),
    ("when not a comparison", variant("when: h <= 0", "when: h"), 10, ["when"]),
    ("missing when", variant("    when: h <= 0\n", ""), 8, ["'when'"]),
    ("cyclic lets", variant("modes:", "let:\n  a: b + 1\n  b: c*2\n  c: a - h\nmodes:"), 5,
     ["cycle", "a -> b -> c -> a"]),
    ("let uses a later let", variant("modes:", "let:\n  a: b + 1\n  b: h*2\nmodes:"), 5,
     ["'b'", "defined later"]),
    ("let uses itself", variant("modes:", "let:\n  a: a + 1\nmodes:"), 5,
     ["cycle", "a -> a"]),
    ("duplicate keys", variant("modes:", "let:\n  E: v**2\n  F: h\n  E: h\nmodes:"), 7,
     ["duplicate key 'E'", "line 5", "line 7"]),
    ("duplicate keys in a flow mapping", variant("{h: v, v: -g}", "{h: v, v: -g, h: 1}"),
     6, ["duplicate key 'h'"]),
    ("comma trap", BASE + "scenario:\n  state: {h: uniform(5, 15)}\n", 16,
     ["uniform(5, 15)", "block style", '{h: "uniform(5, 15)"}']),
    ("comma trap in a flow list", variant("state: [h, v]", "state: [h, v, min(a, b)]"), 2,
     ['"min(a, b)"']),
    ("comma trap, balanced pieces", BASE + "scenario:\n  state: {h: 5, 15}\n", 16,
     ["'15'", "without a value"]),
    ("unknown name in an expression", variant("{h: v, v: -g}", "{h: v, v: -gg}"), 6,
     ["'gg'", "did you mean 'g'"]),
    ("unknown name in a guard", variant("when: h <= 0", "when: hh <= 0"), 10,
     ["'hh'", "did you mean 'h'"]),
    ("deep nesting", "a: " + "[" * 5000 + "]" * 5000 + "\n", 1, ["nested too deeply"]),
    ("non-printable character", "name: a\x07b\n", 1, ["YAML"]),
    ("reset of an unknown variable", variant("reset: {v: -e*v}", "reset: {w: -e*v}"), 11,
     ["reset of 'w'", "state variables and registers"]),
    ("reset of a parameter", variant("reset: {v: -e*v}", "reset: {v: -e*v, g: 1}"), 11,
     ["'g'", "parameter"]),
    ("parameter uses a later parameter", variant("{g: 9.81, e: 0.8}", "{g: 2*e, e: 0.8}"),
     3, ["'e'", "defined later"]),
    ("parameter uses a state variable", variant("{g: 9.81, e: 0.8}", "{g: 9.81, e: h}"),
     3, ["'h' is a state variable"]),
    ("boolean where a number is expected", variant("e: 0.8", "e: true"), 3,
     ["boolean"]),
    ("boolean as a register default", variant("modes:", "registers: {k: false}\nmodes:"),
     4, ["boolean"]),
    ("invalid identifier", variant("state: [h, v]", "state: [h, 2v]"), 2,
     ["'2v' is not a valid name"]),
    ("keyword as state name", variant("state: [h, v]", "state: [h, v, lambda]"), 2,
     ["'lambda' is a Python keyword"]),
    ("function name as a parameter", variant("{g: 9.81, e: 0.8}", "{g: 9.81, e: 0.8, "
                                             "sin: 1}"), 3, ["'sin' is a function"]),
    ("t as a name", variant("state: [h, v]", "state: [h, v, t]"), 2, ["'t' is time"]),
    ("double underscore", variant("state: [h, v]", "state: [h, v, __x]"), 2,
     ["double underscore"]),
    ("a name used twice", variant("{g: 9.81, e: 0.8}", "{g: 9.81, e: 0.8, h: 1}"), 3,
     ["'h' is declared twice"]),
    ("duplicate state variable", variant("state: [h, v]", "state: [h, v, h]"), 2,
     ["'h' is declared twice"]),
    ("bad distribution", BASE + "scenario:\n  state:\n    h: gauss(5, 15)\n", 17,
     ["gauss"]),
    ("distribution of an unknown variable", BASE + "scenario:\n  state:\n    hh: "
     "uniform(0, 1)\n", 17, ["'hh'", "did you mean 'h'"]),
    ("distribution using a state variable", BASE + "scenario:\n  parameters:\n    e: "
     "uniform(0, v)\n", 17, ["'v' is a state variable"]),
    ("YAML syntax error", variant("    to: fall\n", "    to: [fall\n"), 10,
     ["YAML syntax error"]),
    ("initial state missing a variable", variant("{h: 1, v: 0}", "{h: 1}"), 14,
     ["missing v"]),
    ("initial state uses a state variable", variant("{h: 1, v: 0}", "{h: 1, v: h}"), 14,
     ["'h' is a state variable"]),
    ("duplicate transition names", variant("  - from: fall\n", "  - {name: b, from: fall, "
                                           "to: fall, when: v >= 0}\n  - name: b\n"
                                           "    from: fall\n"), 9,
     ["two transitions are named 'b'", "lines 8 and 9"]),
    ("unsupported tag", variant("name: ball", "name: !!python/object:os.system ball"), 1,
     ["unsupported YAML tag"]),
    ("unknown key with anchors", variant("modes:", "base: &b {h: v}\nmodes:"), 4,
     ["unknown key 'base'"]),
    ("merge key", BASE + "checks:\n  zeno: &z {horizon: 5}\n  mlf:\n    <<: *z\n", 18,
     ["merge keys"]),
    ("simulation not positive", BASE + "simulation: {horizon: -1}\n", 15, ["positive"]),
    ("simulation integer", BASE + "simulation: {max_jumps: 2.5}\n", 15, ["integer"]),
    ("simulation unknown key", BASE + "simulation: {horizn: 5}\n", 15,
     ["did you mean 'horizon'"]),
    ("simulation unknown method", BASE + "simulation: {method: dop835}\n", 15,
     ["simulation.method='dop835'", "did you mean 'dop853'", "dopri5, dop853"]),
    ("simulation method not a string", BASE + "simulation: {method: 5}\n", 15,
     ["simulation.method must be a string"]),
    ("plot xy not state", BASE + "plot: {xy: [h, w]}\n", 15, ["'w'"]),
    ("two documents", BASE + "---\nname: other\n", 15, ["YAML syntax error"]),
]


@pytest.mark.parametrize("text, line, fragments", [case[1:] for case in BAD],
                         ids=[case[0] for case in BAD])
def test_bad_files_raise_model_errors_with_line_and_message(text, line, fragments):
    with pytest.raises(ModelError) as info:
        loads(text, source="bad.yaml")
    err = info.value
    message = str(err)
    assert message.startswith("bad.yaml"), message
    assert err.span.line == line, message
    for fragment in fragments:
        assert fragment in message, message


def test_expression_error_column_points_at_the_name():
    text = variant("{h: v, v: -g}", "{h: v, v: -g*hh}")
    with pytest.raises(ModelError) as info:
        loads(text, "bad.yaml")
    err = info.value
    line = text.splitlines()[5]
    assert err.span.line == 6
    assert err.span.column == line.index("hh") + 1
    assert err.field == "modes.fall.flow.v"
    assert "^" in str(err)                              # the caret text is kept


def test_unknown_name_suggests_a_known_one():
    with pytest.raises(ModelError) as info:
        loads(variant("reset: {v: -e*v}", "reset: {v: -ee*v}"), "bad.yaml")
    assert info.value.span.line == 11
    assert "did you mean 'e'" in str(info.value)


def test_file_not_found():
    with pytest.raises(ModelError, match="file not found") as info:
        load(DATA / "no_such_file.yaml")
    assert "no_such_file.yaml" in str(info.value)


def test_not_utf8(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"name: caf\xe9\nstate: [x]\n")
    with pytest.raises(ModelError, match="UTF-8") as info:
        load(path)
    assert info.value.span.line == 1


def test_model_errors_are_hybrid_errors():
    with pytest.raises(HybridError):
        loads("name: [", "x.yaml")


def test_non_finite_override_and_bad_override():
    with pytest.raises(ModelError, match="number"):
        loads(BASE, overrides={"g": "abc"})
    with pytest.raises(ModelError, match="finite"):
        loads(BASE, overrides={"g": math.inf})


# --------------------------------------------------------------------------- JSON Schema

def _good_files():
    files = sorted(DATA.glob("*.yaml")) + sorted((ROOT / "sims").glob("**/*.yaml"))
    return [f for f in files if not f.name.startswith("bad")]


@pytest.mark.parametrize("path", _good_files(), ids=lambda p: p.name)
def test_schema_validates_good_files(path):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "docs" / "automaton.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    data = _read_yaml(path.read_text(encoding="utf-8"), str(path)).value
    jsonschema.Draft202012Validator(schema).validate(data)


def test_schema_rejects_unknown_top_level_keys():
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "docs" / "automaton.schema.json").read_text())
    data = _read_yaml(variant("transitions:", "transitons:"), "x").value
    assert not jsonschema.Draft202012Validator(schema).is_valid(data)


# --------------------------------------------------------------------------- round trip

NAMES = ["x", "y", "n", "yes", "no", "on", "off", "Y", "N", "h", "v", "theta", "q_1",
         "On", "NO"]


def _dump_expr(expr, to_source, quote: bool) -> str:
    text = to_source(expr)
    return json.dumps(text) if quote or "," in text or ":" in text else text


@st.composite
def automata(draw):
    """A random small automaton as plain data with sympy expressions."""
    names = draw(st.lists(st.sampled_from(NAMES), min_size=2, max_size=6, unique=True))
    n_state = draw(st.integers(1, min(3, len(names) - 1)))
    state, rest = names[:n_state], names[n_state:]
    registers = rest[:draw(st.integers(0, len(rest)))]
    params = [f"p{k}" for k in range(draw(st.integers(0, 3)))]
    syms = [S(x) for x in (*state, *registers, *params)]
    small = st.integers(-3, 3)

    def poly(allowed):
        terms = draw(st.lists(st.tuples(small, st.lists(st.sampled_from(allowed),
                                                        max_size=2)) if allowed
                              else st.tuples(small, st.just([])), min_size=1,
                              max_size=3))
        return sympy.Add(*[c * sympy.Mul(*f) for c, f in terms])

    param_exprs = []
    for k, p in enumerate(params):
        if k and draw(st.booleans()):
            param_exprs.append((p, S(params[draw(st.integers(0, k - 1))]) *
                                draw(st.integers(1, 3)) + draw(small)))
        else:
            param_exprs.append((p, sympy.Integer(draw(small))
                                if draw(st.booleans())
                                else sympy.Rational(draw(st.integers(-9, 9)), 4)))
    modes = [f"m{k}" for k in range(draw(st.integers(1, 3)))]
    flows = {m: [poly(syms) for _ in state] for m in modes}
    transitions = []
    for _ in range(draw(st.integers(0, 3))):
        src, dst = draw(st.sampled_from(modes)), draw(st.sampled_from(modes))
        op = draw(st.sampled_from(["<", "<=", ">", ">="]))
        lhs, rhs = poly(syms), sympy.Integer(draw(small))
        reset_vars = draw(st.lists(st.sampled_from([*state, *registers]), unique=True,
                                   max_size=2))
        transitions.append((src, dst, op, lhs, rhs,
                            {r: poly(syms) for r in reset_vars}))
    initial_mode = draw(st.sampled_from(modes))
    initial = {x: poly([S(p) for p in params]) for x in state}
    defaults = {r: draw(small) for r in registers}
    style = draw(st.sampled_from(["flow", "block"]))
    quote = draw(st.booleans())
    return dict(state=state, registers=registers, defaults=defaults,
                parameters=param_exprs, modes=modes, flows=flows,
                transitions=transitions, initial_mode=initial_mode, initial=initial,
                style=style, quote=quote)


def dump(spec, to_source) -> str:
    """A small YAML dumper of the spec (the loader's inverse)."""
    q = spec["quote"]

    def mapping(items, indent):
        items = list(items)
        if spec["style"] == "flow" or not items:
            return " {" + ", ".join(f"{k}: {val}" for k, val in items) + "}"
        pad = " " * indent
        return "".join(f"\n{pad}{k}: {val}" for k, val in items)

    out = ["name: random", f"state: [{', '.join(spec['state'])}]"]
    if spec["parameters"]:
        out.append("parameters:" + mapping(
            ((p, _dump_expr(x, to_source, q)) for p, x in spec["parameters"]), 2))
    if spec["registers"]:
        out.append("registers:" + mapping(spec["defaults"].items(), 2))
    out.append("modes:")
    for m in spec["modes"]:
        out.append(f"  {m}:")
        out.append("    flow:" + mapping(
            ((x, _dump_expr(f, to_source, q)) for x, f in zip(spec["state"],
                                                               spec["flows"][m])), 6))
    if spec["transitions"]:
        out.append("transitions:")
    for src, dst, op, lhs, rhs, reset in spec["transitions"]:
        when = f"{to_source(lhs)} {op} {to_source(rhs)}"
        out.append(f"  - from: {src}\n    to: {dst}\n    when: {json.dumps(when)}")
        if reset:
            out.append("    reset:" + mapping(
                ((r, _dump_expr(x, to_source, q)) for r, x in reset.items()), 6))
    out.append(f"initial:\n  mode: {spec['initial_mode']}\n  state:" + mapping(
        ((x, _dump_expr(val, to_source, q)) for x, val in spec["initial"].items()), 4))
    return "\n".join(out) + "\n"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(automata())
def test_round_trip(spec):
    from hybrid.expr import to_source
    text = dump(spec, to_source)
    a = loads(text, "random.yaml")
    assert a.state == tuple(spec["state"])
    assert a.registers == tuple(spec["registers"])
    assert a.register_defaults == tuple(float(spec["defaults"][r])
                                        for r in spec["registers"])
    assert a.parameter_names == tuple(p for p, _ in spec["parameters"])
    for (_, want), (_, got) in zip(spec["parameters"], a.parameters):
        assert same(got, want)
    assert a.mode_names == tuple(spec["modes"])
    for mode in a.modes:
        for got, want in zip(mode.flow, spec["flows"][mode.name]):
            assert same(got, want), text
    assert len(a.transitions) == len(spec["transitions"])
    pairs: dict = {}
    for tr, (src, dst, op, lhs, rhs, reset) in zip(a.transitions, spec["transitions"]):
        pairs[src, dst] = pairs.get((src, dst), 0) + 1
        assert tr.name == f"{src}->{dst}#{pairs[src, dst]}"
        assert (tr.source, tr.target) == (src, dst)
        want = lhs - rhs if op in ("<", "<=") else rhs - lhs
        assert same(tr.guard.function, want)
        assert tr.guard.strict == (op in ("<", ">"))
        order = [*spec["state"], *spec["registers"]]
        assert [r for r, _ in tr.reset] == [r for r in order if r in reset]
        for r, x in tr.reset:
            assert same(x, reset[r])
    assert a.initial.mode == spec["initial_mode"]
    for got, x in zip(a.initial.state, spec["state"]):
        assert same(got, spec["initial"][x])
