"""The Lyapunov analyzer: V-dot per mode, sound proofs or real counterexamples, LaSalle.

For every checked mode q with a candidate V_q (from the file, from the check's error
coordinates, or synthesized), :func:`check_lyapunov` computes V-dot = grad V . f with
sympy (lets expanded, registers and parameters replaced by their values), simplifies it
and decides, on the mode's domain box around the declared equilibrium,

* whether V is positive definite (V(x*) = 0, V > 0 elsewhere);
* whether V-dot is negative definite (V-dot < 0 away from the equilibrium) or negative
  semidefinite (V-dot <= 0), and for the latter whether LaSalle's largest invariant
  set in {V-dot = 0} is the equilibrium.

Methods, cheapest first, each result re-checked before it counts:

1. ``sign``: symbolic sign analysis of the terms (negated squares, x*tanh(k x), factors of
   known sign on the domain by interval arithmetic) and of their common zero set;
2. ``quadratic``: an exact quadratic-form (LMI) test in rational arithmetic;
3. ``falsify``: sampling plus local optimisation for a violating point; a point only
   counts after re-evaluation with mpmath at :data:`CONFIRM_DPS` digits;
4. ``sos``: a sum-of-squares certificate (cvxpy + Clarabel) for polynomial and
   trigonometric-polynomial V-dot, rounded to rationals and re-verified exactly;
5. ``interval``: rigorous branch-and-bound with outward rounding
   (:mod:`verify.interval`), a small box around the equilibrium closed by the interval
   Hessian being negative definite there (Rohn's test).

Verdicts are ``proved`` only with a re-checked certificate, ``falsified`` only with a
re-evaluated counterexample, and ``unknown`` otherwise (with what was tried).

The check options (``checks.lyapunov`` in the file) are documented in docs/lyapunov.md.
"""
from __future__ import annotations

__all__ = [
    "DEFAULT_HALF_WIDTH", "DEFAULT_SECONDS", "DEFAULT_MAX_BOXES", "DEFAULT_SAMPLES",
    "CONFIRM_DPS", "METHODS", "CoordinateSpec", "LyapunovOptions", "LyapunovResult",
    "ModeProblem", "lyapunov_options", "check_lyapunov", "build_problem",
    "lie_derivative", "evaluate_exact",
]

import difflib
import itertools
import math
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any, Mapping, Sequence

import mpmath
import numpy as np
import sympy

from hybrid.errors import ExpressionError, ModelError
from hybrid.model import HybridAutomaton, symbol

from . import interval as iv
from . import synthesis as syn

# --------------------------------------------------------------------------- tuning
#: Half width of the default domain box around the equilibrium (per variable).
DEFAULT_HALF_WIDTH = 1.0
#: Time budget per mode (seconds) for the interval branch-and-bound.
DEFAULT_SECONDS = 1.0
#: Largest number of boxes one branch-and-bound examines.
DEFAULT_MAX_BOXES = 40_000
#: Sample points of the falsification search.
DEFAULT_SAMPLES = 2000
#: Local optimisations started from the best samples.
LOCAL_SEARCHES = 6
#: States sampled to check an error-coordinate inverse.
INVERSE_SAMPLES = 16
#: Largest psi(phi(x)) - x (nodes) handed to sympy's simplify.
INVERSE_SIMPLIFY_MAX_OPS = 300
#: Steps of the local pattern search from each of those samples.
LOCAL_ITERATIONS = 60
#: Digits of the mpmath precision ladder that makes a value's sign certain.
CERTAIN_DPS = (30, 60, 120, 240, 480, 960, 1920)
#: Relative agreement of two consecutive precisions for a value to be certain.
CERTAIN_RTOL = 1e-12
#: Digits of the mpmath re-evaluation of a counterexample.
CONFIRM_DPS = 50
#: Boxes evaluated per vectorised branch-and-bound step.
BATCH = 2048
#: Relative sizes tried for the box around the equilibrium closed by the Hessian.
LOCAL_RADII = (0.5, 0.25, 0.1, 0.03, 0.01, 3e-3, 1e-3, 1e-4)
#: Most combinations of zero conditions examined by the sign analysis / LaSalle.
MAX_PIECES = 256
#: Largest expression (sympy count_ops) handed to sympy's trigonometric simplifier.
FU_MAX_OPS = 80
#: Most trigonometric function applications in an expression handed to it.
FU_MAX_TRIG = 8
#: Largest argument (count_ops) of those trigonometric functions.
FU_MAX_ARG_OPS = 3
#: Largest expression put into rational normal form (nodes).
NORMAL_FORM_MAX_OPS = 4000
#: Largest V-dot (nodes) also simplified with parameter names for display.
DISPLAY_MAX_OPS = 400
#: Largest expression expanded as a candidate simplification (nodes).
EXPAND_MAX_OPS = 1500
#: Longest V-dot shown in the one-line summary (the JSON has it whole).
SUMMARY_VDOT_CHARS = 120
#: Largest parameter expression (nodes) kept exact (larger ones: their float's decimal).
EXACT_PARAMETER_MAX_OPS = 40
#: Largest V or flow component (nodes as a tree, lets expanded) the analyzer takes on.
MAX_TREE_NODES = 20_000
#: Largest polynomial degree of V or a flow component the analyzer takes on.
MAX_DEGREE = 400
#: Relative margin (in half-turns) by which a wrap argument must stay off its jumps
#: for wrap to count as smooth on a box.
WRAP_MARGIN = 1e-9
#: The methods, in the order they are tried.
METHODS = ("sign", "quadratic", "falsify", "sos", "interval")
SYNTHESIZE = ("off", "auto", "quadratic", "sos")
SWITCHED = ("none", "common", "multiple")

_OPTION_KEYS = ("modes", "domain", "domains", "equilibrium", "equilibria", "free",
                "coordinates", "methods", "synthesize", "switched", "seconds",
                "max_boxes", "samples", "seed")
_COORD_KEYS = ("error", "inverse", "lyapunov", "equilibrium", "domain", "free")

T = symbol("t")


# =========================================================================== options

@dataclass(frozen=True)
class CoordinateSpec:
    """Error coordinates of one mode (``checks.lyapunov.coordinates.<mode>``).

    ``error``: z_i = phi_i(x) (name, expression of the state, registers, parameters,
    lets, t); ``inverse``: x_j = psi_j(z, kept state) for the state variables that the
    error dynamics need; ``lyapunov``: V in the error coordinates (default: the mode's
    V rewritten); ``equilibrium``, ``domain``, ``free`` as for the check, in the error
    coordinates.
    """

    error: tuple[tuple[str, sympy.Expr], ...]
    inverse: tuple[tuple[str, sympy.Expr], ...] = ()
    lyapunov: sympy.Expr | None = None
    equilibrium: tuple[tuple[str, sympy.Expr], ...] = ()
    domain: tuple[tuple[str, tuple[float, float]], ...] = ()
    free: tuple[str, ...] = ()


@dataclass(frozen=True)
class LyapunovOptions:
    """The parsed ``checks.lyapunov`` options (see docs/lyapunov.md)."""

    modes: tuple[str, ...] | None = None
    domain: tuple[tuple[str, tuple[float, float]], ...] = ()
    domains: tuple[tuple[str, tuple[tuple[str, tuple[float, float]], ...]], ...] = ()
    equilibrium: tuple[tuple[str, sympy.Expr], ...] = ()
    equilibria: tuple[tuple[str, tuple[tuple[str, sympy.Expr], ...]], ...] = ()
    free: tuple[str, ...] = ()
    frees: tuple[tuple[str, tuple[str, ...]], ...] = ()
    coordinates: tuple[tuple[str, CoordinateSpec], ...] = ()
    methods: tuple[str, ...] = METHODS
    synthesize: str = "off"
    switched: str = "none"
    seconds: float = DEFAULT_SECONDS
    max_boxes: int = DEFAULT_MAX_BOXES
    samples: int = DEFAULT_SAMPLES
    seed: int = 0

    def coordinates_for(self, mode: str) -> CoordinateSpec | None:
        return dict(self.coordinates).get(mode)

    def domain_for(self, mode: str) -> dict[str, tuple[float, float]]:
        """Global domain, then the per-mode ``domains`` entry, then the coordinates'."""
        box = dict(self.domain)
        box.update(dict(dict(self.domains).get(mode, ())))
        spec = self.coordinates_for(mode)
        if spec is not None:
            box.update(dict(spec.domain))
        return box

    def equilibrium_for(self, mode: str) -> dict[str, sympy.Expr]:
        eq = dict(self.equilibrium)
        eq.update(dict(dict(self.equilibria).get(mode, ())))
        spec = self.coordinates_for(mode)
        if spec is not None:
            eq.update(dict(spec.equilibrium))
        return eq

    def free_for(self, mode: str) -> set[str]:
        spec = self.coordinates_for(mode)
        return set(self.free) | set(dict(self.frees).get(mode, ())) | \
            (set(spec.free) if spec is not None else set())


def _err(automaton: HybridAutomaton, path: str, message: str) -> ModelError:
    full = "checks.lyapunov" + (f".{path}" if path else "")
    return ModelError(message, automaton.span(full), full)


def _suggest(word: str, options: Sequence[str]) -> str:
    hint = difflib.get_close_matches(str(word), list(options), n=1)
    return f"; did you mean {hint[0]!r}?" if hint else ""


def _check_keys(automaton, raw: Mapping, allowed: Sequence[str], path: str) -> None:
    for key in raw:
        if key not in allowed:
            where = f"{path}.{key}" if path else str(key)
            raise _err(automaton, where, f"unknown key {key!r}{_suggest(key, allowed)} "
                       f"(allowed: {', '.join(allowed)})")


def _parse_expr(automaton, value, path: str, names: Mapping[str, sympy.Symbol]):
    if isinstance(value, bool):
        raise _err(automaton, path, f"expected a number or an expression, got {value!r}")
    if isinstance(value, sympy.Basic):
        return value
    if isinstance(value, (int, float)):
        return sympy.Rational(repr(value)) if isinstance(value, float) and math.isfinite(value) \
            else sympy.Integer(value) if isinstance(value, int) else None
    if isinstance(value, str):
        from hybrid.expr import parse_expression
        try:
            return parse_expression(value, names)
        except ExpressionError as exc:
            raise _err(automaton, path, str(exc)) from None
    raise _err(automaton, path, f"expected a number or an expression, got "
               f"{type(value).__name__}")


def _parameter_names(automaton) -> dict[str, sympy.Symbol]:
    return {n: symbol(n) for n in automaton.parameter_names}


def _value(automaton, value, path: str) -> sympy.Expr:
    """A number (or expression of parameters) evaluated exactly-ish to a sympy number."""
    expr = _parse_expr(automaton, value, path, _parameter_names(automaton))
    expr = _substitute_values(automaton, expr)
    if expr is None or not expr.is_number or not expr.is_real:
        raise _err(automaton, path, f"expected a real number or an expression of "
                   f"parameters, got {value!r}")
    return expr


def _parse_box(automaton, raw, path: str, names: set[str]) -> tuple:
    if not isinstance(raw, Mapping):
        raise _err(automaton, path, "expected a mapping NAME: [low, high]")
    out = []
    for name, bounds in raw.items():
        sub = f"{path}.{name}"
        if name not in names:
            raise _err(automaton, sub, f"{name!r} is not a state variable, register, "
                       f"error coordinate or t{_suggest(name, sorted(names))}")
        if not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
            raise _err(automaton, sub, f"expected [low, high], got {bounds!r}")
        lo = float(_value(automaton, bounds[0], sub))
        hi = float(_value(automaton, bounds[1], sub))
        if not (lo <= hi) or not (math.isfinite(lo) and math.isfinite(hi)):
            raise _err(automaton, sub, f"expected finite low <= high, got [{lo}, {hi}]")
        out.append((str(name), (lo, hi)))
    return tuple(out)


def _parse_point(automaton, raw, path: str, names: set[str]) -> tuple:
    if not isinstance(raw, Mapping):
        raise _err(automaton, path, "expected a mapping NAME: value")
    out = []
    for name, v in raw.items():
        if name not in names:
            raise _err(automaton, f"{path}.{name}", f"{name!r} is not a state variable or "
                       f"error coordinate{_suggest(name, sorted(names))}")
        out.append((str(name), _value(automaton, v, f"{path}.{name}")))
    return tuple(out)


def _parse_names(automaton, raw, path: str, names: set[str]) -> tuple[str, ...]:
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, (list, tuple)):
        raise _err(automaton, path, f"expected a list of names, got {raw!r}")
    for n in raw:
        if n not in names:
            raise _err(automaton, path, f"{n!r} is not a known variable"
                       f"{_suggest(n, sorted(names))}")
    return tuple(str(n) for n in raw)


def _parse_coordinates(automaton, raw, path: str) -> tuple:
    if not isinstance(raw, Mapping):
        raise _err(automaton, path, "expected a mapping MODE: {error: ..., inverse: ...}")
    taken = set(automaton.state) | set(automaton.registers) | \
        set(automaton.parameter_names) | {"t", "pi"}
    out = []
    for mode, spec in raw.items():
        sub = f"{path}.{mode}"
        if mode not in automaton.mode_names:
            raise _err(automaton, sub, f"no mode named {mode!r}"
                       f"{_suggest(mode, automaton.mode_names)}")
        if not isinstance(spec, Mapping):
            raise _err(automaton, sub, "expected a mapping with keys error, inverse, ...")
        _check_keys(automaton, spec, _COORD_KEYS, sub)
        if "error" not in spec or not isinstance(spec["error"], Mapping) or not spec["error"]:
            raise _err(automaton, f"{sub}.error", "expected a mapping NAME: expression "
                       "of the state (the error coordinates)")
        znames = []
        for z in spec["error"]:
            if not isinstance(z, str) or not z.isidentifier():
                raise _err(automaton, f"{sub}.error", f"{z!r} is not a name")
            if z in taken:
                raise _err(automaton, f"{sub}.error.{z}", f"{z!r} is already a state "
                           "variable, register or parameter; error coordinates need new "
                           "names (a let's name is fine)")
            znames.append(z)
        names = dict(automaton.symbols)
        error = tuple((z, _parse_expr(automaton, e, f"{sub}.error.{z}", names))
                      for z, e in spec["error"].items())
        znames_set = set(znames)
        with_z = dict(names)
        with_z.update({z: symbol(z) for z in znames})
        inverse = ()
        if "inverse" in spec:
            inv = spec["inverse"]
            if not isinstance(inv, Mapping):
                raise _err(automaton, f"{sub}.inverse", "expected a mapping STATE: "
                           "expression of the error coordinates")
            for x in inv:
                if x not in automaton.state:
                    raise _err(automaton, f"{sub}.inverse.{x}", f"{x!r} is not a state "
                               f"variable{_suggest(x, automaton.state)}")
            inverse = tuple((x, _parse_expr(automaton, e, f"{sub}.inverse.{x}", with_z))
                            for x, e in inv.items())
        lyap = None
        if "lyapunov" in spec:
            lyap = _parse_expr(automaton, spec["lyapunov"], f"{sub}.lyapunov", with_z)
        pointnames = znames_set | set(automaton.state)
        boxnames = pointnames | set(automaton.registers) | {"t"}
        eq = _parse_point(automaton, spec.get("equilibrium", {}), f"{sub}.equilibrium",
                          pointnames)
        dom = _parse_box(automaton, spec.get("domain", {}), f"{sub}.domain", boxnames)
        free = _parse_names(automaton, spec.get("free", []), f"{sub}.free", pointnames)
        out.append((str(mode), CoordinateSpec(error, inverse, lyap, eq, dom, free)))
    return tuple(out)


