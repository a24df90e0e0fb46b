"""YAML text -> :class:`~hybrid.model.HybridAutomaton`, every error with file:line:col.

The file format is documented completely in ``docs/FORMAT.md``; this module is its
reference implementation.  Two layers:

1. **YAML** (:func:`_read_yaml`): the text is composed into nodes with a *safe* loader
   whose plain scalars follow the YAML 1.2 core schema (``y``, ``n``, ``yes``, ``no``,
   ``on``, ``off`` are strings, only ``true``/``false`` are booleans; ``1e-9`` is a
   number; ``010`` is ten).  The nodes are turned into plain Python values by hand so
   that every mapping key and value gets its place in the file (``spans``), duplicate
   keys are refused (naming both lines) and values split by a comma inside a flow
   mapping (``{h: uniform(5, 15)}``) are caught instead of loading something else than
   was meant.
2. **Format** (:class:`_Builder`): every section is checked (required and unknown keys
   with suggestions, names, order of parameters and lets, flows covering the state,
   guards being one comparison, ...) and the expressions are parsed with
   :mod:`hybrid.expr` (never ``eval``).  The result is the frozen model.

Every error is a :class:`~hybrid.errors.ModelError` (``file:line:col: field: message``);
nothing half-loaded is ever returned.
"""
from __future__ import annotations

__all__ = ["load", "loads"]

import ast
import difflib
import keyword
import math
import os
import re
from dataclasses import replace
from types import MappingProxyType
from typing import Any, Callable, Mapping

import sympy
import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from . import expr as _expr
from . import limits as _limits
from .errors import ExpressionError, HybridError, ModelError, SourceSpan
from .expr import parse_condition, parse_distribution, parse_expression, parse_guard
from .model import (NEVER, SIMULATION_BACKENDS, TIME, Circle, Distribution, Guard,
                    HybridAutomaton, Initial, Mode, PlotSpec, Scenario, SimulationSettings,
                    Switching, Transition, resolve_parameters, symbol)
from .tableaus import METHODS

# --------------------------------------------------------------------------- names

#: Functions of the expression language (and of scenario distributions): no file name
#: may shadow them.
FUNCTION_NAMES = frozenset(
    "sin cos tan asin acos atan atan2 sinh cosh tanh exp log sqrt abs sign min max "
    "hypot sinc wrap where uniform normal choice".split()) | \
    frozenset(getattr(_expr, "FUNCTIONS", ()))
#: Built-in names of the expression language.
BUILTIN_NAMES = frozenset({"pi", "t"})

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_MODE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*\Z")

TOP_LEVEL_KEYS = ("name", "description", "state", "parameters", "registers", "let",
                  "modes", "transitions", "initial", "scenario", "checks", "plot",
                  "simulation")
REQUIRED_TOP_LEVEL = ("name", "state", "modes", "initial")
MODE_KEYS = ("flow", "invariant", "lyapunov")
TRANSITION_KEYS = ("name", "from", "to", "when", "switching", "provided", "reset")
#: Keys of a transition's ``switching:`` (a transition firing at random instants).
SWITCHING_KEYS = ("rate", "dwell")
INITIAL_KEYS = ("mode", "state", "registers")
SCENARIO_KEYS = ("state", "parameters")
PLOT_KEYS = ("xy", "circles", "groups", "log")
CIRCLE_KEYS = ("x", "y", "r", "label")
SIMULATION_KEYS = ("horizon", "rtol", "atol", "event_tol", "max_step", "max_jumps",
                   "max_jumps_per_instant", "method", "backend")


def _name_problem(name: Any) -> str | None:
    """Why ``name`` cannot name a state variable, register, parameter or let."""
    if not isinstance(name, str):
        return (f"{_show(name)} is not a name (YAML read it as a {_yaml_type(name)}); "
                "names are made of letters, digits and underscores")
    if not _IDENTIFIER.match(name):
        return (f"{name!r} is not a valid name: use ASCII letters, digits and "
                "underscores, starting with a letter or an underscore")
    if keyword.iskeyword(name):
        return f"{name!r} is a Python keyword and cannot be a name"
    if name in FUNCTION_NAMES:
        return f"{name!r} is a function of the expression language and cannot be a name"
    if name == "pi":
        return "'pi' is the built-in constant and cannot be a name"
    if name == "t":
        return "'t' is time and cannot be a name"
    if name.startswith("__"):
        return f"{name!r}: names may not start with a double underscore"
    return None


def _suggest(name: Any, candidates) -> str:
    hint = difflib.get_close_matches(str(name), [str(c) for c in candidates], n=1)
    return f"; did you mean {hint[0]!r}?" if hint else ""


def _show(value: Any) -> str:
    if value is None:
        return "nothing"
    if value is True:
        return "true"
    if value is False:
        return "false"
    return repr(value)


