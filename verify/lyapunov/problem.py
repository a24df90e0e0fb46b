"""One mode ready for the provers (:class:`ModeProblem`): V, V-dot, variables, box,
equilibrium, invariant, with exact constants.
"""
from __future__ import annotations

__all__ = ['ModeProblem', 'exact_parameters', 'build_problem']

import math
from dataclasses import dataclass
from typing import Mapping, TYPE_CHECKING

import numpy as np
import sympy

from hybrid.model import symbol

from .. import interval as iv
from .coordinates import _check_inverse
from .evaluation import _cond_state
from .registers import register_values, registers_in
from .simplify import _exact, _ops, _rationalize, _simplify, lie_derivative, polynomial_degree_bound, tree_size
from .tuning import DEFAULT_HALF_WIDTH, DISPLAY_MAX_OPS, EXACT_PARAMETER_MAX_OPS, MAX_DEGREE, MAX_TREE_NODES, T

if TYPE_CHECKING:
    from hybrid.model import HybridAutomaton
    from .options import LyapunovOptions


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
    #: With error coordinates: {"state": {x: expression in z and kept variables},
    #: "phi": {z: expression in x}} to map a point back to a state (see
    #: :func:`verify.lyapunov.evaluation._counterexample_does_not_count`).
    realize: dict | None = None
    #: The analysis variables' rates before parameter and register values were
    #: substituted, and those values: who needs the rates for other parameter values
    #: (the convergence check) finds here which values they depend on.
    symbolic_rates: dict[sympy.Symbol, sympy.Expr] | None = None
    constants: dict[sympy.Symbol, sympy.Expr] | None = None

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
    known = register_values(automaton, consts)
    for r, default in zip(automaton.registers, automaton.register_defaults):
        if r in box_names:
            lo, hi = box_names[r]
            if lo == hi:
                consts[symbol(r)] = _exact(lo)
            else:
                wvars.append(symbol(r))
        elif known.value(r) is not None:
            consts[symbol(r)] = known.value(r)
        else:
            # no single value: the default stands in so that the analysis can run,
            # and the verdict can be neither proved nor falsified (below)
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
    # What the proof is about: V and the rates of its variables (in error coordinates
    # when given).  A register with no single value that is still in them (it did not
    # cancel, as the obstacle's position does in the distance to it) leaves the proof
    # about its default only.
    register_gap = known.reason(
        r for r in registers_in(automaton, [v, *rates.values()], expand=False)
        if r not in box_names)
    if register_gap:
        obstacles.append(register_gap)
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
        invariant=None if invariant is None else _rationalize(invariant.xreplace(consts)),
        realize=None if spec is None else _realization(z, phi, inv, state, consts),
        symbolic_rates={x: r for x, r in rates.items() if x in rates_num},
        constants=dict(consts))


def _realization(z, phi, inv, state, consts) -> dict | None:
    """How to get back a state from error coordinates and kept state variables: each
    state variable's expression in them (its inverse, or z_i when phi_i is that
    variable), with phi to check; None when some variable has neither."""
    exprs = {}
    for x in state:
        if x in inv:
            exprs[x] = _rationalize(inv[x].xreplace(consts))
        else:
            same = [zi for zi, p in zip(z, phi) if p == x]
            exprs[x] = same[0] if same else x      # x itself: kept, or missing
    return {"state": exprs,
            "phi": {zi: _rationalize(p.xreplace(consts)) for zi, p in zip(z, phi)}}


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