def _parse_choices(automaton: HybridAutomaton, raw: Any, key: str, allowed,
                   expected, unknown) -> tuple:
    """A name or a non-empty list of names from ``allowed``; errors at ``key`` say
    ``expected(raw)`` (not a list) or ``unknown(name)``."""
    items = [raw] if isinstance(raw, str) else raw
    if not isinstance(items, (list, tuple)) or not items:
        raise _err(automaton, key, expected(items))
    for m in items:
        if m not in allowed:
            raise _err(automaton, key, unknown(m))
    return tuple(items)


def _per_mode(automaton: HybridAutomaton, raw: Any, key: str, shape: str,
              parse) -> tuple[tuple[str, Any], ...]:
    """A per-mode option ``{MODE: value}``: modes checked, each value parsed by
    ``parse(value, "key.MODE")``."""
    if not isinstance(raw, Mapping):
        raise _err(automaton, key, f"expected a mapping MODE: {shape}")
    out = []
    for m, value in raw.items():
        if m not in automaton.mode_names:
            raise _err(automaton, f"{key}.{m}", f"no mode named {m!r}"
                       f"{_suggest(m, automaton.mode_names)}")
        out.append((str(m), parse(value, f"{key}.{m}")))
    return tuple(out)


def lyapunov_options(automaton: HybridAutomaton) -> LyapunovOptions:
    """Parse and validate ``automaton.checks["lyapunov"]``.

    Parameters
    ----------
    automaton : HybridAutomaton

    Returns
    -------
    LyapunovOptions

    Raises
    ------
    ModelError
        For unknown keys (with a suggestion) and bad values, at
        ``checks.lyapunov.<key>``.
    """
    raw = automaton.checks.get("lyapunov") if automaton.checks else None
    if raw is None or raw is True:
        raw = {}
    if not isinstance(raw, Mapping):
        raise _err(automaton, "", "expected a mapping of options (or nothing)")
    _check_keys(automaton, raw, _OPTION_KEYS, "")
    kw: dict[str, Any] = {}
    coords = _parse_coordinates(automaton, raw["coordinates"], "coordinates") \
        if "coordinates" in raw else ()
    kw["coordinates"] = coords
    znames = {z for _, spec in coords for z, _ in spec.error}
    pointnames = set(automaton.state) | znames
    boxnames = pointnames | set(automaton.registers) | {"t"}
    if "modes" in raw:
        kw["modes"] = _parse_choices(
            automaton, raw["modes"], "modes", automaton.mode_names,
            lambda got: f"expected a list of mode names, got {got!r}",
            lambda m: f"no mode named {m!r}{_suggest(m, automaton.mode_names)}")
    if "domain" in raw:
        kw["domain"] = _parse_box(automaton, raw["domain"], "domain", boxnames)
    if "domains" in raw:
        kw["domains"] = _per_mode(automaton, raw["domains"], "domains",
                                  "{NAME: [low, high]}",
                                  lambda box, key: _parse_box(automaton, box, key, boxnames))
    if "equilibrium" in raw:
        kw["equilibrium"] = _parse_point(automaton, raw["equilibrium"], "equilibrium",
                                         pointnames)
    if "equilibria" in raw:
        kw["equilibria"] = _per_mode(automaton, raw["equilibria"], "equilibria",
                                     "{NAME: value}",
                                     lambda pt, key: _parse_point(automaton, pt, key,
                                                                  pointnames))
    if "free" in raw and isinstance(raw["free"], Mapping):
        kw["frees"] = _per_mode(automaton, raw["free"], "free", "[NAME, ...]",
                                lambda names, key: _parse_names(automaton, names, key,
                                                                pointnames))
    elif "free" in raw:
        kw["free"] = _parse_names(automaton, raw["free"], "free", pointnames)
    if "methods" in raw:
        ms = _parse_choices(
            automaton, raw["methods"], "methods", METHODS,
            lambda got: f"expected a list of {list(METHODS)}",
            lambda m: f"unknown method {m!r}{_suggest(m, METHODS)} "
                      f"(methods: {', '.join(METHODS)})")
        kw["methods"] = tuple(m for m in METHODS if m in ms)
    for key, choices in (("synthesize", SYNTHESIZE), ("switched", SWITCHED)):
        if key in raw:
            v = raw[key]
            if v is True:
                v = "auto" if key == "synthesize" else "common"
            if v is False or v is None:
                v = choices[0]
            if v not in choices:
                raise _err(automaton, key, f"expected one of {', '.join(choices)}, got "
                           f"{v!r}{_suggest(str(v), choices)}")
            kw[key] = v
    if "seconds" in raw:
        v = raw["seconds"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise _err(automaton, "seconds", f"expected a number > 0, got {v!r}")
        kw["seconds"] = float(v)
    for key in ("max_boxes", "samples"):
        if key in raw:
            v = raw[key]
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise _err(automaton, key, f"expected an integer >= 0, got {v!r}")
            kw[key] = int(v)
    if "seed" in raw:
        v = raw["seed"]
        if isinstance(v, bool) or not isinstance(v, int):
            raise _err(automaton, "seed", f"expected an integer, got {v!r}")
        kw["seed"] = int(v)
    return LyapunovOptions(**kw)


# =========================================================================== results

@dataclass(frozen=True)
class LyapunovResult:
    """The Lyapunov verdict of one mode (or of a switched-system certificate).

    ``verdict``: ``proved`` (V positive definite and ``property`` of V-dot proved, each
    with a re-checked certificate), ``falsified`` (a re-evaluated counterexample, for V
    or V-dot as ``counterexample_of`` says), ``unknown``.  ``property`` is the strongest
    V-dot property proved (``negative_definite``, ``negative_semidefinite`` or
    ``none``).  ``positive_definite`` is the verdict of V itself.
    """

    mode: str
    verdict: str
    property: str
    method: str
    vdot: str
    positive_definite: str = "unknown"
    lasalle: str | None = None
    counterexample: dict[str, float] | None = None
    vdot_at_counterexample: float | None = None
    certificate: dict = field(default_factory=dict)
    tried: tuple[str, ...] = ()
    seconds: float = 0.0
    coordinates: str | None = None
    lyapunov: str = ""
    counterexample_of: str | None = None
    v_at_counterexample: float | None = None
    domain: dict[str, list[float]] = field(default_factory=dict)
    equilibrium: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    #: Why the verdict cannot be "proved" whatever the provers found (a degenerate
    #: domain, an unverified change of coordinates, a time-varying V), in words.
    obstacles: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        """JSON-serialisable fields (DESIGN.md's lyapunov check plus extras)."""
        return _jsonable({
            "check": "lyapunov", "mode": self.mode, "verdict": self.verdict,
            "property": self.property, "method": self.method, "vdot": self.vdot,
            "counterexample": self.counterexample,
            "counterexample_of": self.counterexample_of,
            "vdot_at_counterexample": self.vdot_at_counterexample,
            "v_at_counterexample": self.v_at_counterexample,
            "positive_definite": self.positive_definite, "lasalle": self.lasalle,
            "lyapunov": self.lyapunov, "certificate": _jsonable(self.certificate),
            "tried": list(self.tried), "seconds": round(self.seconds, 4),
            "coordinates": self.coordinates, "domain": self.domain,
            "equilibrium": self.equilibrium, "notes": list(self.notes),
            "obstacles": list(self.obstacles),
        })

    def summary(self) -> str:
        """One line for the text report."""
        head = f"lyapunov {self.mode}: {self.verdict}"
        if self.verdict == "falsified":
            what = "V not positive definite" if self.counterexample_of == "V" else \
                "V-dot > 0 somewhere" if self.counterexample_of == "Vdot" else self.method
            head += f" ({what})"
        elif self.property != "none":
            head += f" ({self.property.replace('_', ' ')}"
            head += f", {self.method})" if self.method else ")"
        elif self.method:
            head += f" ({self.method})"
        if self.vdot:
            shown = self.vdot if len(self.vdot) <= SUMMARY_VDOT_CHARS else \
                self.vdot[:SUMMARY_VDOT_CHARS] + "..."
            head += f"; V-dot = {shown}"
        if self.counterexample:
            point = ", ".join(f"{k}={v:.6g}" for k, v in self.counterexample.items())
            what = "V" if self.counterexample_of == "V" else "V-dot"
            val = self.v_at_counterexample if what == "V" else self.vdot_at_counterexample
            head += f"; counterexample {point} ({what} = {val:.3g})" if val is not None \
                else f"; counterexample {point}"
        if self.lasalle:
            head += f"; LaSalle {self.lasalle.split(':')[0]}"
        if self.positive_definite != "proved" and self.verdict != "falsified":
            head += f"; V positive definite: {self.positive_definite}"
        if self.obstacles:
            head += "; " + "; ".join(self.obstacles)
        if self.verdict == "unknown" and self.tried and not self.obstacles:
            last = self.tried[-1]
            head += f"; last tried: {last[:100]}{'...' if len(last) > 100 else ''}"
        return head + f" [{self.seconds:.2f} s]"

    def details(self) -> list[str]:
        """Further lines (certificate, LaSalle, what was tried) for a verbose report."""
        out = []
        if self.coordinates:
            out.append(f"coordinates: {self.coordinates}")
        if self.lyapunov:
            out.append(f"V = {self.lyapunov}")
        if self.certificate:
            out.append(f"certificate: {_short(self.certificate)}")
        if self.lasalle:
            out.append(f"LaSalle: {self.lasalle}")
        out += [f"tried: {t}" for t in self.tried]
        out += [f"note: {n}" for n in self.notes]
        return out


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, Fraction):
        return float(obj)
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    if isinstance(obj, sympy.Basic):
        return str(obj)
    return obj


def _short(cert: dict) -> str:
    parts = []
    for k, v in cert.items():
        if isinstance(v, (list, dict)) and len(str(v)) > 80:
            continue
        parts.append(f"{k}={v}")
    return ", ".join(parts)


# =========================================================================== problem

@dataclass
class ModeProblem:
    """One mode, ready for the provers: everything numeric and exact (Rationals).

    ``variables``: the analysis variables (state or error coordinates that V or V-dot
    depend on, then registers with a domain, kept state variables, t);
    ``eq_vars`` those the equilibrium constrains, with values ``x_star``; the others
    (``free_vars``) range over their box (the equilibrium is a set over them).
    """

    mode: str
    variables: tuple[sympy.Symbol, ...]
    eq_vars: tuple[sympy.Symbol, ...]
    free_vars: tuple[sympy.Symbol, ...]
    x_star: dict[sympy.Symbol, sympy.Expr]
    box: dict[sympy.Symbol, tuple[float, float]]
    v: sympy.Expr
    vdot: sympy.Expr
    vdot_display: str
    v_display: str
    rates: dict[sympy.Symbol, sympy.Expr]
    notes: list[str]
    coordinates: str | None = None
    closes: bool = True
    defaulted: tuple[str, ...] = ()
    #: Why no proof may count whatever the provers find (a degenerate box, an inverse
    #: not shown to invert the error coordinates), each in words; () when none.
    obstacles: tuple[str, ...] = ()
    #: False when error coordinates are not shown to be a change of coordinates: then
    #: neither a proof nor a counterexample in them counts.
    coordinates_valid: bool = True
    #: The mode's invariant in the analysis variables (numbers substituted), or None:
    #: a counterexample counts only inside it.
    invariant: sympy.Basic | None = None

    @property
    def lo(self) -> np.ndarray:
        return np.array([self.box[v][0] for v in self.variables], dtype=float)

    @property
    def hi(self) -> np.ndarray:
        return np.array([self.box[v][1] for v in self.variables], dtype=float)

    def star_vector(self) -> np.ndarray:
        """The equilibrium's E coordinates (NaN for free variables)."""
        return np.array([float(self.x_star[v]) if v in self.x_star else np.nan
                         for v in self.variables])


def _exact(v: float) -> sympy.Expr:
    """The decimal a float was written as, exactly (0.1 -> 1/10)."""
    if float(v).is_integer():
        return sympy.Integer(int(v))
    return sympy.Rational(repr(float(v)))


def _rationalize(expr: sympy.Basic) -> sympy.Basic:
    """Floats of an expression replaced by the decimals they were written as."""
    floats = expr.atoms(sympy.Float)
    if not floats:
        return expr
    return expr.xreplace({f: _exact(float(f)) for f in floats})


def exact_parameters(automaton: HybridAutomaton) -> dict[sympy.Symbol, sympy.Expr]:
    """Each parameter's exact value: its expression with earlier parameters resolved
    (``pi/4`` stays pi/4, decimals become the rationals they were written as); the
    decimal of its float value when the expression is large or not a real number."""
    done: dict[sympy.Symbol, sympy.Expr] = {}
    for (name, expr), value in zip(automaton.parameters, automaton.parameter_values):
        try:
            e = _rationalize(expr.xreplace(done))
            exact = e.is_number and e.is_real and _ops(e) <= EXACT_PARAMETER_MAX_OPS \
                and not e.has(sympy.zoo, sympy.nan, sympy.oo)
        except (TypeError, ValueError):
            exact = False
        done[symbol(name)] = e if exact else _exact(value)
    return done


def _substitute_values(automaton: HybridAutomaton, expr: sympy.Basic | None):
    if expr is None:
        return None
    return _rationalize(expr.xreplace(exact_parameters(automaton)))


def lie_derivative(v: sympy.Expr, rates: Mapping[sympy.Symbol, sympy.Expr]) -> sympy.Expr:
    """sum_x dV/dx * rate_x over the symbols of V that have a rate."""
    out = sympy.S.Zero
    for x in sorted(v.free_symbols, key=str):
        if x in rates and rates[x] != 0:
            out += sympy.diff(v, x) * rates[x]
    return out


def _box_interval(expr: sympy.Expr, box: Mapping[sympy.Symbol, tuple[float, float]]):
    vars_ = sorted(expr.free_symbols, key=str)
    if any(v not in box for v in vars_):
        return (-math.inf, math.inf)
    try:
        return iv.interval_of(expr, vars_, [box[v][0] for v in vars_],
                              [box[v][1] for v in vars_])
    except iv.UnsupportedExpression:
        return (-math.inf, math.inf)