def _yaml_type(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "list"
    if isinstance(value, dict):
        return "mapping"
    return type(value).__name__


def _got(value: Any) -> str:
    """``value`` described for an error message ("the string 'x'", "a list", ...)."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"the boolean {_show(value)}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


# --------------------------------------------------------------------------- YAML layer

class _Loader(yaml.SafeLoader):
    """A SafeLoader whose plain scalars follow the YAML 1.2 core schema.

    PyYAML implements YAML 1.1, where ``y``, ``n``, ``yes``, ``no``, ``on`` and ``off``
    are booleans (a state variable ``y`` in ``{x: v, y: w}`` would become the key
    ``True``), ``010`` is octal, ``1:30`` is sexagesimal and ``1e-9`` is a string.
    Only the resolvers below are kept; nothing else is given an implicit type.
    """


_Loader.yaml_implicit_resolvers = {}
for _tag, _regexp, _first in (
        ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
        ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
        ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$",
         "-+0123456789"),
        ("tag:yaml.org,2002:float",
         r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
         r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$", "-+.0123456789")):
    _Loader.add_implicit_resolver(_tag, re.compile(_regexp), list(_first))

_TAG = "tag:yaml.org,2002:"
_MAX_NODES = 200_000          # bound on alias expansion ("billion laughs")


def _tag_name(tag: str) -> str:
    return "!!" + tag[len(_TAG):] if tag.startswith(_TAG) else tag


def _mark_span(source: str, mark) -> SourceSpan:
    return SourceSpan(source, mark.line + 1, mark.column + 1)


class _Document:
    """The plain value of a YAML file plus where every field of it is."""

    def __init__(self, text: str, source: str):
        self.text = text
        self.source = source
        self.key_spans: dict[str, SourceSpan] = {}
        self.value_spans: dict[str, SourceSpan] = {}
        self.collections: set[str] = set()
        self.scalar_nodes: dict[str, ScalarNode] = {}
        self._count = 0
        self.root_span = SourceSpan(source, 1, 1)
        self.value: Any = None

    # ------------------------------------------------------------------ reading
    def read(self) -> "_Document":
        try:
            node = yaml.compose(self.text, Loader=_Loader)
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            problem = exc.problem or "invalid YAML"
            context = f" ({exc.context})" if exc.context and exc.problem else ""
            span = _mark_span(self.source, mark) if mark else SourceSpan(self.source)
            raise ModelError(f"YAML syntax error: {problem}{context}", span) from None
        except RecursionError:
            raise ModelError("the YAML is nested too deeply",
                             SourceSpan(self.source, 1, 1)) from None
        except yaml.YAMLError as exc:          # ReaderError: a character YAML refuses
            position = getattr(exc, "position", None)
            span = SourceSpan(self.source)
            if isinstance(position, int):
                before = self.text[:position]
                span = SourceSpan(self.source, before.count("\n") + 1,
                                  position - (before.rfind("\n") + 1) + 1)
            raise ModelError(f"YAML error: {exc}", span) from None
        if node is None:
            raise ModelError("the file is empty: expected a mapping with name, state, "
                             "modes and initial", self.root_span)
        self.root_span = _mark_span(self.source, node.start_mark)
        try:
            self.value = self._build(node, "", frozenset())
        except RecursionError:
            raise ModelError("the YAML is nested too deeply", self.root_span) from None
        return self

    def _error(self, message: str, node: Node, path: str) -> ModelError:
        return ModelError(message, _mark_span(self.source, node.start_mark), path)

    def _build(self, node: Node, path: str, active: frozenset) -> Any:
        self._count += 1
        if self._count > _MAX_NODES:
            raise self._error(f"the document has more than {_MAX_NODES} values "
                              "(aliases expanding without bound?)", node, path)
        if path:
            self.value_spans[path] = _mark_span(self.source, node.start_mark)
        if isinstance(node, ScalarNode):
            if path:
                self.scalar_nodes[path] = node
            return self._scalar(node, path)
        if id(node) in active:
            raise self._error("an alias refers to a value that contains it (recursive "
                              "YAML structures are not allowed)", node, path)
        active = active | {id(node)}
        if path:
            self.collections.add(path)
        if isinstance(node, SequenceNode):
            if node.tag != _TAG + "seq":
                raise self._error(f"unsupported YAML tag {_tag_name(node.tag)} on a list",
                                  node, path)
            if node.flow_style:
                self._check_flow_split(node, path)
            return [self._build(item, _join(path, k), active)
                    for k, item in enumerate(node.value)]
        assert isinstance(node, MappingNode)
        if node.tag != _TAG + "map":
            raise self._error(f"unsupported YAML tag {_tag_name(node.tag)} on a mapping",
                              node, path)
        if node.flow_style:
            self._check_flow_split(node, path)
        result: dict[Any, Any] = {}
        first_seen: dict[Any, Node] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, ScalarNode):
                raise self._error("a key must be a plain name or number, not a list or "
                                  "mapping", key_node, path)
            if key_node.tag == _TAG + "str" and key_node.value == "<<" and \
                    key_node.style is None:
                raise self._error("YAML merge keys (<<) are not supported: write the "
                                  "keys out", key_node, path)
            key = self._scalar(key_node, path)
            if key in first_seen:
                first = first_seen[key].start_mark.line + 1
                again = key_node.start_mark.line + 1
                raise ModelError(
                    f"duplicate key {_show(key)}: first at line {first}, again at line "
                    f"{again} (YAML would silently keep only the last one)",
                    _mark_span(self.source, key_node.start_mark), _join(path, key))
            first_seen[key] = key_node
            key_path = _join(path, key)
            self.key_spans[key_path] = _mark_span(self.source, key_node.start_mark)
            result[key] = self._build(value_node, key_path, active)
        return result

    def _scalar(self, node: ScalarNode, path: str) -> Any:
        tag, text = node.tag, node.value
        if tag == _TAG + "str":
            return text
        if tag == _TAG + "null":
            return None
        if tag == _TAG + "bool":
            if text in ("true", "True", "TRUE"):
                return True
            if text in ("false", "False", "FALSE"):
                return False
        elif tag == _TAG + "int":
            body = text.strip()
            try:
                if body.startswith("0o"):
                    return int(body[2:], 8)
                if body.startswith("0x"):
                    return int(body[2:], 16)
                return int(body, 10)
            except ValueError:
                pass
        elif tag == _TAG + "float":
            body = text.strip()
            low = body.lower()
            if low in (".inf", "+.inf"):
                return math.inf
            if low == "-.inf":
                return -math.inf
            if low == ".nan":
                return math.nan
            try:
                return float(body)
            except ValueError:
                pass
        else:
            raise self._error(f"unsupported YAML tag {_tag_name(tag)}: the format uses "
                              "plain strings, numbers, booleans, lists and mappings",
                              node, path)
        raise self._error(f"{text!r} is not a valid {tag[len(_TAG):]}", node, path)

    # ------------------------------------------------------------------ the comma trap
    def _check_flow_split(self, node: Node, path: str) -> None:
        """Refuse a flow collection in which a comma has split a value.

        Inside ``{...}`` or ``[...]`` a comma ends the value, so
        ``{h: uniform(5, 15)}`` reads as ``{'h': 'uniform(5', '15)': None}``.
        """
        pieces: list[tuple[ScalarNode, ScalarNode | None]] = []   # (node, key-of-it)
        if isinstance(node, MappingNode):
            for key_node, value_node in node.value:
                for part, key in ((key_node, None), (value_node, key_node)):
                    if isinstance(part, ScalarNode) and part.style is None and \
                            part.value != "":
                        pieces.append((part, key if isinstance(key, ScalarNode) else None))
        else:
            pieces = [(item, None) for item in node.value
                      if isinstance(item, ScalarNode) and item.style is None]
        inside = "a flow mapping {...}" if isinstance(node, MappingNode) \
            else "a flow list [...]"
        for k, (part, key) in enumerate(pieces):
            depth = part.value.count("(") - part.value.count(")")
            if depth == 0:
                continue
            where = _join(path, key.value) if key is not None else path
            intended = None
            split = [part.value]
            if depth > 0:
                for later, _ in pieces[k + 1:]:
                    split.append(later.value)
                    depth += later.value.count("(") - later.value.count(")")
                    if depth <= 0:
                        intended = self.text[part.start_mark.index:later.end_mark.index]
                        break
            shown = ", ".join(repr(s) for s in split)
            if intended is None:
                raise self._error(
                    f"{part.value!r} has unbalanced parentheses; inside {inside} a comma "
                    "ends the value, so a value with commas must be quoted "
                    "(\"...\") or written in block style", part, where)
            if key is not None:
                how = (f"write it in block style (`{key.value}: {intended}` on a line of "
                       f"its own) or quote the value: {{{key.value}: \"{intended}\"}}")
            else:
                how = (f"quote the item: [\"{intended}\"], or write the list in block "
                       f"style (`- {intended}`)")
            raise self._error(
                f"the value `{intended}` was split at its comma into {shown}: inside "
                f"{inside} a comma ends the value; {how}", part, where)
        if isinstance(node, MappingNode):
            for key_node, value_node in node.value:
                if isinstance(key_node, ScalarNode) and key_node.style is None and \
                        isinstance(value_node, ScalarNode) and value_node.style is None \
                        and value_node.value == "" and \
                        not _MODE_NAME.match(key_node.value):
                    raise self._error(
                        f"{key_node.value!r} is a key without a value; inside {inside} a "
                        "comma ends the value, so a value with commas must be quoted "
                        "(\"...\") or written in block style", key_node,
                        _join(path, key_node.value))

    # ------------------------------------------------------------------ places
    def span(self, path: str) -> SourceSpan:
        """The public span of a field: its value if a scalar, its key otherwise."""
        if path in self.collections and path in self.key_spans:
            return self.key_spans[path]
        if path in self.value_spans:
            return self.value_spans[path]
        if path in self.key_spans:
            return self.key_spans[path]
        parent = path.rpartition(".")[0]
        return self.key_span(parent) if parent else self.root_span

    def key_span(self, path: str) -> SourceSpan:
        """Where the key of field ``path`` is (its value's place if it has no key)."""
        if not path:
            return self.root_span
        if path in self.key_spans:
            return self.key_spans[path]
        if path in self.value_spans:
            return self.value_spans[path]
        return self.key_span(path.rpartition(".")[0])

    def spans(self) -> dict[str, SourceSpan]:
        paths = list(dict.fromkeys([*self.key_spans, *self.value_spans]))
        return {p: self.span(p) for p in paths}

    def text_offset(self, path: str, text: str) -> int | None:
        """0-based column of ``text`` inside the value of ``path`` when the value is
        written on one line as exactly that text (else None)."""
        node = self.scalar_nodes.get(path)
        if node is None or node.start_mark.line != node.end_mark.line:
            return None
        start, end = node.start_mark.index, node.end_mark.index
        raw = self.text[start:end]
        if node.style in ("'", '"'):
            raw = raw[1:-1]
            start += 1
        if raw == text:
            return node.start_mark.column + (start - node.start_mark.index)
        if text and raw.strip() == text.strip():
            return node.start_mark.column + (start - node.start_mark.index) + \
                (len(raw) - len(raw.lstrip())) - (len(text) - len(text.lstrip()))
        return None


def _read_yaml(text: str, source: str = "<string>") -> _Document:
    """Compose and check ``text``; the plain value is ``.value``."""
    return _Document(text, source).read()


# --------------------------------------------------------------------------- expressions

def _names_in(text: Any) -> list[tuple[str, int]]:
    """Names used in expression ``text`` (in order of appearance) with their 0-based
    offset in ``text``; read with :mod:`ast` only (nothing is evaluated)."""
    if not isinstance(text, str):
        return []
    lead = len(text) - len(text.lstrip())
    body = text.strip()
    shift = lead
    try:
        tree = ast.parse(body, mode="eval")
    except (SyntaxError, ValueError):
        try:
            tree = ast.parse(f"({body})", mode="eval")
            shift = lead - 1
        except (SyntaxError, ValueError, RecursionError):
            return []
    except RecursionError:
        return []
    starts = [0]
    for line in body.splitlines(keepends=True):
        starts.append(starts[-1] + len(line))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            line = min(max(node.lineno - 1, 0), len(starts) - 1)
            found.append((starts[line] + node.col_offset + shift, node.id))
    found.sort()
    return [(name, max(col, 0)) for col, name in found]


# --------------------------------------------------------------------------- sizes

class _SizeEstimator:
    """(polynomial degree, tree size) of an expression with its lets substituted,
    computed on the let definitions (each once) without expanding anything.

    Degree: state variables, registers and ``t`` 1, parameters and numbers 0; a sum
    (and every function) takes the largest degree of its arguments, a product the
    sum, ``a**n`` ``|n|`` times the degree of ``a`` (``n`` a number or an expression
    of parameters, at their values).  Size: nodes of the expanded tree.
    """

    def __init__(self, parameters: set, values: dict):
        self.parameters = parameters
        self.values = values
        self.lets: dict[sympy.Symbol, tuple[float, float]] = {}

    def estimate(self, expr: sympy.Basic) -> tuple[float, float]:
        memo: dict[int, tuple[float, float]] = {}
        # Post-order without recursion (sympy trees of long sums can be deep).
        stack = [(expr, False)]
        while stack:
            node, ready = stack.pop()
            if id(node) in memo:
                continue
            if not ready and node.args:
                stack.append((node, True))
                stack.extend((arg, False) for arg in node.args if id(arg) not in memo)
                continue
            memo[id(node)] = self.node(node, [memo[id(a)] for a in node.args])
        return memo[id(expr)]

    def node(self, node: sympy.Basic, args: list[tuple[float, float]]
             ) -> tuple[float, float]:
        if not node.args:
            if node in self.lets:
                return self.lets[node]
            if isinstance(node, sympy.Symbol):
                return (0.0 if node in self.parameters else 1.0), 1.0
            return 0.0, 1.0
        size = 1.0 + sum(s for _, s in args)
        if isinstance(node, sympy.Mul):
            return sum(d for d, _ in args), size
        if isinstance(node, sympy.Pow):
            (base, _), (exp_degree, _) = args
            if base == 0:
                return 0.0, size
            if exp_degree == 0:
                try:
                    power = abs(float(node.exp.xreplace(self.values)))
                except (TypeError, ValueError, OverflowError):
                    power = math.inf
                if math.isnan(power):
                    power = math.inf
                return base * power, size
            return base + exp_degree, size
        return max(d for d, _ in args), size


# --------------------------------------------------------------------------- format layer

class _Builder:
    """Checks the plain value of a file against the format and builds the model."""

    KIND = {"state": "a state variable", "register": "a register",
            "parameter": "a parameter", "let": "a let"}
    SIMULATION_MAXIMA = {"max_jumps": _limits.MAX_JUMPS,
                         "max_jumps_per_instant": _limits.MAX_JUMPS_PER_INSTANT}
    SIMULATION_MAXIMA_WHY = {
        "max_jumps": "jumps of one run; a run past it ends with status max_jumps",
        "max_jumps_per_instant": "jumps at one instant; past it a run ends with "
                                 "status zeno_instant"}

    def __init__(self, doc: _Document):
        self.doc = doc
        self.source = doc.source
        self.kinds: dict[str, tuple[str, str]] = {}      # name -> (kind, path)
        self.names: dict[str, sympy.Symbol] = {}

    # ------------------------------------------------------------------ errors
    def error(self, message: str, path: str, *, key: bool = False) -> ModelError:
        span = self.doc.key_span(path) if key else self.doc.span(path)
        return ModelError(message, span, path)

    def expression_error(self, exc: ExpressionError, path: str) -> ModelError:
        span = self.doc.span(path)
        offset = self.doc.text_offset(path, exc.text) if exc.text else None
        if offset is not None and span.line:
            span = SourceSpan(span.file, span.line, offset + exc.column + 1)
        return ModelError(str(exc), span, path)

    def line_of(self, path: str) -> int:
        return self.doc.key_span(path).line

    # ------------------------------------------------------------------ shapes
    def mapping(self, value: Any, path: str, what: str, *, optional: bool = True) -> dict:
        if value is None and optional:
            return {}
        if not isinstance(value, dict):
            raise self.error(f"{what} must be a mapping (name: value, ...), got "
                             + _got(value), path)
        return value

    def sequence(self, value: Any, path: str, what: str) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.error(f"{what} must be a list, got {_got(value)}", path)
        return value

    def check_keys(self, mapping: dict, path: str, allowed, what: str,
                   required=()) -> None:
        for key in mapping:
            if key not in allowed:
                raise self.error(
                    f"unknown key {_show(key)} in {what}{_suggest(key, allowed)} "
                    f"(allowed: {', '.join(allowed)})", _join(path, key), key=True)
        missing = [k for k in required if mapping.get(k) is None]
        if missing:
            k = missing[0]
            if k in mapping:
                raise self.error(f"{what}: {k!r} has no value", _join(path, k), key=True)
            raise self.error(f"{what} is missing the required key {k!r}", path, key=True)

    def string(self, value: Any, path: str, what: str) -> str:
        if not isinstance(value, str):
            raise self.error(f"{what} must be a string, got {_got(value)} (quote it)", path)
        return value

    def number(self, value: Any, path: str, what: str, *, integer: bool = False,
               positive: bool = False, allow_inf: bool = False) -> float:
        if isinstance(value, bool) or value is None or \
                not isinstance(value, (int, float, str)):
            raise self.error(f"{what} must be a number, got {_got(value)}" +
                             ("; booleans are not numbers" if isinstance(value, bool)
                              else ""), path)
        if isinstance(value, str):
            expr = self.parse(parse_expression, value, path, {})
            try:
                number = float(sympy.N(expr))
            except (TypeError, ValueError):
                raise self.error(f"{what} must be a real number, got {value!r}",
                                 path) from None
        else:
            number = float(value)
        if math.isnan(number) or (math.isinf(number) and not allow_inf):
            raise self.error(f"{what} must be a finite number, got {_show(value)}", path)
        if positive and not number > 0:
            raise self.error(f"{what} must be positive, got {_show(value)}", path)
        if integer:
            if not float(number).is_integer():
                raise self.error(f"{what} must be an integer, got {_show(value)}", path)
            return int(number)
        return number

    # ------------------------------------------------------------------ expressions
    def parse(self, parser: Callable, value: Any, path: str,
              names: Mapping[str, sympy.Symbol], what: str = "an expression") -> Any:
        """Run an expression parser of :mod:`hybrid.expr` on a field's value."""
        if value is None:
            raise self.error(f"missing value: expected {what}", path, key=True)
        if isinstance(value, bool) and parser is not parse_condition:
            raise self.error(f"expected {what}, got the boolean {_show(value)}; "
                             "booleans are not numbers", path)
        if not isinstance(value, (str, int, float)):
            raise self.error(f"expected {what} (text or a number), got "
                             + _got(value), path)
        if isinstance(value, float) and not math.isfinite(value):
            raise self.error(f"expected {what}, got the non-finite number {value}", path)
        if isinstance(value, str) and not value.strip():
            raise self.error(f"expected {what}, got an empty string", path)
        try:
            return parser(value, names)
        except ExpressionError as exc:
            raise self.expression_error(exc, path) from None
        except ModelError as exc:
            raise ModelError(exc.message, self.doc.span(path), path) from None
        except RecursionError:
            raise self.error(f"{what} is nested too deeply", path) from None
        except HybridError as exc:
            raise self.error(str(exc), path) from None
        except Exception as exc:  # a bug or sympy failure must still not be a traceback
            raise self.error(f"cannot read {what} {value!r}: "
                             f"{type(exc).__name__}: {exc}", path) from None

    def restrict(self, value: Any, path: str, allowed: set[str], rule: str,
                 explain: Callable[[str], str | None] | None = None) -> None:
        """Refuse names of ``value`` outside ``allowed`` (``pi`` is always allowed)."""
        for name, column in _names_in(value):
            if name in allowed or name == "pi" or name in FUNCTION_NAMES:
                continue
            if name not in self.names:
                continue          # the expression parser has refused it already
            message = explain(name) if explain else None
            if message is None:
                message = f"{name!r} is {self.kind_of(name)}; {rule}"
            raise self.expression_error(
                ExpressionError(message, value, column, name), path)

    def kind_of(self, name: str) -> str:
        if name == "t":
            return "time"
        kind, path = self.kinds[name]
        return f"{self.KIND[kind]} (line {self.line_of(path)})"

    # ------------------------------------------------------------------ the sections
    def build(self) -> HybridAutomaton:
        top = self.doc.value
        if not isinstance(top, dict):
            raise ModelError("an automaton file must be a mapping with name, state, "
                             f"modes and initial, got {_yaml_type(top)}",
                             self.doc.root_span)
        self.check_keys(top, "", TOP_LEVEL_KEYS, "the automaton", REQUIRED_TOP_LEVEL)
        name = self.string(top["name"], "name", "name")
        if not name.strip():
            raise self.error("name must not be empty", "name")
        description = top.get("description")
        description = "" if description is None else \
            self.string(description, "description", "description")

        state = self.read_state(top["state"])
        parameters_raw = self.mapping(top.get("parameters"), "parameters", "parameters")
        registers_raw = self.mapping(top.get("registers"), "registers", "registers")
        lets_raw = self.mapping(top.get("let"), "let", "let")
        for kind, section, names in (("register", "registers", registers_raw),
                                     ("parameter", "parameters", parameters_raw),
                                     ("let", "let", lets_raw)):
            for item in names:
                self.declare(item, kind, _join(section, item))
        self.names = {n: symbol(n) for n in self.kinds}
        self.names["t"] = TIME

        parameters, values = self.read_parameters(parameters_raw)
        registers = tuple(registers_raw)
        register_defaults = tuple(
            self.number(v, f"registers.{r}", f"the default of register {r!r}")
            for r, v in registers_raw.items())
        lets = self.read_lets(lets_raw)
        modes = self.read_modes(top["modes"], state)
        mode_names = tuple(m.name for m in modes)
        transitions = self.read_transitions(top.get("transitions"), mode_names, state,
                                            registers, dict(zip((n for n, _ in parameters),
                                                               values)))
        self.check_sizes(parameters, values, lets, modes, transitions)
        initial = self.read_initial(top["initial"], mode_names, state, registers,
                                    register_defaults, lets)
        scenario = self.read_scenario(top.get("scenario"), state, parameters)
        if any(tr.nondeterministic for tr in transitions):
            # Runs differ by their switching signals even without distributions.
            scenario = replace(scenario, switching=True)
        plot = self.read_plot(top.get("plot"), state, parameters,
                              (*state, *registers, *(n for n, _ in lets)))
        simulation = self.read_simulation(top.get("simulation"))
        checks = self.mapping(top.get("checks"), "checks", "checks")

        return HybridAutomaton(
            name=name, state=state, modes=modes, transitions=transitions,
            initial=initial, description=description, parameters=parameters,
            parameter_values=values, registers=registers,
            register_defaults=register_defaults, lets=lets, scenario=scenario,
            checks=MappingProxyType(checks), plot=plot, simulation=simulation,
            source=self.source, spans=MappingProxyType(self.doc.spans()))

    def check_sizes(self, parameters, values, lets, modes, transitions) -> None:
        """Refuse expressions whose polynomial degree after substituting the lets is
        beyond :data:`hybrid.limits.MAX_DEGREE`.

        Estimated on the definitions (each let once), never by expanding: a chain of
        lets each using the previous one twice (``l2: l1*(l1 + 1)``, ...) doubles the
        degree and the size at every step.
        """
        estimator = _SizeEstimator({symbol(n) for n, _ in parameters},
                                   dict(zip((symbol(n) for n, _ in parameters), values)))
        for name, expr in lets:
            path = f"let.{name}"
            estimate = estimator.estimate(expr)
            self.refuse_size(estimate, path, f"let {name!r}")
            estimator.lets[symbol(name)] = estimate
        fields = []
        for mode in modes:
            base = f"modes.{mode.name}"
            fields += [(f"{base}.flow.{v}", e) for v, e in zip(self.doc.value["state"],
                                                               mode.flow)]
            fields += [(f"{base}.{k}", e) for k, e in (("invariant", mode.invariant),
                                                       ("lyapunov", mode.lyapunov))
                       if e is not None]
        for k, tr in enumerate(transitions):
            base = f"transitions.{k}"
            fields.append((f"{base}.when", tr.guard.function))
            if tr.provided is not None:
                fields.append((f"{base}.provided", tr.provided))
            fields += [(f"{base}.reset.{v}", e) for v, e in tr.reset]
        for path, expr in fields:
            self.refuse_size(estimator.estimate(expr), path, "this expression")

    def refuse_size(self, estimate: tuple[float, float], path: str, what: str) -> None:
        degree, size = estimate
        if degree > _limits.MAX_DEGREE:
            raise self.error(
                f"{what} has polynomial degree about {degree:.3g} once its lets are "
                f"substituted, more than the maximum {_limits.MAX_DEGREE:,} (estimated "
                "without expanding; docs/FORMAT.md, Limits): simplify the expression "
                "or the chain of lets", path)

    def declare(self, name: Any, kind: str, path: str) -> None:
        problem = _name_problem(name)
        if problem:
            raise self.error(problem, path, key=kind != "state")
        if name in self.kinds:
            other_kind, other_path = self.kinds[name]
            raise self.error(
                f"{name!r} is declared twice: as {self.KIND[other_kind]} (line "
                f"{self.line_of(other_path)}) and as {self.KIND[kind]} (line "
                f"{self.line_of(path)}); state variables, registers, parameters and "
                "lets must all have different names", path, key=kind != "state")
        self.kinds[name] = (kind, path)

    def read_state(self, value: Any) -> tuple[str, ...]:
        if isinstance(value, str):
            raise self.error(f"state must be a list of names such as [x, y], got the "
                             f"string {value!r}", "state")
        items = self.sequence(value, "state", "state")
        if not items:
            raise self.error("state must name at least one continuous variable", "state")
        for k, item in enumerate(items):
            self.declare(item, "state", f"state.{k}")
        return tuple(items)

    def read_parameters(self, raw: dict) -> tuple[tuple[tuple[str, sympy.Expr], ...],
                                                  tuple[float, ...]]:
        earlier: list[str] = []
        exprs: list[tuple[str, sympy.Expr]] = []
        values: dict[sympy.Symbol, sympy.Float] = {}
        for name, value in raw.items():
            path = f"parameters.{name}"
            expr = self.parse(parse_expression, value, path, self.names,
                              "a number or an expression of earlier parameters")
            rule = "a parameter may only use numbers and parameters defined before it"

            def explain(used: str, name=name) -> str | None:
                if used == name:
                    return f"parameter {name!r} uses itself; {rule}"
                if self.kinds.get(used, ("",))[0] == "parameter":
                    return (f"parameter {name!r} uses {used!r}, which is defined later "
                            f"(line {self.line_of('parameters.' + used)}); {rule}")
                return None
            self.restrict(value, path, set(earlier), rule, explain)
            try:
                number = float(sympy.N(expr.subs(values)))
            except (TypeError, ValueError):
                raise self.error(f"parameter {name!r} = {value!r} does not evaluate to "
                                 "a real number", path) from None
            if not math.isfinite(number):
                raise self.error(f"parameter {name!r} = {value!r} is not finite "
                                 f"({number})", path)
            values[symbol(name)] = sympy.Float(number)
            exprs.append((name, expr))
            earlier.append(name)
        params = tuple(exprs)
        return params, resolve_parameters(params)

    def read_lets(self, raw: dict) -> tuple[tuple[str, sympy.Expr], ...]:
        order = list(raw)
        uses: dict[str, list[tuple[str, int]]] = {}
        for name, value in raw.items():
            uses[name] = [(u, c) for u, c in _names_in(value) if u in raw]
        lets = []
        for index, (name, value) in enumerate(raw.items()):
            path = f"let.{name}"
            expr = self.parse(parse_expression, value, path, self.names)
            for used, column in uses[name]:
                if order.index(used) < index:
                    continue
                cycle = self._let_cycle(name, uses)
                if cycle:
                    message = ("lets form a cycle: " + " -> ".join(cycle) +
                               "; a let may only use state variables, registers, "
                               "parameters, t and lets defined before it")
                else:
                    message = (f"let {name!r} uses {used!r}, which is defined later "
                               f"(line {self.line_of('let.' + used)}); a let may only "
                               "use lets defined before it: move it up")
                raise self.expression_error(
                    ExpressionError(message, value, column, used), path)
            lets.append((name, expr))
        return tuple(lets)

    @staticmethod
    def _let_cycle(start: str, uses: dict[str, list[tuple[str, int]]]) -> list[str]:
        """A cycle of lets through ``start`` (``[start, ..., start]``) or []."""
        stack = [(start, [start])]
        seen = set()
        while stack:
            node, trail = stack.pop()
            for used, _ in reversed(uses.get(node, [])):
                if used == start:
                    return trail + [start]
                if used not in seen:
                    seen.add(used)
                    stack.append((used, trail + [used]))
        return []

    def read_modes(self, value: Any, state: tuple[str, ...]) -> tuple[Mode, ...]:
        raw = self.mapping(value, "modes", "modes", optional=False)
        if not raw:
            raise self.error("modes must define at least one mode", "modes", key=True)
        modes = []
        for name, body in raw.items():
            path = _join("modes", name)
            if not isinstance(name, str) or not _MODE_NAME.match(name):
                raise self.error(f"{_show(name)} is not a valid mode name: use letters, "
                                 "digits, '_' and '-', starting with a letter or '_'",
                                 path, key=True)
            if not isinstance(body, dict):
                raise self.error(f"mode {name!r} must be a mapping with at least "
                                 f"`flow:`, got {_got(body)}",
                                 path, key=True)
            self.check_keys(body, path, MODE_KEYS, f"mode {name!r}", ("flow",))
            flow = self.read_flow(body["flow"], f"{path}.flow", name, state)
            invariant = body.get("invariant")
            if invariant is not None:
                invariant = self.parse(parse_condition, invariant, f"{path}.invariant",
                                       self.names, "a condition")
            lyapunov = body.get("lyapunov")
            if lyapunov is not None:
                lyapunov = self.parse(parse_expression, lyapunov, f"{path}.lyapunov",
                                      self.names)
            modes.append(Mode(name, flow, invariant, lyapunov))
        return tuple(modes)

    def read_flow(self, value: Any, path: str, mode: str,
                  state: tuple[str, ...]) -> tuple[sympy.Expr, ...]:
        raw = self.mapping(value, path, f"the flow of mode {mode!r}", optional=False)
        for var in raw:
            if var in state:
                continue
            kind = self.kinds.get(var, ("",))[0] if isinstance(var, str) else ""
            if kind == "register":
                why = "it is a register; registers are constant along flows (set them " \
                      "in a transition's reset)"
            elif kind:
                why = f"it is {self.KIND[kind]}"
            else:
                why = "it is not a state variable" + _suggest(var, state)
            raise self.error(f"the flow of mode {mode!r} has {_show(var)}, but {why} "
                             f"(state: {', '.join(state)})", _join(path, var), key=True)
        missing = [v for v in state if v not in raw]
        if missing:
            raise self.error(f"the flow of mode {mode!r} is missing "
                             f"{', '.join(missing)}: every state variable needs its "
                             "derivative (write `x: 0` for a constant one)", path,
                             key=True)
        return tuple(self.parse(parse_expression, raw[v], _join(path, v), self.names)
                     for v in state)

    def read_transitions(self, value: Any, modes: tuple[str, ...],
                         state: tuple[str, ...], registers: tuple[str, ...],
                         parameters: Mapping | None = None) -> tuple[Transition, ...]:
        items = self.sequence(value, "transitions", "transitions")
        out: list[Transition] = []
        pair_count: dict[tuple[str, str], int] = {}
        named: dict[str, str] = {}
        for k, item in enumerate(items):
            path = f"transitions.{k}"
            if not isinstance(item, dict):
                raise self.error(f"a transition must be a mapping with from, to and "
                                 f"when (or switching), got {_got(item)}", path)
            self.check_keys(item, path, TRANSITION_KEYS, "a transition", ("from", "to"))
            random = "switching" in item
            if random and "when" in item:
                raise self.error(
                    "a transition has either `when` (it fires when the guard is crossed) "
                    "or `switching` (it may fire at random instants), not both: remove "
                    "`when`, and put a condition under which the switch may happen in "
                    "`provided:`", f"{path}.when", key=True)
            if not random and item.get("when") is None:
                if "when" in item:
                    raise self.error("a transition: 'when' has no value", f"{path}.when",
                                     key=True)
                raise self.error("a transition is missing the required key 'when' (the "
                                 "guard whose crossing fires it), or 'switching' for one "
                                 "that may fire at random instants", path, key=True)
            ends = []
            for end in ("from", "to"):
                mode = item[end]
                if mode not in modes:
                    raise self.error(f"{end}: there is no mode {_show(mode)}"
                                     f"{_suggest(mode, modes)} (modes: "
                                     f"{', '.join(modes)})", f"{path}.{end}")
                ends.append(mode)
            source, target = ends
            pair_count[(source, target)] = pair_count.get((source, target), 0) + 1
            name = item.get("name")
            if name is None:
                name = f"{source}->{target}#{pair_count[(source, target)]}"
            else:
                name = self.string(name, f"{path}.name", "a transition's name")
                if not name.strip():
                    raise self.error("a transition's name must not be empty",
                                     f"{path}.name")
            if name in named:
                raise self.error(f"two transitions are named {name!r} (lines "
                                 f"{self.line_of(named[name])} and "
                                 f"{self.line_of(path)}); give them different names",
                                 f"{path}.name" if "name" in item else path)
            named[name] = f"{path}.name" if "name" in item else path
            switching = None
            if random:
                switching = self.read_switching(item["switching"], f"{path}.switching",
                                                parameters or {})
                guard = NEVER
            else:
                guard = self.read_guard(item["when"], f"{path}.when",
                                        item.get("provided") is not None)
            provided = item.get("provided")
            if provided is not None:
                provided = self.parse(parse_condition, provided, f"{path}.provided",
                                      self.names, "a condition")
            reset = self.read_reset(item.get("reset"), f"{path}.reset", state, registers)
            out.append(Transition(name, source, target, guard, provided, reset,
                                  switching))
        return tuple(out)

    def read_switching(self, value: Any, path: str, parameters: Mapping) -> Switching:
        """``switching: {rate: R, dwell: D}`` of a transition: R > 0 [1/s], D >= 0 [s],
        numbers or expressions of parameters (checked at their values)."""
        if not isinstance(value, dict):
            raise self.error("switching must be a mapping {rate: R, dwell: D} (rate: "
                             "mean switches per second, dwell: minimum time in the "
                             "source mode [s]), got " + _got(value), path)
        self.check_keys(value, path, SWITCHING_KEYS, "switching", ("rate",))
        allowed = set(parameters)
        values = {symbol(n): sympy.Float(v) for n, v in parameters.items()}
        exprs = {}
        for key, default, low, what in (
                ("rate", None, "> 0", "mean switches per second after the dwell time"),
                ("dwell", 0, ">= 0", "minimum time in the source mode [s]")):
            item = value.get(key, default)
            field_path = _join(path, key)
            if item is None:
                item = default if default is not None else item
            expr = self.parse(parse_expression, item, field_path, self.names,
                              f"a number {low} ({what})")
            self.restrict(item, field_path, allowed,
                          f"switching.{key} may only use numbers and parameters")
            try:
                number = float(sympy.N(expr.xreplace(values)))
            except (TypeError, ValueError):
                number = math.nan
            ok = math.isfinite(number) and (number > 0 if key == "rate" else number >= 0)
            if not ok:
                shown = _show(item) if not isinstance(item, str) or \
                    str(number) == item else f"{item!r} = {number:g}"
                raise self.error(f"switching.{key} must be a finite number {low} "
                                 f"({what}), got {shown}", field_path)
            exprs[key] = expr
        text = ", ".join(f"{k}: {value[k]}" for k in SWITCHING_KEYS if k in value)
        return Switching(rate=exprs["rate"], dwell=exprs["dwell"], text=text)

    def read_guard(self, value: Any, path: str, has_provided: bool) -> Guard:
        if not isinstance(value, str):
            raise self.error(f"when must be one comparison such as `h <= 0`, got "
                             + _got(value), path)
        text = value.strip()
        try:
            tree = ast.parse(text, mode="eval").body
        except (SyntaxError, ValueError, RecursionError):
            tree = None
        def segment(node: ast.AST) -> str:
            return ast.get_source_segment(text, node) or "..."

        def split_advice(first: str, others: list[str]) -> str:
            more = " and ".join(others)
            if has_provided:
                return (f"write `when: {first}` and add `{more}` to `provided:` (joined "
                        "with `and`)")
            return f"write `when: {first}` and `provided: {more}`"

        if isinstance(tree, ast.BoolOp) and isinstance(tree.op, ast.And):
            parts = [segment(v) for v in tree.values]
            raise self.error(
                f"when must be exactly one comparison (the crossing that fires the "
                f"transition), but {value!r} joins {len(parts)} conditions with `and`; "
                f"put the rest in `provided:` (checked at the crossing): "
                f"{split_advice(parts[0], parts[1:])}", path)
        if isinstance(tree, ast.BoolOp):
            raise self.error(f"when must be exactly one comparison, but {value!r} uses "
                             "`or`: write one transition per comparison", path)
        if isinstance(tree, ast.UnaryOp) and isinstance(tree.op, ast.Not):
            raise self.error(f"when must be exactly one comparison, but {value!r} uses "
                             "`not`: write the opposite comparison (e.g. `x >= 1` for "
                             "`not x < 1`)", path)
        if isinstance(tree, ast.Compare) and len(tree.ops) > 1 and any(
                isinstance(op, (ast.Eq, ast.NotEq)) for op in tree.ops):
            raise self.error(
                f"when must be exactly one comparison, but {value!r} chains "
                f"{len(tree.ops)}; `==` may only be the whole `when` (a surface "
                "crossed in either direction, e.g. `when: x == 1`) and `!=` is not "
                "allowed", path)
        if isinstance(tree, ast.Compare) and len(tree.ops) > 1:
            operands = [tree.left, *tree.comparators]
            symbols = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}
            parts = [f"{segment(a)} {symbols.get(type(op), '?')} {segment(b)}"
                     for a, op, b in zip(operands, tree.ops, operands[1:])]
            raise self.error(
                f"when must be exactly one comparison (the crossing that fires the "
                f"transition), but {value!r} chains {len(parts)}; keep the crossing in "
                f"`when` and put the rest in `provided:`, e.g. "
                f"{split_advice(parts[-1], parts[:-1])}", path)
        guard = self.parse(parse_guard, value, path, self.names,
                           "one comparison such as `h <= 0`")
        if not guard.text:
            guard = replace(guard, text=value)
        return guard

    def read_reset(self, value: Any, path: str, state: tuple[str, ...],
                   registers: tuple[str, ...]) -> tuple[tuple[str, sympy.Expr], ...]:
        raw = self.mapping(value, path, "reset")
        targets = (*state, *registers)
        for var in raw:
            if var in targets:
                continue
            kind = self.kinds.get(var, ("",))[0] if isinstance(var, str) else ""
            why = f"it is {self.KIND[kind]}" if kind else \
                "there is no such variable" + _suggest(var, targets)
            raise self.error(f"reset of {_show(var)}: {why}; a reset may only set state "
                             "variables and registers", _join(path, var), key=True)
        return tuple((var, self.parse(parse_expression, raw[var], _join(path, var),
                                      self.names))
                     for var in targets if var in raw)

    def read_initial(self, value: Any, modes: tuple[str, ...], state: tuple[str, ...],
                     registers: tuple[str, ...], defaults: tuple[float, ...],
                     lets: tuple[tuple[str, sympy.Expr], ...]) -> Initial:
        raw = self.mapping(value, "initial", "initial", optional=False)
        self.check_keys(raw, "initial", INITIAL_KEYS, "initial", ("mode", "state"))
        mode = raw["mode"]
        if mode not in modes:
            raise self.error(f"there is no mode {_show(mode)}{_suggest(mode, modes)} "
                             f"(modes: {', '.join(modes)})", "initial.mode")
        params = {n for n, (k, _) in self.kinds.items() if k == "parameter"}

        given = self.mapping(raw["state"], "initial.state", "initial.state",
                             optional=False)
        for var in given:
            if var not in state:
                kind = self.kinds.get(var, ("",))[0] if isinstance(var, str) else ""
                why = ("it is a register: give it under initial.registers"
                       if kind == "register" else
                       f"it is {self.KIND[kind]}" if kind else
                       "it is not a state variable" + _suggest(var, state))
                raise self.error(f"initial.state has {_show(var)}, but {why}",
                                 f"initial.state.{var}", key=True)
        missing = [v for v in state if v not in given]
        if missing:
            raise self.error(f"initial.state is missing {', '.join(missing)}: give "
                             "every state variable an initial value", "initial.state",
                             key=True)
        init_state = []
        for var in state:
            path = f"initial.state.{var}"
            init_state.append(self.parse(parse_expression, given[var], path, self.names))
            self.restrict(given[var], path, params,
                          "initial values may only use numbers and parameters")

        given_regs = self.mapping(raw.get("registers"), "initial.registers",
                                  "initial.registers")
        for reg in given_regs:
            if reg not in registers:
                raise self.error(f"initial.registers has {_show(reg)}, which is not a "
                                 f"register{_suggest(reg, registers)}",
                                 f"initial.registers.{reg}", key=True)
        # lets that depend on registers (directly or through other lets)
        register_lets: set[str] = set()
        for name, _ in lets:
            used = {u for u, _ in _names_in(self.doc.value["let"][name])}
            if used & set(registers) or used & register_lets:
                register_lets.add(name)
        allowed = params | set(state) | {n for n, _ in lets} | {"t"}
        init_regs = []
        for reg, default in zip(registers, defaults):
            path = f"initial.registers.{reg}"
            if reg not in given_regs:
                init_regs.append(_number_expr(default))
                continue
            value_ = given_regs[reg]
            init_regs.append(self.parse(parse_expression, value_, path, self.names))

            def explain(used: str) -> str | None:
                if used in register_lets:
                    return (f"let {used!r} depends on a register; initial registers may "
                            "use parameters, the initial state, t and lets that do not "
                            "depend on registers")
                return None
            self.restrict(value_, path, allowed - register_lets,
                          "initial registers may use parameters, the initial state, t "
                          "and lets", explain)
        return Initial(mode, tuple(init_state), tuple(init_regs))

    def read_scenario(self, value: Any, state: tuple[str, ...],
                      parameters: tuple[tuple[str, sympy.Expr], ...]) -> Scenario:
        raw = self.mapping(value, "scenario", "scenario")
        self.check_keys(raw, "scenario", SCENARIO_KEYS, "scenario")
        param_names = tuple(n for n, _ in parameters)
        out = {}
        for section, known, what in (("state", state, "state variable"),
                                     ("parameters", param_names, "parameter")):
            path = f"scenario.{section}"
            given = self.mapping(raw.get(section), path, path)
            for var in given:
                if var not in known:
                    kind = self.kinds.get(var, ("",))[0] if isinstance(var, str) else ""
                    why = f"it is {self.KIND[kind]}" if kind else \
                        f"there is no {what} {_show(var)}{_suggest(var, known)}"
                    raise self.error(f"{path} may only give a distribution per {what}; "
                                     f"{_show(var)}: {why}", _join(path, var), key=True)
            dists: list[tuple[str, Distribution]] = []
            for var in given:                  # file order: the order of the draws
                item_path = _join(path, var)
                dist = self.parse(parse_distribution, given[var], item_path, self.names,
                                  "a distribution such as uniform(a, b), normal(mu, "
                                  "sigma), choice(a, b, ...) or a number")
                self.restrict(given[var], item_path, set(param_names),
                              "distributions may only use numbers and parameters")
                dists.append((var, dist))
            out[section] = tuple(dists)
        return Scenario(state=out["state"], parameters=out["parameters"])

    def read_plot(self, value: Any, state: tuple[str, ...],
                  parameters: tuple[tuple[str, sympy.Expr], ...],
                  drawable: tuple[str, ...] = ()) -> PlotSpec:
        raw = self.mapping(value, "plot", "plot")
        self.check_keys(raw, "plot", PLOT_KEYS, "plot")
        xy = None
        if raw.get("xy") is not None:
            items = raw["xy"]
            if not isinstance(items, list) or len(items) != 2:
                raise self.error("plot.xy must be a list of two state variables, e.g. "
                                 f"[x, y], got {_show(items)}", "plot.xy")
            for k, var in enumerate(items):
                if var not in state:
                    raise self.error(f"plot.xy: {_show(var)} is not a state variable"
                                     f"{_suggest(var, state)}", f"plot.xy.{k}")
            xy = (items[0], items[1])
        params = {n for n, _ in parameters}
        circles = []
        for k, item in enumerate(self.sequence(raw.get("circles"), "plot.circles",
                                               "plot.circles")):
            path = f"plot.circles.{k}"
            if not isinstance(item, dict):
                raise self.error(f"a circle must be a mapping {{x, y, r, label}}, got "
                                 + _got(item), path)
            self.check_keys(item, path, CIRCLE_KEYS, "a circle", ("x", "y", "r"))
            coords = []
            for key in ("x", "y", "r"):
                coords.append(self.parse(parse_expression, item[key], f"{path}.{key}",
                                         self.names))
                self.restrict(item[key], f"{path}.{key}", params,
                              "plot circles may only use numbers and parameters")
            label = item.get("label")
            label = "" if label is None else self.string(label, f"{path}.label",
                                                         "a circle's label")
            circles.append(Circle(*coords, label=label))
        from .plot.layout import read_groups, read_log
        drawable = drawable or state
        return PlotSpec(xy=xy, circles=tuple(circles),
                        groups=read_groups(raw.get("groups"), drawable, self.error),
                        log=read_log(raw.get("log"), drawable, self.error))

    def read_simulation(self, value: Any) -> SimulationSettings:
        raw = self.mapping(value, "simulation", "simulation")
        self.check_keys(raw, "simulation", SIMULATION_KEYS, "simulation")
        settings = {}
        for key, item in raw.items():
            if item is None:
                continue
            if key == "method":
                method = self.string(item, "simulation.method", "simulation.method")
                if method not in METHODS:
                    raise self.error(
                        f"simulation.method={method!r} is not a method"
                        f"{_suggest(method, METHODS)}; expected one of "
                        f"{', '.join(METHODS)}", "simulation.method")
                settings[key] = method
                continue
            if key == "backend":
                name = self.string(item, "simulation.backend", "simulation.backend")
                if name not in SIMULATION_BACKENDS:
                    raise self.error(
                        f"simulation.backend={name!r} is not a backend"
                        f"{_suggest(name, SIMULATION_BACKENDS)}; expected one of "
                        f"{', '.join(SIMULATION_BACKENDS)}", "simulation.backend")
                settings[key] = name
                continue
            settings[key] = self.number(
                item, f"simulation.{key}", f"simulation.{key}", positive=True,
                integer=key in ("max_jumps", "max_jumps_per_instant"),
                allow_inf=key == "max_step")
            maximum = self.SIMULATION_MAXIMA.get(key)
            if maximum is not None and settings[key] > maximum:
                raise self.error(
                    f"simulation.{key} = {_show(item)} is more than the maximum "
                    f"{maximum:,} ({self.SIMULATION_MAXIMA_WHY[key]}; see "
                    f"docs/FORMAT.md, Limits)", f"simulation.{key}")
        result = SimulationSettings(**settings)
        steps = result.horizon / result.max_step
        if steps > _limits.MAX_RUN_STEPS:
            which = "simulation.max_step" if "max_step" in settings else \
                "simulation.horizon"
            raise self.error(
                f"simulation.max_step = {result.max_step:g} s would take "
                f"horizon / max_step = {steps:.3g} steps to reach the horizon "
                f"{result.horizon:g} s, more than the {_limits.MAX_RUN_STEPS:,} steps a "
                f"run may take; expected max_step >= horizon / "
                f"{_limits.MAX_RUN_STEPS:,} = "
                f"{result.horizon / _limits.MAX_RUN_STEPS:.3g} s (docs/FORMAT.md, "
                "Limits)", which)
        return result


def _number_expr(value: float) -> sympy.Expr:
    return sympy.Integer(int(value)) if float(value).is_integer() else sympy.Float(value)


# --------------------------------------------------------------------------- public API

def loads(text: str, source: str = "<string>",
          overrides: Mapping[str, float] | None = None) -> HybridAutomaton:
    """Read an automaton from YAML ``text``.

    Parameters
    ----------
    text : str
        The YAML text of the file (docs/FORMAT.md).
    source : str
        The file name used in error messages and ``HybridAutomaton.source``.
    overrides : mapping of parameter name to number, optional
        Parameter values that replace the file's (the command line's ``--set``);
        derived parameters follow, as with :meth:`HybridAutomaton.with_parameters`.

    Raises
    ------
    ModelError
        For anything that does not follow the format, with file:line:col and field.
    """
    if isinstance(text, (bytes, bytearray)):
        text = _decode(bytes(text), source)
    if not isinstance(text, str):
        raise ModelError(f"expected YAML text, got {type(text).__name__}",
                         SourceSpan(source))
    automaton = _Builder(_read_yaml(text, source)).build()
    if overrides:
        automaton = _apply_overrides(automaton, overrides)
    return automaton


def load(path: str | os.PathLike,
         overrides: Mapping[str, float] | None = None) -> HybridAutomaton:
    """Read the automaton file at ``path`` (see :func:`loads`)."""
    source = os.fspath(path)
    if isinstance(source, bytes):
        source = os.fsdecode(source)
    try:
        with open(source, "rb") as handle:
            data = handle.read()
    except FileNotFoundError:
        raise ModelError("file not found", SourceSpan(source)) from None
    except IsADirectoryError:
        raise ModelError("is a directory, not an automaton file",
                         SourceSpan(source)) from None
    except OSError as exc:
        raise ModelError(f"cannot read the file: {exc.strerror or exc}",
                         SourceSpan(source)) from None
    return loads(_decode(data, source), source, overrides)


def _decode(data: bytes, source: str) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ModelError(f"the file is not UTF-8 text (byte 0x{data[exc.start]:02x} "
                         "cannot be decoded); save it as UTF-8",
                         SourceSpan(source, line, column)) from None


def _apply_overrides(automaton: HybridAutomaton,
                     overrides: Mapping[str, float]) -> HybridAutomaton:
    numbers = {}
    for name, value in overrides.items():
        try:
            if isinstance(value, bool):
                raise TypeError
            number = float(value)
        except (TypeError, ValueError):
            raise ModelError(f"--set {name}={value!r}: expected a number",
                             SourceSpan(automaton.source), "--set") from None
        if not math.isfinite(number):
            raise ModelError(f"--set {name}={value!r}: expected a finite number",
                             SourceSpan(automaton.source), "--set")
        numbers[name] = number
    try:
        result = automaton.with_parameters(numbers)
    except (TypeError, ValueError, ZeroDivisionError) as exc:
        raise ModelError(f"with --set {numbers}, a derived parameter does not evaluate "
                         f"to a real number ({exc})", SourceSpan(automaton.source),
                         "--set") from None
    for name, number in zip(result.parameter_names, result.parameter_values):
        if not math.isfinite(number):
            raise ModelError(f"with --set {numbers}, parameter {name!r} is not finite "
                             f"({number})", automaton.span(f"parameters.{name}"), "--set")
    _check_switching_values(result, f"with --set {numbers}")
    return result


def _check_switching_values(automaton: HybridAutomaton, context: str) -> None:
    """Refuse a switching rate <= 0 or a dwell < 0 at the parameters' values."""
    values = {symbol(n): sympy.Float(v) for n, v in automaton.parameter_dict.items()}
    for k, tr in enumerate(automaton.transitions):
        if tr.switching is None:
            continue
        for key, expr, need in (("rate", tr.switching.rate, "> 0"),
                                ("dwell", tr.switching.dwell, ">= 0")):
            try:
                number = float(sympy.N(expr.xreplace(values)))
            except (TypeError, ValueError):
                number = math.nan
            if math.isfinite(number) and (number > 0 if key == "rate" else number >= 0):
                continue
            path = f"transitions.{k}.switching.{key}"
            raise ModelError(f"{context}, switching.{key} of transition {tr.name} is "
                             f"{number:g}: expected a finite number {need}",
                             automaton.span(path), path)


# --------------------------------------------------------------------------- from Python

def from_dict(mapping: Mapping[str, Any], source: str = "<dict>",
              overrides: Mapping[str, float] | None = None) -> HybridAutomaton:
    """Build an automaton from a Python mapping laid out as a file (docs/FORMAT.md).

    The mapping goes through the same checks as a file's YAML value, so the messages
    are those of :func:`loads`; they name ``source`` and the field (a mapping has no
    lines).  Tuples are read as lists, numpy numbers as numbers.

    Raises
    ------
    ModelError
        For anything that does not follow the format, or a value that no YAML file
        could hold (e.g. a set, or a key that is a list).
    """
    doc = _Document("", source)
    doc.root_span = SourceSpan(source)       # no line 1: there is no text
    doc.value = _plain_value(mapping, "", source, frozenset())
    automaton = _Builder(doc).build()
    if overrides:
        automaton = _apply_overrides(automaton, overrides)
    return automaton


def _plain_value(value: Any, path: str, source: str, active: frozenset) -> Any:
    """``value`` as the YAML layer gives it: dict, list, str, int, float, bool, None."""
    if value is None or isinstance(value, (str, bool, int, float)):
        return value
    if isinstance(value, (Mapping, list, tuple)):
        if id(value) in active:
            raise ModelError("the value contains itself (recursive structures are not "
                             "allowed)", SourceSpan(source), path)
        active = active | {id(value)}
        if isinstance(value, Mapping):
            out = {}
            for key, item in value.items():
                if not (key is None or isinstance(key, (str, bool, int, float))):
                    raise ModelError(f"a key must be a name or a number, got "
                                     f"{type(key).__name__} {key!r}", SourceSpan(source),
                                     path)
                out[key] = _plain_value(item, _join(path, key), source, active)
            return out
        return [_plain_value(item, _join(path, k), source, active)
                for k, item in enumerate(value)]
    item = getattr(value, "item", None)
    if callable(item) and getattr(value, "shape", None) == ():    # a numpy scalar
        plain = item()
        if isinstance(plain, (bool, int, float)):
            return plain
    raise ModelError(f"expected a text, a number, a boolean, a list or a mapping, got "
                     f"{type(value).__name__} {value!r}", SourceSpan(source), path)


__all__ += ["from_dict"]