def _resolve_on_box(expr: sympy.Basic, consts: Mapping, box: Mapping, notes: list | None):
    """Abs, sign, wrap, Min/Max and Piecewise decided on the box replaced by a branch.

    ``consts`` are substituted (numerically) only to evaluate the arguments; the
    returned expression keeps its symbols.
    """
    def arg_iv(a):
        return _box_interval(_rationalize(a.xreplace(consts)), box)

    def visit(e):
        if e.is_Atom:
            return e
        args = [visit(a) for a in e.args]
        if any(x is not y for x, y in zip(args, e.args)):
            e = e.func(*args)
        if isinstance(e, sympy.Abs):
            lo, hi = arg_iv(e.args[0])
            if lo >= 0:
                return e.args[0]
            if hi <= 0:
                return -e.args[0]
        elif isinstance(e, sympy.sign):
            lo, hi = arg_iv(e.args[0])
            if lo > 0:
                return sympy.S.One
            if hi < 0:
                return sympy.S.NegativeOne
        elif iv.is_wrap(e):
            lo, hi = arg_iv(e.args[0])
            if lo > -iv.PI_LO and hi <= iv.PI_LO:
                if notes is not None and f"wrap({e.args[0]})" not in " ".join(notes):
                    notes.append(f"wrap({e.args[0]}) = {e.args[0]} on the domain "
                                 f"(inside (-pi, pi])")
                return e.args[0]
        elif isinstance(e, (sympy.Min, sympy.Max)):
            ivs = [arg_iv(a) for a in e.args]
            best = None
            for k, (lo, hi) in enumerate(ivs):
                if isinstance(e, sympy.Max) and all(lo >= h2 for j, (l2, h2) in enumerate(ivs) if j != k):
                    best = k
                if isinstance(e, sympy.Min) and all(hi <= l2 for j, (l2, h2) in enumerate(ivs) if j != k):
                    best = k
            if best is not None:
                return e.args[best]
        elif isinstance(e, sympy.Piecewise):
            for value, cond in e.args:
                if cond is sympy.true:
                    return value
                state = _cond_state(cond, consts, box)
                if state is True:
                    return value
                if state is None:
                    break
        return e

    return visit(expr)


def _cond_state(cond, consts, box):
    """True / False if a condition is decided on the whole box, else None."""
    try:
        c = _rationalize(cond.xreplace(consts))
        vars_ = sorted(c.free_symbols, key=str)
        if any(v not in box for v in vars_):
            return None
        prog = iv.Program(iv.normalize_functions(c), vars_)
        lo = np.array([[box[v][0] for v in vars_]])
        hi = np.array([[box[v][1] for v in vars_]])
        vals = [None] * len(prog.ops)
        for k, op in enumerate(prog.ops):
            vals[k] = prog._interval_op(op, vals, lo, hi, 1)
        may_t, may_f = vals[prog.root]
        may_t, may_f = bool(np.all(may_t)), bool(np.all(may_f))
        if may_t and not may_f:
            return True
        if may_f and not may_t:
            return False
    except (iv.UnsupportedExpression, TypeError, ValueError):
        return None
    return None


# --------------------------------------------------------------------------- simplify

def _ops(e: sympy.Basic) -> int:
    """Size of an expression: its number of nodes (cheaper than count_ops)."""
    return sum(1 for _ in sympy.preorder_traversal(e))


def _dag(e: sympy.Basic) -> list[tuple[sympy.Basic, tuple]]:
    """The distinct sub-expressions of ``e`` with their arguments, children first."""
    kids: dict[sympy.Basic, tuple] = {}
    order = []
    stack = [(e, False)]
    while stack:
        x, expanded = stack.pop()
        if expanded:
            order.append((x, kids[x]))
            continue
        if x in kids:
            continue
        kids[x] = tuple(x.args)
        stack.append((x, True))
        stack.extend((a, False) for a in kids[x] if a not in kids)
    return order


def tree_size(e: sympy.Basic, limit: int | None = None) -> int:
    """Number of nodes of ``e`` as a tree, counted on its DAG (linear time, so a chain of
    lets that doubles the tree at each step is measured without being walked).  Stops
    counting past ``limit``."""
    cap = limit if limit is not None else math.inf
    memo: dict[sympy.Basic, float] = {}
    for x, args in _dag(e):
        if x not in memo:
            memo[x] = min(cap + 1, 1 + sum(memo[a] for a in args))
    return int(memo[e])


def polynomial_degree_bound(e: sympy.Basic) -> float:
    """An upper bound of the total polynomial degree of ``e`` in its symbols, computed on
    the DAG: what expanding it could produce (functions and non-integer powers count
    as their arguments' degree)."""
    memo: dict[sympy.Basic, float] = {}
    for x, args in _dag(e):
        if x in memo:
            continue
        degs = [memo[a] for a in args]
        if x.is_Symbol:
            d = 1.0
        elif x.is_number or not degs:
            d = 0.0
        elif x.is_Mul:
            d = sum(degs)
        elif x.is_Pow:
            if x.exp.is_Integer:
                d = degs[0] * abs(int(x.exp)) if degs[0] > 0 else 0.0
            else:           # not expanded by sympy: counts as its base
                d = degs[0]
        else:
            d = max(degs)
        memo[x] = d
    return memo[e]


def _sinc_args(e: sympy.Basic) -> set:
    return {s.args[1] for s in e.atoms(iv.sinc_d) if s.args[0] == 0}


def _unfold_sinc(e: sympy.Basic) -> sympy.Basic:
    return e.replace(lambda x: isinstance(x, iv.sinc_d) and x.args[0] == 0,
                     lambda x: sympy.sin(x.args[1]) / x.args[1])


def _fold_sinc(e: sympy.Basic, args: set) -> sympy.Basic | None:
    """sin(a)/a back to sinc(a); None if a division by a sinc argument remains."""
    for a in args:
        e = e.subs(sympy.sin(a) / a, iv.sinc_d(0, a))
    for a in args:
        for p in e.atoms(sympy.Pow):
            if p.exp.is_negative and p.base.has(a) and (p.base - a).is_zero is not False:
                if p.base == a or sympy.simplify(p.base - a) == 0:
                    return None
    return e


def _normal_form(e: sympy.Expr) -> sympy.Expr | None:
    """Rational normal form modulo sin^2 + cos^2 = 1 (other functions kept opaque)."""
    atoms: dict[sympy.Basic, sympy.Symbol] = {}
    pairs = []

    def opaque(x):
        if x in atoms:
            return atoms[x]
        d = sympy.Dummy("a", real=True)
        atoms[x] = d
        return d

    def visit(x):
        if x.is_Atom:
            return x
        if x.is_Add or x.is_Mul:
            return x.func(*[visit(a) for a in x.args])
        if x.is_Pow and x.exp.is_Integer:
            return visit(x.base) ** x.exp
        if isinstance(x, (sympy.sin, sympy.cos)) and x.args[0].is_Add and \
                len(x.args[0].args) <= 3:
            return visit(sympy.expand_trig(x))
        if isinstance(x, (sympy.sin, sympy.cos)):
            a = x.args[0]
            s = opaque(sympy.sin(a))
            c = opaque(sympy.cos(a))
            if (s, c) not in pairs:
                pairs.append((s, c))
            return s if isinstance(x, sympy.sin) else c
        return opaque(x)

    try:
        y = visit(e)
        num, den = sympy.fraction(sympy.together(y))
        num, den = sympy.expand(num), sympy.expand(den)
        for s, c in pairs:
            rel = s**2 + c**2 - 1
            if num.has(s):
                num = sympy.rem(num, rel, s)
            if den.has(s):
                den = sympy.rem(den, rel, s)
        r = sympy.cancel(num / den)
        back = {d: x for x, d in atoms.items()}
        return r.xreplace(back)
    except (sympy.PolynomialError, RecursionError, ValueError, TypeError,
            ZeroDivisionError):
        return None


def _fu_ok(e: sympy.Expr) -> bool:
    """Whether sympy's fu (exponential in the number of trig terms) is affordable."""
    if not e.has(sympy.sin, sympy.cos, sympy.tan):
        return False
    trig = [x for x in sympy.preorder_traversal(e)
            if isinstance(x, (sympy.sin, sympy.cos, sympy.tan))]
    return len(trig) <= FU_MAX_TRIG and _ops(e) <= FU_MAX_OPS and \
        all(_ops(x.args[0]) <= FU_MAX_ARG_OPS for x in trig)


def _simplify(e: sympy.Expr, thorough: bool, deadline: float | None = None) -> sympy.Expr:
    """The smallest of a few cheap rewritings (no general ``simplify``: it can take
    minutes)."""
    cands = [e]
    args = _sinc_args(e)

    def add(x):
        if x is not None and not x.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            cands.append(x)

    try:
        if _ops(e) <= EXPAND_MAX_OPS:
            add(sympy.expand(e))
        if args:
            un = sympy.expand(_unfold_sinc(e))
            add(_fold_sinc(un, args))
        base = min(cands, key=_ops)
        if _fu_ok(base):
            f = sympy.fu(base)
            add(f)
            add(sympy.expand(f))
        if thorough and _ops(base) <= NORMAL_FORM_MAX_OPS and \
                (deadline is None or time.perf_counter() < deadline):
            nf = _normal_form(_unfold_sinc(base) if args else base)
            if nf is not None:
                if args:
                    nf = _fold_sinc(nf, args)
                if nf is not None:
                    add(nf)
                    if _ops(nf) <= EXPAND_MAX_OPS:
                        add(sympy.expand(nf))
                    if _fu_ok(nf):
                        add(sympy.fu(nf))
        add(sympy.factor_terms(min(cands, key=_ops)))
    except (RecursionError, TypeError, ValueError, sympy.PolynomialError):
        pass
    return min(cands, key=_ops)


# --------------------------------------------------------------------------- building

def build_problem(automaton: HybridAutomaton, mode_name: str, options: LyapunovOptions,
                  candidate: sympy.Expr | None = None) -> ModeProblem:
    """The mode's V, V-dot, variables, box and equilibrium, ready for the provers.

    Parameters
    ----------
    automaton : HybridAutomaton
    mode_name : str
    options : LyapunovOptions
    candidate : sympy.Expr, optional
        A V to use instead of the file's (synthesis).

    Raises
    ------
    ValueError
        When the mode has no Lyapunov candidate.
    """
    mode = automaton.mode(mode_name)
    spec = options.coordinates_for(mode_name)
    notes: list[str] = []
    obstacles: list[str] = []
    box_names = options.domain_for(mode_name)
    eq_names = options.equilibrium_for(mode_name)
    free_names = options.free_for(mode_name)

    consts: dict[sympy.Symbol, sympy.Expr] = exact_parameters(automaton)
    wvars: list[sympy.Symbol] = []
    for r, default in zip(automaton.registers, automaton.register_defaults):
        if r in box_names:
            lo, hi = box_names[r]
            if lo == hi:
                consts[symbol(r)] = _exact(lo)
            else:
                wvars.append(symbol(r))
        else:
            consts[symbol(r)] = _exact(default)

    def prep(e, what="an expression"):
        x = automaton.expand(e)
        _check_size(x, what)
        return iv.normalize_functions(x)

    flow = [prep(e, f"the flow of {x}") for x, e in zip(automaton.state, mode.flow)]
    state = [symbol(x) for x in automaton.state]
    if candidate is not None:
        v = prep(candidate, "V")
    elif spec is not None and spec.lyapunov is not None:
        v = None
    elif mode.lyapunov is not None:
        v = prep(mode.lyapunov, "V")
    else:
        raise ValueError(f"mode {mode_name} has no lyapunov candidate")

    coordinates = None
    closes = True
    coordinates_valid = True
    if spec is not None:
        z = [symbol(n) for n, _ in spec.error]
        phi = [prep(e) for _, e in spec.error]

        def prep_z(e):
            # coordinates may share a let's name: keep them, expand the other lets
            hide = {zi: sympy.Dummy(str(zi), real=True) for zi in z}
            back = {d: zi for zi, d in hide.items()}
            return iv.normalize_functions(automaton.expand(e.xreplace(hide))).xreplace(back)

        inv = {symbol(n): prep_z(e) for n, e in spec.inverse}
        subs_phi = list(zip(phi, z))
        for p, zi in zip(phi, z):
            # sqrt(S) = z also means S = z**q (sympy writes sqrt(S)**2 as S)
            if p.is_Pow and p.exp.is_Rational and p.exp.p == 1 and p.exp.q > 1:
                subs_phi.append((p.base, zi ** p.exp.q))

        def to_z(e):
            e = e.subs(subs_phi)
            if inv:
                e = e.subs(inv, simultaneous=True)
                e = e.subs(subs_phi)
            return e

        rates = {}
        for zi, p in zip(z, phi):
            raw = sum((sympy.diff(p, x) * fx for x, fx in zip(state, flow)), sympy.S.Zero)
            if p.has(T):
                raw += sympy.diff(p, T)
            rates[zi] = to_z(raw)
        if spec.lyapunov is not None and candidate is None:
            v = to_z(prep_z(spec.lyapunov))
        else:
            v = to_z(v)
        kept = [x for x in state if any(r.has(x) for r in rates.values()) or v.has(x)]
        for x in kept:
            rates[x] = to_z(flow[state.index(x)])
        coordinates = ", ".join(f"{n} = {p}" for (n, _), p in zip(spec.error, phi))
        if spec.inverse:
            coordinates += "; inverse " + ", ".join(f"{n} = {e}" for n, e in spec.inverse)
        base_vars = z + kept
        if kept:
            closes = False
        issue = _check_inverse(phi, z, inv, flow, state, consts, box_names)
        if issue:
            obstacles.append(issue)
            coordinates_valid = False
    else:
        rates = dict(zip(state, flow))
        base_vars = list(state)
        kept = []
    invariant = None
    if mode.invariant is not None:
        invariant = automaton.expand(mode.invariant)
        _check_size(invariant, "the invariant")
        invariant = iv.normalize_functions(invariant)
        if spec is not None:
            invariant = to_z(invariant)
    if any(e.has(T) for e in [v, *rates.values()]):
        rates[T] = sympy.S.One

    # ----- the box of every candidate variable (needed to resolve wrap/abs)
    all_vars = list(dict.fromkeys(base_vars + wvars + ([T] if T in rates else [])))
    box: dict[sympy.Symbol, tuple[float, float]] = {}
    x_star: dict[sympy.Symbol, sympy.Expr] = {}
    defaulted = []
    for x in all_vars:
        name = str(x)
        is_eq = x in base_vars and x not in kept and name not in free_names and x != T
        if is_eq:
            x_star[x] = eq_names.get(name, sympy.S.Zero)
        if name in box_names:
            box[x] = box_names[name]
        elif x == T:
            box[x] = (0.0, float(automaton.simulation.horizon))
            defaulted.append(f"t in [0, {automaton.simulation.horizon}]")
        else:
            c = float(x_star.get(x, eq_names.get(name, 0)))
            # the default box respects the invariant's bounds on x
            lo, hi = _invariant_bounds(invariant, x, consts)
            lo, hi = max(lo, c - DEFAULT_HALF_WIDTH), min(hi, c + DEFAULT_HALF_WIDTH)
            if not lo <= c <= hi:
                lo, hi = c - DEFAULT_HALF_WIDTH, c + DEFAULT_HALF_WIDTH
            box[x] = (lo, hi)
            defaulted.append(f"{name} in [{lo:g}, {hi:g}]")

    # ----- resolve non-smooth functions on the box, then V-dot
    # no clock here: the simplifications are bounded by size limits, so that V-dot's
    # form (and the verdict) does not depend on the machine's load
    deadline = None
    v = _resolve_on_box(v, consts, box, notes)
    rates = {x: _resolve_on_box(r, consts, box, notes) for x, r in rates.items()}
    v_num = _rationalize(v.xreplace(consts))
    if spec is not None or v_num.has(sympy.sin, sympy.cos):
        v_num = _resolve_on_box(_simplify(v_num, thorough=True, deadline=deadline), {},
                                box, None)
    rates_num = {x: _rationalize(r.xreplace(consts)) for x, r in rates.items()}
    if spec is not None:
        # the error dynamics in their simplest form decide whether they close
        for zi in z:
            r = _simplify(_resolve_on_box(rates_num[zi], {}, box, None), thorough=True,
                          deadline=deadline)
            rates_num[zi] = _resolve_on_box(r, {}, box, None)
        left = [x for x in kept if any(rates_num[zi].has(x) for zi in z) or v_num.has(x)]
        closes = not left
        kept = left
        rates_num = {x: r for x, r in rates_num.items() if x in z or x in kept or x == T}
    vdot_num = _rationalize(lie_derivative(v_num, rates_num))
    vdot_num = _resolve_on_box(vdot_num, {}, box, None)
    vdot_num = _simplify(vdot_num, thorough=True, deadline=deadline)
    resolved = _resolve_on_box(vdot_num, {}, box, None)
    if resolved != vdot_num:      # simplification may bring abs back (sqrt(d**2))
        vdot_num = _simplify(resolved, thorough=True, deadline=deadline)
    vdot_sym = _resolve_on_box(lie_derivative(v, rates), consts, box, None)
    if _ops(vdot_sym) <= DISPLAY_MAX_OPS:
        vdot_sym_s = _simplify(vdot_sym, thorough=True, deadline=deadline)
        vdot_sym_s = _resolve_on_box(vdot_sym_s, consts, box, None)
    else:
        vdot_sym_s = vdot_num

    used = v_num.free_symbols | vdot_num.free_symbols
    # definiteness is over every equilibrium variable, also those V or V-dot ignore
    variables = tuple(x for x in all_vars if x in used or x in x_star)
    leftover = (used - set(variables)) - {T}
    if leftover:
        raise ValueError("V or V-dot depends on " + ", ".join(sorted(map(str, leftover)))
                         + " which has no value or domain")
    ignored = [str(x) for x in variables if x in x_star and not v_num.has(x)
               and box[x][0] < box[x][1]]
    if ignored:
        notes.append("V does not depend on " + ", ".join(ignored) + ", so it is not "
                     "positive definite in the state; list them in `free` to study the "
                     "set where the other variables are at the equilibrium")
    flat = [x for x in variables if x in x_star and box[x][0] == box[x][1]]
    if flat:
        obstacles.append("degenerate domain: " + ", ".join(
            f"{x} in [{box[x][0]:g}, {box[x][1]:g}]" for x in flat)
            + " is not a neighbourhood of the equilibrium, so no stability follows")
    if spec is not None:
        if closes:
            notes.append("the error dynamics close: no original state variable is left")
        else:
            notes.append("the error dynamics do not close: they depend on "
                         + ", ".join(map(str, kept)) + " (treated as free over their "
                         "domain)")
    for x in variables:
        if x in x_star:
            lo, hi = box[x]
            if not (lo <= float(x_star[x]) <= hi):
                obstacles.append(f"the equilibrium {x} = {x_star[x]} lies outside its domain "
                             f"[{lo:g}, {hi:g}]")
    eq_vars = tuple(x for x in variables if x in x_star)
    free_vars = tuple(x for x in variables if x not in x_star)
    defaulted_used = tuple(d for d in defaulted if d.split(" in ")[0] in
                           {str(x) for x in variables})
    if defaulted_used:
        notes.append("default domain: " + ", ".join(defaulted_used))
    display = vdot_sym_s if (vdot_sym_s.free_symbols - set(consts)) <= \
        vdot_num.free_symbols and _ops(vdot_sym_s) <= 3 * _ops(vdot_num) + 20 else vdot_num
    return ModeProblem(
        mode=mode_name, variables=variables, eq_vars=eq_vars, free_vars=free_vars,
        x_star={x: _rationalize(sympy.nsimplify(x_star[x]) if not x_star[x].is_Rational
                                else x_star[x]) for x in eq_vars},
        box={x: box[x] for x in variables}, v=v_num, vdot=vdot_num,
        vdot_display=str(display), v_display=str(v), rates=rates_num, notes=notes,
        coordinates=coordinates, closes=closes, defaulted=defaulted_used,
        obstacles=tuple(obstacles), coordinates_valid=coordinates_valid,
        invariant=None if invariant is None else _rationalize(invariant.xreplace(consts)))


def _invariant_bounds(invariant, x: sympy.Symbol, consts) -> tuple[float, float]:
    """Bounds on ``x`` that an invariant states directly (``x >= c``, ``x < c`` as
    conjuncts, c a number); (-inf, inf) when none."""
    lo, hi = -math.inf, math.inf
    if invariant is None:
        return lo, hi
    for rel in (invariant.args if isinstance(invariant, sympy.And) else (invariant,)):
        if not isinstance(rel, (sympy.GreaterThan, sympy.StrictGreaterThan,
                                sympy.LessThan, sympy.StrictLessThan)):
            continue
        a, b = rel.lhs.xreplace(consts), rel.rhs.xreplace(consts)
        greater = isinstance(rel, (sympy.GreaterThan, sympy.StrictGreaterThan))
        if a == x and b.is_number and b.is_real:
            lo, hi = (max(lo, float(b)), hi) if greater else (lo, min(hi, float(b)))
        elif b == x and a.is_number and a.is_real:
            lo, hi = (lo, min(hi, float(a))) if greater else (max(lo, float(a)), hi)
    return lo, hi


def _check_size(e: sympy.Basic, what: str) -> None:
    """ValueError when ``e`` is beyond what the symbolic steps can take in bounded time
    and memory (:data:`MAX_TREE_NODES`, :data:`MAX_DEGREE`)."""
    n = tree_size(e, MAX_TREE_NODES)
    if n > MAX_TREE_NODES:
        raise ValueError(f"{what} is too large for the analyzer: more than "
                         f"{MAX_TREE_NODES} nodes with the lets expanded")
    deg = polynomial_degree_bound(e)
    if deg > MAX_DEGREE:
        shown = "unbounded" if math.isinf(deg) else f"up to {deg:.3g}"
        raise ValueError(f"{what} has polynomial degree {shown}, more than the "
                         f"analyzer's limit {MAX_DEGREE}")


def _unwrap_in_trig(e: sympy.Basic) -> sympy.Basic:
    """sin/cos(k wrap(a) + b) -> sin/cos(k a + b) for integer k (exact: the
    difference of the arguments is a multiple of 2 pi)."""
    def fix(node):
        arg = node.args[0]
        for w in sorted((a for a in arg.atoms(sympy.Function) if iv.is_wrap(a)),
                        key=sympy.default_sort_key):
            k = sympy.expand(arg).coeff(w)
            if k.is_integer and not sympy.expand(arg - k * w).has(w):
                arg = arg.xreplace({w: w.args[0]})
        return node.func(arg)
    return e.replace(lambda n: isinstance(n, (sympy.sin, sympy.cos)), fix)


def _unwrap_integer_wraps(d: sympy.Expr) -> sympy.Expr:
    """``d`` with every wrap(a) replaced by a, when d is linear in them with integer
    coefficients (so the two differ by a multiple of 2 pi); else ``d`` unchanged."""
    wraps = sorted((a for a in d.atoms(sympy.Function) if iv.is_wrap(a)),
                   key=sympy.default_sort_key)
    if not wraps:
        return d
    e = sympy.expand(d)
    for w in wraps:
        k = e.coeff(w)
        if not k.is_integer or sympy.expand(e - k * w).has(w):
            return d
    return e.xreplace({w: w.args[0] for w in wraps})


def _identically_zero(d: sympy.Expr) -> bool:
    """Whether ``d`` simplifies to 0 (a proof; False means not shown)."""
    d = _unwrap_in_trig(d)
    if d == 0:
        return True
    try:
        if _simplify(d, thorough=True) == 0:
            return True
        d2 = sympy.expand_trig(d)
        return _ops(d2) <= INVERSE_SIMPLIFY_MAX_OPS and sympy.simplify(d2) == 0
    except (TypeError, ValueError, RecursionError, sympy.PolynomialError):
        return False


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


# =========================================================================== analysis

@dataclass
class _Outcome:
    """What the provers found for ``g <= 0`` / ``g < 0`` away from the equilibrium."""

    semi: str = "unknown"       # proved | falsified | unknown
    definite: str = "unknown"
    method_semi: str = ""
    method_definite: str = ""
    cert_semi: dict = field(default_factory=dict)
    cert_definite: dict = field(default_factory=dict)
    ce_semi: dict | None = None      # g > 0 there
    ce_definite: dict | None = None  # g >= 0 there, away from the equilibrium
    value_semi: float | None = None
    value_definite: float | None = None
    tried: list[str] = field(default_factory=list)
    zero_pieces: list | None = None

    def prove_semi(self, method, cert):
        if self.semi != "proved":
            self.semi, self.method_semi, self.cert_semi = "proved", method, cert

    def prove_definite(self, method, cert):
        self.definite, self.method_definite, self.cert_definite = "proved", method, cert
        self.prove_semi(method, cert)

    def falsify_semi(self, point, value):
        self.semi, self.ce_semi, self.value_semi = "falsified", point, value
        self.falsify_definite(point, value)

    def falsify_definite(self, point, value):
        if self.definite != "falsified":
            self.definite, self.ce_definite, self.value_definite = "falsified", point, value

    @property
    def done(self) -> bool:
        return self.definite != "unknown" and self.semi != "unknown"


def evaluate_exact(expr: sympy.Expr, variables: Sequence[sympy.Symbol], point: Sequence,
                   dps: int = CONFIRM_DPS):
    """The value of ``expr`` at ``point`` (floats taken exactly) with mpmath."""
    prog = iv.compile_program(expr, variables)
    return prog.mp(point, dps)


def certain_value(prog: iv.Program, point: Sequence[float]):
    """The value of ``prog`` at ``point`` (floats taken exactly) when its sign is
    certain, else None.

    Certain means: the outward-rounded float enclosure at the point excludes 0, or
    mpmath at a precision ladder (:data:`CERTAIN_DPS`) gives two consecutive values of
    one sign agreeing to :data:`CERTAIN_RTOL` (so that catastrophic cancellation, as in
    wrap(10**300 x) at 50 digits, is never taken for a value).  Exact zeros come back as
    0 only when two precisions both give exactly 0.

    Returns
    -------
    mpmath.mpf or None
    """
    x = [float(t) for t in point]
    pt = np.array([x])
    with np.errstate(all="ignore"):
        try:
            lo, hi = prog.interval(pt, pt)
            lo, hi = float(lo[0]), float(hi[0])
        except (iv.UnsupportedExpression, TypeError, ValueError):
            lo, hi = -math.inf, math.inf
    prev = None
    for dps in CERTAIN_DPS:
        val = prog.mp(x, dps)
        if val is None or not mpmath.isfinite(val):
            prev = None
            continue
        if (lo > 0 or hi < 0) and lo <= val <= hi:
            return val
        if prev is not None:
            if val == 0 and prev == 0:
                return val
            if val != 0 and prev != 0 and (val > 0) == (prev > 0) and \
                    abs(val - prev) <= CERTAIN_RTOL * abs(val):
                return val
        prev = val
    return None


def _point_dict(problem: ModeProblem, x) -> dict[str, float]:
    return {str(v): float(val) for v, val in zip(problem.variables, x)}


def _confirm(problem: ModeProblem, g: sympy.Expr, x, definite: bool):
    """Re-evaluate a candidate exactly: (kind, value) with kind 'semi' (g > 0),
    'definite' (g >= 0 away from the equilibrium) or None."""
    x = [float(t) for t in x]
    lo, hi = problem.lo, problem.hi
    if any(not (l <= t <= h) for t, l, h in zip(x, lo, hi)):
        return None, None
    try:
        val = certain_value(iv.compile_program(g, problem.variables), x)
    except iv.UnsupportedExpression:
        return None, None
    if val is None:
        return None, None
    if val > 0:
        return "semi", float(val)
    if definite and val >= 0 and _away(problem, x):
        exact = _exact_value(g, problem, x)
        if exact is not None and exact >= 0:
            return "definite", float(val)
    return None, float(val)


def _exact_value(g, problem, x):
    """The exact value at a point (floats taken exactly) if it is a rational number or
    sympy proves it zero; else None."""
    subs = {v: t if isinstance(t, sympy.Basic) else sympy.Rational(t)
            for v, t in zip(problem.variables, x)}
    try:
        val = g.xreplace(subs)
        if val.is_Number:
            return val
        if val.is_zero:
            return sympy.S.Zero
    except (TypeError, ValueError):
        return None
    return None


def _away(problem: ModeProblem, x) -> bool:
    if not problem.eq_vars:
        return False
    for v, t in zip(problem.variables, x):
        if v in problem.x_star and float(t) != float(problem.x_star[v]):
            return True
    return False


# --------------------------------------------------------------------------- sign
#
# A zero set is kept in disjunctive normal form: a list of conjunctions, each a tuple
# of "atoms" u (the conjunction is the set where every u = 0).  [] is the empty set
# (never zero).  A product vanishes where one factor does (union: concatenation); a
# sum of terms of one sign vanishes where every term does (intersection: the
# combinations).  Past MAX_PIECES combinations a superset is kept (one term's set),
# which is sound for both uses (definiteness, LaSalle).

_ODD_MONOTONE = (sympy.tanh, sympy.atan, sympy.sinh, sympy.asinh, sympy.erf, sympy.sign)


class _Unknown(Exception):
    pass


class _SignCtx:
    def __init__(self, problem: ModeProblem):
        self.problem = problem
        self.box = problem.box
        self.cache: dict = {}

    def interval(self, e) -> tuple[float, float]:
        if e not in self.cache:
            self.cache[e] = _box_interval(e, self.box)
        return self.cache[e]


def _combine(dnfs: Sequence[list]) -> list:
    """Intersection of zero sets given in DNF (a superset past MAX_PIECES)."""
    if any(not d for d in dnfs):
        return []
    total = 1
    for d in dnfs:
        total *= len(d)
    if total > MAX_PIECES:
        return min(dnfs, key=len)
    out = []
    for combo in itertools.product(*dnfs):
        conj = tuple(dict.fromkeys(a for c in combo for a in c))
        if conj not in out:
            out.append(conj)
    return out


def _zeros_of(u: sympy.Expr, ctx: _SignCtx) -> list:
    """{u = 0} on the box in DNF."""
    if u.is_number:
        return [] if u != 0 else [()]
    lo, hi = ctx.interval(u)
    if lo > 0 or hi < 0:
        return []
    if u.is_Mul:
        out = []
        for f in u.args:
            z = _zeros_of(f, ctx)
            if () in z:
                return [()]
            out += [c for c in z if c not in out]
        return out
    if u.is_Pow:
        sign = _exponent_sign(u.exp, ctx)
        if sign > 0:
            return _zeros_of(u.base, ctx)
        if sign < 0:
            return []      # b**(-p) is never 0 (where it is defined)
        return [(u,)]      # b**p with p of unknown sign: 0 where b = 0 and p > 0
    if isinstance(u, (sympy.Abs,) + _ODD_MONOTONE):
        return _zeros_of(u.args[0], ctx)
    if isinstance(u, sympy.sin):
        alo, ahi = ctx.interval(u.args[0])
        if alo > -iv.PI_LO and ahi < iv.PI_LO:
            return _zeros_of(u.args[0], ctx)
    if isinstance(u, sympy.tan):
        alo, ahi = ctx.interval(u.args[0])
        if alo > -iv.PI_LO / 2 and ahi < iv.PI_LO / 2:
            return _zeros_of(u.args[0], ctx)
    if isinstance(u, (sympy.exp, sympy.cosh)):
        return []
    if u.is_Add:
        try:
            return _sum_sign(u, ctx)[1]
        except _Unknown:
            pass
    return [(u,)]


def _exponent_sign(p: sympy.Expr, ctx: _SignCtx) -> int:
    """+1 / -1 when the exponent ``p`` is positive / negative on the whole box (by its
    assumptions or its enclosure), else 0."""
    if p.is_positive:
        return 1
    if p.is_negative:
        return -1
    lo, hi = ctx.interval(p)
    return 1 if lo > 0 else (-1 if hi < 0 else 0)


def _pair_factors(factors: list, ctx: _SignCtx):
    """Pairs u**odd * g(c*u) (g odd, increasing, zero only at 0; c > 0) are >= 0 and
    vanish where u does.  Returns the other factors and the pairs' zero sets."""
    rest = list(factors)
    pairs = []
    changed = True
    while changed:
        changed = False
        for i, f in enumerate(rest):
            g_arg = None
            if isinstance(f, _ODD_MONOTONE):
                g_arg = f.args[0]
            elif isinstance(f, sympy.sin):
                alo, ahi = ctx.interval(f.args[0])
                if alo > -iv.PI_LO and ahi < iv.PI_LO:
                    g_arg = f.args[0]
            if g_arg is None:
                continue
            for j, h in enumerate(rest):
                if j == i:
                    continue
                base, k = (h.base, h.exp) if h.is_Pow else (h, sympy.S.One)
                if not (k.is_Integer and k % 2 == 1 and k > 0) or base.is_number:
                    continue
                ratio = sympy.cancel(g_arg / base)
                if ratio.is_number and ratio.is_positive:
                    pairs.append((1, _zeros_of(base, ctx)))
                    rest = [x for t, x in enumerate(rest) if t not in (i, j)]
                    changed = True
                    break
            if changed:
                break
    return rest, pairs


def _factor_sign(f: sympy.Expr, ctx: _SignCtx):
    """(sign +1/-1, zero set in DNF) of a factor on the box."""
    if f.is_number:
        val = float(f)
        if val == 0:
            raise _Unknown()
        return (1 if val > 0 else -1), []
    if f.is_Pow and f.exp.is_Integer:
        n = int(f.exp)
        if n > 0 and n % 2 == 0:
            return 1, _zeros_of(f.base, ctx)
        if n > 0:
            return _factor_sign(f.base, ctx)
        lo, hi = ctx.interval(f.base)
        if lo > 0:
            return 1, []
        if hi < 0:
            return (-1 if n % 2 else 1), []
        raise _Unknown()
    if f.is_Pow and f.exp.is_Rational:
        lo, hi = ctx.interval(f.base)
        if lo > 0:
            return 1, []
        if lo >= 0 and f.exp > 0:
            return 1, _zeros_of(f.base, ctx)
        raise _Unknown()
    if isinstance(f, sympy.Abs):
        return 1, _zeros_of(f.args[0], ctx)
    if isinstance(f, (sympy.exp, sympy.cosh)):
        return 1, []
    if f.is_Add:
        try:
            return _sum_sign(f, ctx)
        except _Unknown:
            pass
    lo, hi = ctx.interval(f)
    if lo > 0:
        return 1, []
    if hi < 0:
        return -1, []
    if lo >= 0:
        return 1, _zeros_of(f, ctx)
    if hi <= 0:
        return -1, _zeros_of(f, ctx)
    raise _Unknown()


def _term_sign(term: sympy.Expr, ctx: _SignCtx):
    """(sign, zero set) of a product."""
    rest, pairs = _pair_factors(list(sympy.Mul.make_args(term)), ctx)
    sign = 1
    zeros: list = []
    for s, z in pairs + [_factor_sign(f, ctx) for f in rest]:
        sign *= s
        zeros = zeros + [c for c in z if c not in zeros]
    return sign, zeros


def _sum_sign(e: sympy.Expr, ctx: _SignCtx):
    """(sign, zero set) of a sum whose terms all have one sign."""
    signs = [_term_sign(t, ctx) for t in sympy.Add.make_args(e)]
    s0 = signs[0][0]
    if any(s != s0 for s, _ in signs):
        raise _Unknown()
    return s0, _combine([z for _, z in signs])


def _expr_sign(e: sympy.Expr, ctx: _SignCtx):
    return _sum_sign(e, ctx) if e.is_Add else _term_sign(e, ctx)


def _sign_analysis(g: sympy.Expr, problem: ModeProblem):
    """``g <= 0`` on the box by signs of terms: (form, zero set of g in DNF, ctx) or
    None."""
    ctx = _SignCtx(problem)
    forms = [g]
    try:
        for f in (sympy.expand(g), sympy.factor_terms(g)):
            if f not in forms and _ops(f) <= 4 * _ops(g) + 20:
                forms.append(f)
    except (TypeError, ValueError, sympy.PolynomialError):
        pass
    for form in forms:
        try:
            s, zeros = _expr_sign(form, ctx)
        except (_Unknown, TypeError, ValueError):
            continue
        if s < 0:
            return form, zeros, ctx
    return None


def _affine(u: sympy.Expr, variables) -> bool:
    try:
        p = sympy.Poly(u, *variables)
    except (sympy.PolynomialError, sympy.GeneratorsNeeded):
        return False
    return p.total_degree() <= 1 and all(c.is_number for c in p.coeffs())


def _solve_piece(atoms: Sequence[sympy.Expr], problem: ModeProblem, ctx: _SignCtx):
    """The set {every atom = 0} within the box: ('empty',), ('point', values of the
    equilibrium variables and others pinned), ('set', substitution) or ('unknown',
    substitution) when non-affine atoms remain."""
    variables = list(problem.variables)
    lin = [a for a in atoms if _affine(a, variables)]
    non = [a for a in atoms if a not in lin]
    sub: dict = {}
    if lin:
        sol = sympy.linsolve(lin, variables)
        if sol == sympy.S.EmptySet or not sol:
            return ("empty",)
        sol = next(iter(sol))
        for v, s in zip(variables, sol):
            if s != v:
                sub[v] = s
        for v, s in sub.items():
            if s.is_number:
                lo, hi = problem.box[v]
                if not (lo <= float(s) <= hi):
                    return ("empty",)
    pinned = {v: s for v, s in sub.items() if s.is_number}
    for a in non:
        a2 = a.xreplace(sub) if sub else a
        if a2.is_number:
            if a2 != 0:
                return ("empty",)
            continue
        sub_box = dict(problem.box)
        for v, s in pinned.items():
            sub_box[v] = (float(s), float(s))
        lo, hi = _box_interval(a2, sub_box)
        if lo > 0 or hi < 0:
            return ("empty",)
    if set(problem.eq_vars) <= set(pinned):
        return ("point", pinned)
    return ("unknown", sub) if non else ("set", sub)


def _is_equilibrium(problem: ModeProblem, values: Mapping) -> bool:
    return all(sympy.nsimplify(values[v] - problem.x_star[v]) == 0 for v in problem.eq_vars)


def _sample_in_set(problem: ModeProblem, sub: Mapping):
    """A point of the box satisfying ``sub`` (free variables half way to their bound)."""
    point = {}
    for v in problem.variables:
        if v not in sub:
            lo, hi = problem.box[v]
            c = float(problem.x_star.get(v, (lo + hi) / 2))
            cand = c + 0.5 * (hi - c) if hi > c else c - 0.5 * (c - lo)
            point[v] = sympy.Rational(Fraction(cand).limit_denominator(10**6).numerator,
                                      Fraction(cand).limit_denominator(10**6).denominator)
    vals = []
    for v in problem.variables:
        s = sub.get(v, point.get(v))
        s = s.xreplace(point) if hasattr(s, "xreplace") else s
        if not s.is_number:
            return None
        vals.append(s)
    return vals


def _describe(conj) -> str:
    return "{" + ", ".join(f"{a} = 0" for a in conj) + "}"


def _try_sign(g: sympy.Expr, problem: ModeProblem, out: _Outcome, role: str) -> None:
    res = _sign_analysis(g, problem)
    if res is None:
        out.tried.append("sign analysis: some term has no known sign on the domain")
        return
    form, zeros, ctx = res
    cert = {"form": str(form)}
    out.prove_semi("sign analysis", dict(cert, note="every term <= 0 on the domain"))
    kept = []
    for conj in zeros:
        r = _solve_piece(conj, problem, ctx)
        if r[0] == "empty":
            continue
        if r[0] == "point" and _is_equilibrium(problem, r[1]):
            continue
        kept.append((conj, r))
    out.zero_pieces = [c for c, _ in kept]
    if not kept:
        desc = ("vanishes only at the equilibrium: " + " or ".join(map(_describe, zeros))
                if zeros else "strictly negative on the domain")
        out.prove_definite("sign analysis", dict(cert, zero_set=desc))
        return
    name = "V" if role == "V" else "V-dot"
    for conj, r in kept:
        if r[0] not in ("set", "point"):
            continue
        vals = _sample_in_set(problem, r[1])
        if vals is None:
            continue
        exact = _exact_value(g, problem, vals)
        if exact is not None and exact == 0 and _away(problem, [float(x) for x in vals]):
            out.falsify_definite({str(v): float(x) for v, x in zip(problem.variables, vals)},
                                 0.0)
            out.tried.append(f"sign analysis: {name} = 0 exactly on {_describe(conj)}, not "
                             "only at the equilibrium")
            return
    out.tried.append("sign analysis: every term <= 0; zero set not shown to be the "
                     "equilibrium")


# --------------------------------------------------------------------------- quadratic

def _shifted(problem: ModeProblem, g: sympy.Expr):
    """g in u = x - x* (only when every variable is an equilibrium variable)."""
    if problem.free_vars:
        return None
    return sympy.expand(g.xreplace({v: v + problem.x_star[v] for v in problem.eq_vars}))


def _try_quadratic(g: sympy.Expr, problem: ModeProblem, out: _Outcome, role: str) -> None:
    gs = _shifted(problem, g)
    if gs is None:
        return
    m = syn.quadratic_form_matrix(gs, problem.variables)
    if m is None:
        out.tried.append("quadratic form: not a quadratic form of x - x*")
        return
    neg = [[-x for x in row] for row in m]
    if syn.is_positive_definite(neg):
        out.prove_definite("quadratic form (LMI, exact)",
                           {"matrix": [[float(x) for x in row] for row in m],
                            "test": "-M positive definite: LDL^T pivots > 0 (exact)"})
        return
    # an eigenvector with the largest eigenvalue, rationalised and put in the box
    mf = np.array([[float(x) for x in row] for row in m])
    w, vecs = np.linalg.eigh(mf)
    vec = vecs[:, -1]
    pt = _scaled_into_box(problem, vec)
    if syn.is_positive_semidefinite(neg):
        out.prove_semi("quadratic form (LMI, exact)",
                       {"matrix": mf.tolist(), "test": "-M positive semidefinite (exact)"})
        null = _null_vector(neg)
        if null is not None:
            pt = _scaled_into_box(problem, null)
            if pt is not None:
                val = _exact_value(g, problem, pt)
                if val is not None and val == 0:
                    out.falsify_definite(_point_dict(problem, pt), 0.0)
                    out.tried.append("quadratic form: singular; V-dot = 0 on its null space"
                                     if role != "V" else "quadratic form: singular")
        return
    if pt is not None:
        kind, val = _confirm(problem, g, pt, True)
        if kind == "semi":
            out.falsify_semi(_point_dict(problem, pt), val)
            out.tried.append(f"quadratic form: indefinite (eigenvalue {w[-1]:.4g})")


def _scaled_into_box(problem: ModeProblem, vec) -> list[float] | None:
    vec = np.asarray(vec, dtype=float)
    if not np.any(vec):
        return None
    star = np.array([float(problem.x_star[v]) for v in problem.variables])
    lo, hi = problem.lo, problem.hi
    t = math.inf
    for k in range(len(vec)):
        if vec[k] > 0:
            t = min(t, (hi[k] - star[k]) / vec[k])
        elif vec[k] < 0:
            t = min(t, (lo[k] - star[k]) / vec[k])
    if not (t > 0 and math.isfinite(t)):
        return None
    pt = star + 0.5 * t * vec
    pt = [float(Fraction(x).limit_denominator(10**6)) for x in pt]
    if any(not (l <= x <= h) for x, l, h in zip(pt, lo, hi)):
        return None
    return pt


def _null_vector(m):
    mm = sympy.Matrix([[sympy.Rational(x.numerator, x.denominator) for x in row] for row in m])
    ns = mm.nullspace()
    if not ns:
        return None
    return [float(x) for x in ns[0]]


# --------------------------------------------------------------------------- SOS

def _try_sos(g: sympy.Expr, problem: ModeProblem, out: _Outcome, definite: bool,
             deadline: float) -> None:
    gs = _shifted(problem, g)
    if gs is None:
        return
    gs = -gs
    angles = []
    for v in problem.variables:
        lo, hi = problem.box[v]
        if problem.x_star[v] == 0 and lo > -2 * math.pi and hi < 2 * math.pi:
            angles.append(v)
    box = {v: (problem.box[v][0] - float(problem.x_star[v]),
               problem.box[v][1] - float(problem.x_star[v])) for v in problem.variables}
    try:
        cert = syn.sos_certificate(gs, problem.variables, box=box, positive=definite,
                                   deadline=deadline, angles=angles)
    except Exception as exc:  # solver trouble never decides anything
        out.tried.append(f"SOS: solver error {type(exc).__name__}")
        return
    if cert is None:
        out.tried.append("SOS: no certificate (not polynomial, too large, or infeasible)")
        return
    summary = cert.summary()
    if cert.positive:
        out.prove_definite("SOS certificate (cvxpy + Clarabel, exact re-check)", summary)
    else:
        out.prove_semi("SOS certificate (cvxpy + Clarabel, exact re-check)", summary)
        out.tried.append("SOS: only -V-dot >= 0 certified")


# --------------------------------------------------------------------------- local

def _smooth(expr: sympy.Expr, box) -> sympy.Expr | None:
    e = _resolve_on_box(expr, {}, box, None)
    if e.has(sympy.Piecewise) or any(iv.is_wrap(a) for a in e.atoms(sympy.Function)) \
            or e.has(sympy.sign) or e.has(sympy.Heaviside):
        return None
    return e


def _local_closure(g: sympy.Expr, problem: ModeProblem):
    """A box around the equilibrium on which g < 0 except at the equilibrium, proved by
    g(x*) = 0, grad g(x*) = 0 and the interval Hessian (in the equilibrium variables)
    negative definite on the box (Rohn's test).  Returns (radii, certificate) or None."""
    eqv = problem.eq_vars
    if not eqv:
        return None
    star = {v: problem.x_star[v] for v in eqv}
    at = g.xreplace(star)
    if not (at == 0 or _is_zero(at)):
        return None
    grads = [sympy.diff(g, v) for v in eqv]
    for d in grads:
        if not _is_zero(d.xreplace(star)):
            return None
    n = len(eqv)
    hess = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            hess[i][j] = sympy.diff(grads[i], eqv[j])
    lo_all, hi_all = problem.lo, problem.hi
    idx = [problem.variables.index(v) for v in eqv]
    smooth = SmoothnessTest(g, problem.variables)
    for frac in LOCAL_RADII:
        lo, hi = lo_all.copy(), hi_all.copy()
        radii = {}
        for k, v in zip(idx, eqv):
            c = float(star[v])
            r = frac * max(hi_all[k] - c, c - lo_all[k])
            lo[k], hi[k] = max(lo_all[k], c - r), min(hi_all[k], c + r)
            radii[v] = r
        sub_box = {v: (lo[k], hi[k]) for k, v in enumerate(problem.variables)}
        if not smooth.mask(lo[None, :], hi[None, :])[0]:
            continue        # a Taylor argument needs g twice differentiable there
        mats_lo = np.zeros((n, n))
        mats_hi = np.zeros((n, n))
        ok = True
        for i in range(n):
            for j in range(i, n):
                h = _smooth(hess[i][j], sub_box)
                if h is None:
                    return None
                try:
                    prog = iv.compile_program(h, problem.variables)
                except iv.UnsupportedExpression:
                    return None
                l, u = prog.interval(lo[None, :], hi[None, :])
                if not (np.isfinite(l[0]) and np.isfinite(u[0])):
                    ok = False
                    break
                mats_lo[i, j] = mats_lo[j, i] = l[0]
                mats_hi[i, j] = mats_hi[j, i] = u[0]
            if not ok:
                break
        if not ok:
            continue
        if _rohn_negative_definite(mats_lo, mats_hi):
            return sub_box, {"local_box": {str(v): [float(sub_box[v][0]), float(sub_box[v][1])]
                                           for v in eqv},
                             "local": "g(x*) = 0, grad g(x*) = 0, interval Hessian negative "
                                      "definite on the local box (Rohn's test)"}
    return None


def _is_zero(e) -> bool:
    if e == 0:
        return True
    try:
        s = _simplify(e, thorough=_ops(e) <= NORMAL_FORM_MAX_OPS // 4)
        return s == 0
    except Exception:
        return False


def _rohn_negative_definite(lo: np.ndarray, hi: np.ndarray) -> bool:
    """Every symmetric matrix in [lo, hi] negative definite (sufficient test).

    -[H] = [C - R, C + R] is positive definite if lambda_min(C) > rho(R); the radius
    is rounded up and the eigenvalue error of eigvalsh bounded by n*eps*||C||_F*16.
    """
    c = -(lo + hi) / 2
    r = np.maximum(iv.round_up(-lo - c), iv.round_up(c + hi))
    r = np.maximum(r, 0.0)
    n = len(c)
    lam = float(np.linalg.eigvalsh(c).min())
    err = 16 * n * np.finfo(float).eps * float(np.linalg.norm(c))
    rho = float(iv.round_up(np.max(np.sum(r, axis=1)), 2))
    return lam - err > rho


# --------------------------------------------------------------------------- B&B

@dataclass
class _BB:
    proved: bool
    boxes: int
    fraction: float
    reason: str
    candidates: list
    local: dict | None = None


def _branch_and_bound(g: sympy.Expr, problem: ModeProblem, strict: bool, local_box,
                      max_boxes: int, deadline: float) -> _BB:
    """Prove g < 0 (``strict``: except inside ``local_box``) or g <= 0 on the box."""
    variables = problem.variables
    prog = iv.compile_program(g, variables)
    grads = None
    smooth = SmoothnessTest(g, variables)
    if not smooth.never:
        try:
            grads = [iv.compile_program(sympy.diff(g, v), variables) for v in variables]
        except iv.UnsupportedExpression:
            grads = None
    lo0, hi0 = problem.lo, problem.hi
    width0 = np.where(hi0 > lo0, hi0 - lo0, 1.0)
    if local_box is not None:
        llo = np.array([local_box[v][0] for v in variables])
        lhi = np.array([local_box[v][1] for v in variables])
    queue_lo = [lo0[None, :]]
    queue_hi = [hi0[None, :]]
    pending = 1
    boxes = 0
    proved_vol = 0.0
    candidates = []
    flat = hi0 == lo0
    while pending:
        if boxes >= max_boxes:
            return _BB(False, boxes, proved_vol, f"box budget ({max_boxes}) exhausted",
                       candidates)
        if time.perf_counter() > deadline:
            return _BB(False, boxes, proved_vol, "time budget exhausted", candidates)
        lo = np.concatenate(queue_lo)
        hi = np.concatenate(queue_hi)
        take = min(BATCH, len(lo))
        cur_lo, cur_hi = lo[-take:], hi[-take:]
        rest_lo, rest_hi = lo[:-take], hi[:-take]
        boxes += take
        with np.errstate(all="ignore"):
            elo, ehi = prog.interval(cur_lo, cur_hi)
            if grads is not None:
                # the mean-value form only where g is differentiable on the box
                mlo, mhi = _mean_value(prog, grads, cur_lo, cur_hi)
                use = smooth.mask(cur_lo, cur_hi) & np.isfinite(mlo) & np.isfinite(mhi)
                elo = np.where(use, np.maximum(elo, mlo), elo)
                ehi = np.where(use, np.minimum(ehi, mhi), ehi)
        ok = ehi < 0 if strict else ehi <= 0
        if local_box is not None:
            inside = np.all((cur_lo >= llo) & (cur_hi <= lhi), axis=1)
            ok = ok | inside
        bad = elo > 0
        vol = np.prod(np.where(flat, 1.0, (cur_hi - cur_lo) / width0), axis=1)
        proved_vol += float(np.sum(vol[ok]))
        if np.any(bad):
            idx = np.nonzero(bad)[0][:4]
            for k in idx:
                candidates.append((cur_lo[k] + cur_hi[k]) / 2)
            return _BB(False, boxes, proved_vol, "a box where g > 0 everywhere",
                       candidates)
        todo = ~ok
        t_lo, t_hi = cur_lo[todo], cur_hi[todo]
        if len(t_lo):
            mids = (t_lo + t_hi) / 2
            vals = prog.numeric(mids)
            pos = np.nonzero(vals > 0)[0]
            for k in pos[:4]:
                candidates.append(mids[k])
            if len(candidates) > 8:
                return _BB(False, boxes, proved_vol, "points with g > 0 found", candidates)
            rel = (t_hi - t_lo) / width0
            rel[:, flat] = -1
            if np.min(np.max(rel, axis=1)) < 1e-12:
                return _BB(False, boxes, proved_vol, "boxes too small (g = 0 away from the "
                           "local box?)", candidates)
            dim = np.argmax(rel, axis=1)
            rows = np.arange(len(t_lo))
            mid = (t_lo[rows, dim] + t_hi[rows, dim]) / 2
            a_hi = t_hi.copy()
            a_hi[rows, dim] = mid
            b_lo = t_lo.copy()
            b_lo[rows, dim] = mid
            queue_lo = [rest_lo, t_lo, b_lo]
            queue_hi = [rest_hi, a_hi, t_hi]
        else:
            queue_lo, queue_hi = [rest_lo], [rest_hi]
        pending = sum(len(q) for q in queue_lo)
    return _BB(True, boxes, 1.0, "every box proved", candidates)


class SmoothnessTest:
    """Where an expression is differentiable: the boxes on which none of its
    non-smooth sub-expressions (abs, sign, min/max, wrap and atan2 at their jumps,
    fractional powers, log, acos/asin/atanh at the edge of their domain) is at a
    point where it is not smooth.  Mean-value and Taylor enclosures are valid only on
    such boxes.

    Parameters
    ----------
    expr : sympy.Expr
    variables : sequence of sympy.Symbol, the box columns' order
    """

    def __init__(self, expr: sympy.Expr, variables: Sequence[sympy.Symbol]):
        self.never = expr.has(sympy.Piecewise)
        self.tests: list[tuple[str, iv.Program, iv.Program | None]] = []
        seen = set()
        for node in sympy.preorder_traversal(expr) if _ops(expr) <= NORMAL_FORM_MAX_OPS \
                else ():
            test = self._test(node)
            if test is None or test in seen:
                continue
            seen.add(test)
            kind, a, b = test
            try:
                self.tests.append((kind, iv.compile_program(a, variables),
                                   iv.compile_program(b, variables) if b is not None
                                   else None))
            except iv.UnsupportedExpression:
                self.never = True
        if _ops(expr) > NORMAL_FORM_MAX_OPS:
            self.never = True

    @staticmethod
    def _test(node):
        if isinstance(node, (sympy.Abs, sympy.sign, sympy.Heaviside)):
            return ("nonzero", node.args[0], None)
        if isinstance(node, (sympy.Min, sympy.Max)):
            a, *rest = node.args
            if len(rest) == 1:
                return ("nonzero", a - rest[0], None)
            return ("never", sympy.S.Zero, None)
        if iv.is_wrap(node):
            return ("wrap", node.args[0], None)
        if isinstance(node, sympy.atan2):
            return ("atan2", node.args[0], node.args[1])
        if isinstance(node, sympy.log):
            return ("positive", node.args[0], None)
        if isinstance(node, (sympy.asin, sympy.acos, sympy.atanh)):
            return ("unit", node.args[0], None)
        if node.is_Pow and not node.exp.is_Integer:
            return ("positive", node.base, None)
        if node.is_Pow and node.exp.is_negative:
            return ("nonzero", node.base, None)
        if node.is_Function and type(node).__name__ in ("floor", "ceiling", "frac"):
            return ("never", sympy.S.Zero, None)
        return None

    def mask(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(N,) bool: the expression is differentiable on box k (lo, hi: (N, n))."""
        ok = np.full(len(lo), not self.never)
        if self.never:
            return ok
        with np.errstate(all="ignore"):
            for kind, a, b in self.tests:
                if kind == "never":
                    return np.zeros(len(lo), bool)
                alo, ahi = a.interval(lo, hi)
                if kind == "nonzero":
                    ok &= (alo > 0) | (ahi < 0)
                elif kind == "positive":
                    ok &= alo > 0
                elif kind == "unit":
                    ok &= (alo > -1) & (ahi < 1)
                elif kind == "wrap":
                    # jumps at odd multiples of pi: smooth when [alo, ahi] lies inside
                    # one branch ((2n - 1) pi, (2n + 1) pi), with a margin
                    na = np.floor((alo / math.pi + 1) / 2 - WRAP_MARGIN)
                    nb = np.floor((ahi / math.pi + 1) / 2 + WRAP_MARGIN)
                    ok &= (na == nb) & (np.abs(alo) < 1e9) & (np.abs(ahi) < 1e9)
                elif kind == "atan2":
                    xlo, xhi = b.interval(lo, hi)
                    ok &= (xlo > 0) | (alo > 0) | (ahi < 0)
        return ok


def _mean_value(prog, grads, lo, hi):
    """Mean-value form: g(c) + sum_i g_i(X) (X_i - c_i), rigorous."""
    c = (lo + hi) / 2
    flo, fhi = prog.interval(c, c)
    acc = (flo, fhi)
    for i, gp in enumerate(grads):
        glo, ghi = gp.interval(lo, hi)
        dlo = iv.round_down(lo[:, i] - c[:, i])
        dhi = iv.round_up(hi[:, i] - c[:, i])
        dlo = np.minimum(dlo, 0.0)
        dhi = np.maximum(dhi, 0.0)
        acc = iv.add_intervals(acc, iv.mul_intervals((glo, ghi), (dlo, dhi)))
    return acc


def _try_interval(g: sympy.Expr, problem: ModeProblem, out: _Outcome, role: str,
                  options: LyapunovOptions, deadline: float) -> None:
    """Branch-and-bound for g < 0 away from the equilibrium (with the local box closed
    by the Hessian) or, failing a local argument, for g <= 0."""
    want_definite = out.definite == "unknown"
    try:
        local = _local_closure(g, problem)
    except (iv.UnsupportedExpression, TypeError, ValueError):
        local = None
    strict = want_definite and local is not None
    if want_definite and local is None:
        out.tried.append("interval: no local argument at the equilibrium (g(x*) != 0, "
                         "grad g(x*) != 0, or Hessian not negative definite)")
        if out.semi != "unknown":
            return
    try:
        bb = _branch_and_bound(g, problem, strict, local[0] if local else None,
                               options.max_boxes, deadline)
    except iv.UnsupportedExpression as exc:
        out.tried.append(f"interval: {exc}")
        return
    cert = {"boxes": bb.boxes, "rounding": "outward (numpy.nextafter)"}
    if local:
        cert.update(local[1])
    if bb.proved:
        if strict:
            out.prove_definite("interval branch-and-bound", cert)
        else:
            out.prove_semi("interval branch-and-bound", cert)
        return
    out.tried.append(f"interval branch-and-bound ({'g < 0' if strict else 'g <= 0'}): "
                     f"{bb.reason} after {bb.boxes} boxes, {100 * bb.fraction:.4g}% of the "
                     "domain (by volume) proved")
    for pt in bb.candidates:
        kind, val = _confirm(problem, g, pt, want_definite)
        if kind == "semi":
            out.falsify_semi(_point_dict(problem, pt), val)
            return
        if kind == "definite":
            out.falsify_definite(_point_dict(problem, pt), val)


# --------------------------------------------------------------------------- falsify

def _try_falsify(g: sympy.Expr, problem: ModeProblem, out: _Outcome, options, deadline,
                 role: str) -> None:
    try:
        prog = iv.compile_program(g, problem.variables)
    except iv.UnsupportedExpression as exc:
        out.tried.append(f"falsification: {exc}")
        return
    lo, hi = problem.lo, problem.hi
    n = len(lo)
    rng = np.random.default_rng(options.seed)
    pts = [lo + (hi - lo) * rng.random((max(1, options.samples), n))]
    if n <= 10:
        corners = np.array(list(itertools.product(*[(l, h) for l, h in zip(lo, hi)])))
        pts.append(corners)
    pts = np.concatenate(pts)
    vals = prog.numeric(pts)
    vals = np.where(np.isfinite(vals), vals, -np.inf)
    order = np.argsort(-vals)[:LOCAL_SEARCHES]
    best = float(vals[order[0]]) if len(order) else -math.inf
    cands = [pts[k] for k in order]
    if time.perf_counter() < deadline and len(cands):
        found = _local_search(prog, np.array(cands), lo, hi, rng, deadline)
        cands += list(found)
        fv = prog.numeric(found)
        if np.any(np.isfinite(fv)):
            best = max(best, float(np.nanmax(fv)))
    cands.sort(key=lambda x: -prog.numeric(np.asarray(x)[None, :])[0])
    for x in cands[:4]:
        kind, val = _confirm(problem, g, x, False)
        if kind == "semi":
            out.falsify_semi(_point_dict(problem, x), val)
            out.tried.append(f"falsification: {'V' if role == 'V' else 'V-dot'} > 0 found "
                             "by sampling and re-evaluated with mpmath")
            return
    name = "-V" if role == "V" else "V-dot"
    out.tried.append(f"falsification: {len(pts)} samples + local search, max {name} = "
                     f"{best:.3g}; no violation")


def _local_search(prog, starts: np.ndarray, lo, hi, rng, deadline: float,
                  iterations: int = LOCAL_ITERATIONS) -> np.ndarray:
    """Vectorised pattern search maximising ``prog`` from each start (within the box).

    Each step evaluates every start's axis and random neighbours at once, moves to the
    best one if it improves, and halves the step otherwise.
    """
    x = np.array(starts, dtype=float)
    k, n = x.shape
    width = np.where(hi > lo, hi - lo, 0.0)
    step = np.full(k, 0.1)
    fx = prog.numeric(x)
    fx = np.where(np.isfinite(fx), fx, -np.inf)
    dirs_axis = np.concatenate([np.eye(n), -np.eye(n)])
    for _ in range(iterations):
        if time.perf_counter() > deadline:
            break
        rand = rng.normal(size=(2 * n, n))
        rand /= np.linalg.norm(rand, axis=1, keepdims=True)
        dirs = np.concatenate([dirs_axis, rand])            # (m, n)
        m = len(dirs)
        cand = x[:, None, :] + step[:, None, None] * dirs[None, :, :] * width
        cand = np.clip(cand, lo, hi).reshape(k * m, n)
        fc = prog.numeric(cand).reshape(k, m)
        fc = np.where(np.isfinite(fc), fc, -np.inf)
        j = np.argmax(fc, axis=1)
        better = fc[np.arange(k), j] > fx
        x = np.where(better[:, None], cand.reshape(k, m, n)[np.arange(k), j], x)
        fx = np.where(better, fc[np.arange(k), j], fx)
        step = np.where(better, step, step / 2)
        if np.all(step < 1e-9):
            break
    return x


# --------------------------------------------------------------------------- driver

def _analyze(g: sympy.Expr, problem: ModeProblem, options: LyapunovOptions, role: str,
             deadline: float) -> _Outcome:
    """Decide g <= 0 and g < 0 away from the equilibrium on the box."""
    out = _Outcome()
    if not problem.variables:
        val = float(g) if g.is_number else math.nan
        if val < 0:
            out.prove_definite("constant", {"value": val})
        elif val == 0:
            out.prove_semi("constant", {"value": 0.0})
        elif val > 0:
            out.falsify_semi({}, val)
        return out
    methods = options.methods
    ignored = _ignored_variables(g, problem)
    if ignored:
        _refute_definite_along(g, problem, ignored, out, role)

    def run(name, fn, *args):
        # a failing method decides nothing; the others still run
        try:
            fn(*args)
        except (KeyboardInterrupt, MemoryError):
            raise
        except Exception as exc:  # noqa: BLE001 - reported in `tried`
            out.tried.append(f"{name}: failed ({type(exc).__name__}: {exc})")

    if "sign" in methods:
        run("sign analysis", _try_sign, g, problem, out, role)
        if out.done:
            return out
    if "quadratic" in methods:
        run("quadratic form", _try_quadratic, g, problem, out, role)
        if out.done:
            return out
    if "falsify" in methods and out.semi == "unknown":
        run("falsification", _try_falsify, g, problem, out, options, deadline, role)
        if out.done:
            return out
    if "sos" in methods and out.definite == "unknown" and time.perf_counter() < deadline \
            and not ignored:
        # (SOS's reference function covers only the variables g depends on)
        run("SOS", _try_sos, g, problem, out, True, deadline)
        if out.semi == "unknown" and time.perf_counter() < deadline and \
                out.definite == "unknown":
            run("SOS", _try_sos, g, problem, out, False, deadline)
        if out.done:
            return out
    if "interval" in methods and (out.definite == "unknown" or out.semi == "unknown"):
        run("interval", _try_interval, g, problem, out, role, options, deadline)
    return out


def _ignored_variables(g: sympy.Expr, problem: ModeProblem) -> list[sympy.Symbol]:
    """Equilibrium variables (with a proper interval) that ``g`` does not depend on."""
    return [x for x in problem.eq_vars
            if not g.has(x) and problem.box[x][0] < problem.box[x][1]]


def _refute_definite_along(g: sympy.Expr, problem: ModeProblem, ignored, out: _Outcome,
                           role: str) -> None:
    """g does not see ``ignored``: g(x* + s e_y) = g(x*), so g < 0 away from x* fails
    where g(x*) = 0 (exactly) -- recorded as a definite counterexample."""
    y = ignored[0]
    lo, hi = problem.box[y]
    c = float(problem.x_star[y])
    far = hi if hi - c >= c - lo else lo
    values = []
    for x in problem.variables:
        if x == y:
            values.append(sympy.Rational(Fraction((c + far) / 2)))
        elif x in problem.x_star:
            values.append(problem.x_star[x])
        else:
            a, b = problem.box[x]
            values.append(sympy.Rational(Fraction((a + b) / 2)))
    exact = _exact_value(g, problem, values)
    name = "V" if role == "V" else "V-dot"
    if exact is not None and exact >= 0:
        out.falsify_definite({str(x): float(v) for x, v in zip(problem.variables, values)},
                             float(exact))
        out.tried.append(f"{name} does not depend on {y}: it vanishes on the line through "
                         f"x* along {y}, not only at the equilibrium")
    else:
        out.tried.append(f"{name} does not depend on {', '.join(map(str, ignored))}: not "
                         "definite in it unless it is negative at x*")


def _lasalle(problem: ModeProblem, out: _Outcome) -> str:
    """Largest invariant set in {V-dot = 0}: shown to be the equilibrium, or not.

    Each piece {u_1 = ... = u_k = 0} of the zero set (from the sign analysis) is
    refined by the conditions d/dt u_i = 0 that a trajectory staying in it must meet,
    until it is empty, the equilibrium, a point that is not an equilibrium of the flow,
    or nothing new follows (not shown).
    """
    pieces = out.zero_pieces
    if pieces is None:
        res = _sign_analysis(problem.vdot, problem)
        if res is None:
            return "not shown: {V-dot = 0} could not be described"
        pieces = res[1]
    ctx = _SignCtx(problem)
    steps: list[str] = []
    work = [tuple(p) for p in pieces]
    budget = MAX_PIECES
    while work:
        budget -= 1
        if budget < 0:
            return "not shown: too many pieces"
        atoms = tuple(work.pop())
        for _ in range(len(problem.variables) + 2):
            r = _solve_piece(atoms, problem, ctx)
            if r[0] == "empty":
                break
            if r[0] == "point":
                if _is_equilibrium(problem, r[1]):
                    break
                rates_at = [problem.rates.get(v, sympy.S.Zero).xreplace(r[1])
                            for v in problem.variables]
                if any(_nonzero(e, problem, r[1]) for e in rates_at):
                    break   # a point that is not an equilibrium is not invariant
                return ("not shown: {V-dot = 0} contains another equilibrium "
                        + ", ".join(f"{k} = {v}" for k, v in r[1].items()))
            sub = r[1]
            added: list = []
            split = None
            dead = False
            for a in atoms:
                h = lie_derivative(a, problem.rates)
                if sub:
                    h = h.xreplace(sub)
                h = _simplify(h, thorough=_ops(h) <= FU_MAX_OPS)
                if h == 0:
                    continue
                z = _zeros_of(h, ctx)
                if () in z:
                    continue         # d/dt u may vanish on the whole piece
                if not z:
                    dead = True      # d/dt u != 0 on the piece: nothing stays in it
                    steps.append(f"on {_describe(atoms)}: d/dt({a}) = {h} != 0")
                    break
                if len(z) == 1:
                    fresh = [c for c in z[0] if c not in atoms and c not in added]
                    if fresh:
                        added += fresh
                        steps.append(f"on {_describe(atoms)}: d/dt({a}) = {h}")
                elif split is None:
                    split = z
            if dead:
                break
            if not added and split is not None:
                for conj in split:
                    work.append(atoms + tuple(c for c in conj if c not in atoms))
                break
            if not added:
                return (f"not shown: {{V-dot = 0}} contains {_describe(atoms)}, which may "
                        "hold an invariant set other than the equilibrium")
            atoms = atoms + tuple(added)
        else:
            return "not shown: iteration limit"
    zero = " or ".join(map(_describe, pieces)) if pieces else "the equilibrium"
    reason = "; ".join(steps[:4]) if steps else "no trajectory stays in it"
    return (f"shown: {{V-dot = 0}} = {zero}; {reason}; so the largest invariant set in "
            "it is the equilibrium")


def _nonzero(e: sympy.Expr, problem: ModeProblem, at) -> bool:
    if e.is_number:
        return e != 0
    box = dict(problem.box)
    for v, s in at.items():
        box[v] = (float(s), float(s))
    lo, hi = _box_interval(e, box)
    return lo > 0 or hi < 0


def _value_at_equilibrium(v: sympy.Expr, problem: ModeProblem):
    """V at the equilibrium, for every value of the free variables (t, registers with a
    domain, ``free`` coordinates): ("zero",), ("nonzero", point, value) with a point of
    the domain where V(x*) != 0 for certain, or ("unknown", why)."""
    v0 = v.xreplace(problem.x_star)
    if v0.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        return ("unknown", "V is undefined at x*")
    if v0 == 0 or _identically_zero(v0):
        return ("zero",)
    free = [x for x in problem.variables if x not in problem.x_star]
    try:
        prog = iv.compile_program(v0, free)
    except iv.UnsupportedExpression as exc:
        return ("unknown", str(exc))
    lo = np.array([problem.box[x][0] for x in free])
    hi = np.array([problem.box[x][1] for x in free])
    rng = np.random.default_rng(0)
    points = [(lo + hi) / 2]
    if free and len(free) <= 4:
        points += [np.array(c) for c in itertools.product(*zip(lo, hi))]
    points += list(lo + (hi - lo) * rng.random((INVERSE_SAMPLES, len(free))))
    for p in points:
        val = certain_value(prog, p)
        if val is not None and val != 0:
            full = dict(zip(free, p))
            point = {str(x): float(problem.x_star[x]) if x in problem.x_star
                     else float(full[x]) for x in problem.variables}
            return ("nonzero", point, float(val))
    return ("unknown", f"V(x*) = {v0} is not certainly 0 nor certainly non-zero")


def _mode_result(automaton: HybridAutomaton, mode: str, options: LyapunovOptions,
                 candidate: sympy.Expr | None = None, extra_cert: dict | None = None,
                 method_prefix: str = "") -> LyapunovResult:
    t0 = time.perf_counter()
    try:
        problem = build_problem(automaton, mode, options, candidate)
    except (ValueError, iv.UnsupportedExpression, TypeError) as exc:
        return LyapunovResult(mode=mode, verdict="unknown", property="none", method="",
                              vdot="", tried=(f"setup: {exc}",),
                              seconds=time.perf_counter() - t0)
    t1 = time.perf_counter()       # the budget is for the provers, not the set-up
    deadline = t1 + options.seconds
    notes = list(problem.notes)
    # V positive definite (as -V negative definite); V(x*) must be 0
    v = problem.v
    at_star = _value_at_equilibrium(v, problem)
    if at_star[0] == "zero":
        pd = _analyze(-v, problem, options, "V", t1 + options.seconds / 3)
    else:
        pd = _Outcome()
        if at_star[0] == "nonzero":
            _, point, value = at_star
            pd.falsify_definite(point, -value)
            pd.tried.append(f"V(x*) = {value:.6g} != 0 (certain): V is not positive "
                            "definite around the declared equilibrium (give the "
                            "equilibrium or error coordinates where V vanishes)")
        else:
            pd.tried.append(f"V(x*) was not shown to be 0 ({at_star[1]}); V is not "
                            "proved positive definite")
    vd_options = options
    if pd.definite == "falsified":
        # the verdict is decided; only the cheap methods describe V-dot
        vd_options = replace(options, methods=tuple(m for m in options.methods
                                                    if m in ("sign", "quadratic", "falsify")))
    vd = _analyze(problem.vdot, problem, vd_options, "Vdot", deadline)
    if vd.definite == "proved":
        prop, method, cert = "negative_definite", vd.method_definite, vd.cert_definite
    elif vd.semi == "proved":
        prop, method, cert = "negative_semidefinite", vd.method_semi, vd.cert_semi
    else:
        prop, method, cert = "none", "", {}
    lasalle = None
    if prop == "negative_semidefinite":
        try:
            lasalle = _lasalle(problem, vd)
        except (TypeError, ValueError, iv.UnsupportedExpression, sympy.PolynomialError) as exc:
            lasalle = f"not shown: {type(exc).__name__}"
    ce = ce_of = None
    ce_val = v_val = None
    if vd.semi == "falsified":
        verdict, ce, ce_of = "falsified", vd.ce_semi, "Vdot"
        method = method or "counterexample"
    elif pd.definite == "falsified":
        verdict, ce, ce_of = "falsified", pd.ce_definite, "V"
        method = method or "counterexample"
    elif pd.definite == "proved" and prop != "none":
        verdict = "proved"
    else:
        verdict = "unknown"
    tried = list(dict.fromkeys([f"V: {t}" for t in pd.tried] +
                               [f"V-dot: {t}" for t in vd.tried]))
    obstacles = list(problem.obstacles)
    if problem.v.has(T):
        obstacles.append("V depends on t: a proof of stability also needs W(x) <= "
                         "V(t, x) for all t >= 0 with W positive definite, which is not "
                         "checked; write V without t")
    if verdict == "proved" and obstacles:
        verdict = "unknown"
    if verdict == "falsified":
        why = _counterexample_does_not_count(problem, ce)
        if why:
            tried.append(f"counterexample {', '.join(f'{k}={v:.4g}' for k, v in ce.items())}"
                         f" not counted: {why}")
            verdict, ce, ce_of, method = "unknown", None, None, ""
    if ce is not None and ce:
        pt = [ce[str(x)] for x in problem.variables]
        ce_val = _certain_float(problem.vdot, problem, pt)
        v_val = _certain_float(problem.v, problem, pt)
    if vd.definite == "falsified" and prop == "negative_semidefinite" and vd.ce_definite:
        tried.append("V-dot: negative definite refuted at " + ", ".join(
            f"{k}={v:.4g}" for k, v in vd.ce_definite.items()) + " (V-dot = 0 there)")
    certificate = dict(cert)
    if pd.definite == "proved":
        certificate["positive_definite"] = {"method": pd.method_definite,
                                            **_jsonable(pd.cert_definite)}
    if extra_cert:
        certificate.update(extra_cert)
    return LyapunovResult(
        mode=mode, verdict=verdict, property=prop,
        method=(method_prefix + method) if method else method_prefix.rstrip(": "),
        vdot=problem.vdot_display, positive_definite=pd.definite, lasalle=lasalle,
        counterexample=ce, vdot_at_counterexample=ce_val, certificate=_jsonable(certificate),
        tried=tuple(tried), seconds=time.perf_counter() - t0,
        coordinates=problem.coordinates, lyapunov=str(problem.v),
        counterexample_of=ce_of, v_at_counterexample=v_val,
        domain={str(x): [float(a), float(b)] for x, (a, b) in problem.box.items()},
        equilibrium={str(x): float(val) for x, val in problem.x_star.items()},
        notes=tuple(notes), obstacles=tuple(obstacles))


def _counterexample_does_not_count(problem: ModeProblem, ce: Mapping[str, float]):
    """Why a point where V or V-dot violates its inequality is no counterexample for
    the automaton, or None: it must be a state of the mode (error coordinates shown to
    be coordinates, and closing, so that the point is a state and not a pairing of
    coordinates with free original variables no state has) inside its invariant."""
    if not problem.coordinates_valid:
        return "the error coordinates are not shown to be a change of coordinates"
    if problem.coordinates is not None and not problem.closes:
        return ("the error dynamics do not close: the point pairs error coordinates with "
                "original variables that no state may have")
    if problem.invariant is None or problem.invariant is sympy.true:
        return None
    inv = problem.invariant
    missing = inv.free_symbols - set(problem.variables)
    if missing:
        return ("the invariant depends on " + ", ".join(sorted(map(str, missing)))
                + ", which the point does not give")
    try:
        prog = iv.compile_program(inv, problem.variables)
        pt = np.array([[ce[str(x)] for x in problem.variables]])
        vals = [None] * len(prog.ops)
        with np.errstate(all="ignore"):
            for k, op in enumerate(prog.ops):
                vals[k] = prog._interval_op(op, vals, pt, pt, 1)
        may_true, may_false = vals[prog.root]
    except (iv.UnsupportedExpression, TypeError, ValueError, KeyError):
        return "the invariant could not be evaluated there"
    if bool(np.all(may_true)) and not bool(np.any(may_false)):
        return None
    return "it is not certainly inside the mode's invariant"


def _certain_float(expr: sympy.Expr, problem: ModeProblem, point) -> float | None:
    """``expr`` at a point when its value is certain (see :func:`certain_value`)."""
    try:
        val = certain_value(iv.compile_program(expr, problem.variables), point)
    except iv.UnsupportedExpression:
        return None
    return float(val) if val is not None else None


# =========================================================================== synthesis

def _mode_vars_and_flow(automaton, mode_name, options):
    mode = automaton.mode(mode_name)
    consts = {symbol(n): _exact(v) for n, v in zip(automaton.parameter_names,
                                                   automaton.parameter_values)}
    box = options.domain_for(mode_name)
    for r, d in zip(automaton.registers, automaton.register_defaults):
        consts[symbol(r)] = _exact(box[r][0]) if r in box and box[r][0] == box[r][1] \
            else _exact(d)
    free = options.free_for(mode_name)
    eq = options.equilibrium_for(mode_name)
    state = [symbol(x) for x in automaton.state if x not in free]
    flow = [_rationalize(iv.normalize_functions(automaton.expand(e)).xreplace(consts))
            for x, e in zip(automaton.state, mode.flow) if x not in free]
    center = [eq.get(str(x), sympy.S.Zero) for x in state]
    return state, flow, center


def _synthesize(automaton, mode_name, options):
    """A candidate V for a mode without one: (V, certificate, method) or (None, info)."""
    state, flow, center = _mode_vars_and_flow(automaton, mode_name, options)
    a = syn.linear_flow_matrix(flow, state, center)
    if a is not None and options.synthesize in ("auto", "quadratic"):
        cert = syn.quadratic_lyapunov(a)
        if cert is None:
            return None, {"synthesis": "the mode is linear but A is not Hurwitz: no "
                          "quadratic Lyapunov function exists",
                          "A": [[float(x) for x in row] for row in a],
                          "eigenvalues": [str(complex(z)) for z in
                                          np.linalg.eigvals(np.array(a, dtype=float))]}
        v = syn.quadratic_expression(cert.p, state, center)
        return v, {"synthesis": "quadratic (Lyapunov equation)", **cert.summary()}
    if options.synthesize in ("auto", "sos"):
        shift = {x: x + sympy.nsimplify(c) for x, c in zip(state, center)}
        fs = [sympy.expand(f.xreplace(shift)) for f in flow]
        for deg in (2, 4):
            v = syn.sos_lyapunov(fs, state, deg)
            if v is not None:
                v = v.xreplace({x: x - sympy.nsimplify(c) for x, c in zip(state, center)})
                return sympy.expand(v), {"synthesis": f"SOS polynomial of degree {deg}"}
        return None, {"synthesis": "no SOS Lyapunov function of degree 2 or 4 found"}
    return None, {"synthesis": f"synthesize={options.synthesize} does not apply "
                  "(the mode is not linear)"}


def _switched_result(automaton, modes, options) -> LyapunovResult | None:
    t0 = time.perf_counter()
    mats, names = [], []
    var0 = center0 = None
    for m in modes:
        state, flow, center = _mode_vars_and_flow(automaton, m, options)
        a = syn.linear_flow_matrix(flow, state, center)
        if a is None:
            continue
        if var0 is None:
            var0, center0 = state, center
        elif state != var0 or center != center0:
            continue
        mats.append(a)
        names.append(m)
    label = f"{options.switched}({','.join(names)})"
    if len(mats) < 1:
        return LyapunovResult(mode=label, verdict="unknown", property="none",
                              method=f"switched={options.switched}", vdot="",
                              tried=("no linear modes to combine",),
                              seconds=time.perf_counter() - t0)
    if options.switched == "common":
        res = syn.common_quadratic_lyapunov(mats)
        if res.found:
            v = syn.quadratic_expression(res.p, var0, center0)
            return LyapunovResult(
                mode=label, verdict="proved", property="negative_definite",
                method="common quadratic Lyapunov function (LMI, exact re-check)",
                vdot="", positive_definite="proved", certificate=_jsonable(res.summary()),
                seconds=time.perf_counter() - t0, lyapunov=str(v),
                notes=("V = x^T P x decreases along every listed mode: stable under "
                       "arbitrary switching",))
        if res.dual is not None:
            return LyapunovResult(
                mode=label, verdict="falsified", property="none",
                method="common quadratic Lyapunov function: dual certificate (exact)",
                vdot="", positive_definite="unknown",
                certificate=_jsonable(res.summary()), seconds=time.perf_counter() - t0,
                notes=("no common quadratic Lyapunov function exists for these modes "
                       "(this alone does not show instability under switching)",))
        return LyapunovResult(mode=label, verdict="unknown", property="none",
                              method="common quadratic Lyapunov function", vdot="",
                              certificate=_jsonable(res.summary()),
                              tried=(res.message,), seconds=time.perf_counter() - t0)
    # multiple quadratic Lyapunov functions with the S-procedure
    smodes, surfaces, skipped = _switched_structure(automaton, names, mats, var0, center0)
    res = syn.multiple_quadratic_lyapunov(smodes, surfaces)
    cert = _jsonable(res.summary())
    if skipped:
        cert["skipped"] = skipped
    verdict = "proved" if res.found else "unknown"
    return LyapunovResult(
        mode=label, verdict=verdict, property="negative_definite" if res.found else "none",
        method="multiple quadratic Lyapunov functions (S-procedure, exact re-check)",
        vdot="", positive_definite="proved" if res.found else "unknown", certificate=cert,
        tried=() if res.found else (res.message,), seconds=time.perf_counter() - t0)


def _quadratic_or_linear(expr, variables):
    """('quadratic', M) or ('linear', c) of a homogeneous form, else None (exact)."""
    m = syn.quadratic_form_matrix(expr, variables)
    if m is not None and any(x != 0 for row in m for x in row):
        return "quadratic", m
    row = syn.linear_flow_matrix([expr], variables)
    if row is not None:
        return "linear", row[0]
    return None


def _switched_structure(automaton, names, mats, variables, center):
    """Regions (S-procedure terms) and switching surfaces of the linear modes."""
    from fractions import Fraction as F
    n = len(variables)
    shift = {x: x + sympy.nsimplify(c) for x, c in zip(variables, center)}
    consts = {symbol(p): _exact(v) for p, v in zip(automaton.parameter_names,
                                                   automaton.parameter_values)}
    consts.update({symbol(r): _exact(d) for r, d in zip(automaton.registers,
                                                       automaton.register_defaults)})

    def norm(e):
        return sympy.expand(_rationalize(automaton.expand(e).xreplace(consts)).xreplace(shift))

    def outer(a, b):
        return [[(a[i] * b[j] + a[j] * b[i]) / 2 for j in range(n)] for i in range(n)]

    regions: dict[str, list] = {m: [] for m in names}
    skipped = []
    for m in names:
        linear = []
        for k in automaton.transitions_from(m):
            tr = automaton.transitions[k]
            if tr.provided is not None:
                continue
            form = _quadratic_or_linear(norm(tr.guard.function), variables)
            if form is None:
                skipped.append(f"guard of {tr.name}: not a homogeneous form")
                continue
            if form[0] == "quadratic":
                regions[m].append(form[1])
            else:
                linear.append(form[1])
        inv = automaton.mode(m).invariant
        if inv is not None:
            for rel in (inv.args if isinstance(inv, sympy.And) else (inv,)):
                if not isinstance(rel, (sympy.GreaterThan, sympy.StrictGreaterThan,
                                        sympy.LessThan, sympy.StrictLessThan)):
                    skipped.append(f"invariant of {m}: {rel}")
                    continue
                e = rel.lhs - rel.rhs if isinstance(rel, (sympy.GreaterThan,
                                                          sympy.StrictGreaterThan)) \
                    else rel.rhs - rel.lhs
                form = _quadratic_or_linear(norm(e), variables)
                if form is None:
                    skipped.append(f"invariant of {m}: {rel}")
                elif form[0] == "quadratic":
                    regions[m].append(form[1])
                else:
                    linear.append(form[1])
        for a, b in itertools.combinations(linear, 2):
            regions[m].append(outer(a, b))
    smodes = [syn.SwitchedMode(m, a, tuple(regions[m])) for m, a in zip(names, mats)]
    amap = dict(zip(names, mats))
    surfaces = []
    eye = [[F(int(i == j)) for j in range(n)] for i in range(n)]
    for tr in automaton.transitions:
        if tr.source not in amap or tr.target not in amap:
            continue
        gexpr = norm(tr.guard.function)
        form = _quadratic_or_linear(gexpr, variables)
        if form is None:
            skipped.append(f"switch {tr.name}: guard not a homogeneous form")
            continue
        if form[0] == "quadratic":
            g = form[1]
            a = amap[tr.source]
            ga = syn._matmul(g, a)
            crossing = [[-(ga[i][j] + ga[j][i]) for j in range(n)] for i in range(n)]
            # a guard (a.x)(b.x): one surface per line (Finsler), far less lossy
            pieces = [g]
            try:
                _, facs = sympy.factor_list(gexpr, *variables)
                lines = [f for f, _ in facs if sympy.Poly(f, *variables).total_degree() == 1]
                if lines and sum(k for _, k in facs) == 2 and len(lines) == len(facs):
                    pieces = []
                    for f in lines:
                        c = syn.linear_flow_matrix([f], variables)[0]
                        pieces.append([[c[i] * c[j] for j in range(n)] for i in range(n)])
            except (sympy.PolynomialError, TypeError):
                pass
        else:
            c = form[1]
            pieces = [[[c[i] * c[j] for j in range(n)] for i in range(n)]]
            crossing = None
        reset = dict(tr.reset)
        r = []
        ok = True
        for x in variables:
            if str(x) in reset:
                row = syn.linear_flow_matrix([norm(reset[str(x)])], variables)
                if row is None:
                    ok = False
                    break
                r.append(row[0])
            else:
                r.append(eye[variables.index(x)])
        if not ok:
            skipped.append(f"switch {tr.name}: reset not linear")
            continue
        for k, g in enumerate(pieces):
            label = tr.name if len(pieces) == 1 else f"{tr.name}[{k + 1}]"
            surfaces.append(syn.SwitchSurface(label, tr.source, tr.target, g, r, crossing))
    return smodes, surfaces, skipped


# =========================================================================== entry

def _guarded_mode_result(automaton, mode, options, **kw) -> LyapunovResult:
    """A mode's result; an unexpected failure makes it ``unknown`` (never a proof)."""
    t0 = time.perf_counter()
    try:
        return _mode_result(automaton, mode, options, **kw)
    except (ModelError, KeyboardInterrupt, MemoryError):
        raise
    except Exception as exc:  # noqa: BLE001 - reported in the result
        return LyapunovResult(mode=mode, verdict="unknown", property="none", method="",
                              vdot="", tried=(f"analysis failed: {type(exc).__name__}: "
                                              f"{exc}",),
                              seconds=time.perf_counter() - t0)


def check_lyapunov(automaton: HybridAutomaton,
                   options: LyapunovOptions | None = None) -> tuple[LyapunovResult, ...]:
    """The Lyapunov verdict of every checked mode (and of the switched certificate).

    Parameters
    ----------
    automaton : HybridAutomaton
    options : LyapunovOptions, optional
        Default: :func:`lyapunov_options` of the automaton's ``checks.lyapunov``.

    Returns
    -------
    tuple of LyapunovResult
        One per checked mode, in the order of ``modes`` (default: every mode with a
        lyapunov, plus with ``synthesize`` every mode without), then one for
        ``switched`` if requested.

    Raises
    ------
    ModelError
        For bad options (see :func:`lyapunov_options`), or a listed mode without a
        candidate when nothing can supply one.
    """
    if options is None:
        options = lyapunov_options(automaton)
    if options.modes is not None:
        modes = list(options.modes)
    else:
        modes = [m.name for m in automaton.modes
                 if m.lyapunov is not None or options.synthesize != "off" or
                 (options.coordinates_for(m.name) is not None and
                  options.coordinates_for(m.name).lyapunov is not None)]
    results = []
    for m in modes:
        mode = automaton.mode(m)
        spec = options.coordinates_for(m)
        has = mode.lyapunov is not None or (spec is not None and spec.lyapunov is not None)
        if has:
            results.append(_guarded_mode_result(automaton, m, options))
            continue
        if options.synthesize == "off":
            raise _err(automaton, "modes", f"mode {m!r} has no lyapunov candidate; give "
                       "one (modes.{m}.lyapunov) or set synthesize: auto")
        t0 = time.perf_counter()
        v, info = _synthesize(automaton, m, options)
        if v is None:
            linear = "not Hurwitz" in info.get("synthesis", "")
            results.append(LyapunovResult(
                mode=m, verdict="falsified" if linear else "unknown", property="none",
                method="synthesis", vdot="", certificate=_jsonable(info),
                tried=(info.get("synthesis", ""),), seconds=time.perf_counter() - t0))
            continue
        r = _guarded_mode_result(automaton, m, options, candidate=v, extra_cert=info,
                                 method_prefix="synthesized V; ")
        results.append(replace(r, seconds=time.perf_counter() - t0))
    if options.switched != "none":
        sw = _switched_result(automaton, modes, options)
        if sw is not None:
            results.append(sw)
    return tuple(results)
