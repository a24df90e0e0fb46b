"""Synthesis of a V for a mode, common and multiple quadratic Lyapunov functions of
switched linear modes.

Modes connected by switching transitions (``switching:``, random instants after a
dwell time) are handed to :mod:`.dwell`: ``switched: common`` then proves stability
under arbitrary switching, ``switched: multiple`` the dwell-time theorem; modes with
guard transitions only keep Branicky's state-dependent argument here.
"""
from __future__ import annotations

__all__ = []

import itertools
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np
import sympy

from hybrid.model import symbol

from .. import interval as iv
from .. import synthesis as syn
from . import dwell as _dwell
from ..synthesis.exact import _matmul, _transpose
from .problem import exact_parameters
from .registers import register_values, registers_in
from .result import LyapunovResult, _jsonable
from .simplify import _exact, _rationalize


def _mode_vars_and_flow(automaton, mode_name, options):
    mode = automaton.mode(mode_name)
    consts = {symbol(n): _exact(v) for n, v in zip(automaton.parameter_names,
                                                   automaton.parameter_values)}
    box = options.domain_for(mode_name)
    known = register_values(automaton, consts)
    for r, d in zip(automaton.registers, automaton.register_defaults):
        # a register with no single value is refused first (_register_gap)
        consts[symbol(r)] = _exact(box[r][0]) if r in box and box[r][0] == box[r][1] \
            else known.value(r) if known.value(r) is not None else _exact(d)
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


def _register_gap(automaton, modes, options) -> str | None:
    """Why the switched theorems cannot take the registers the modes use as numbers:
    a register reset by a transition, started from the state, or given a range."""
    inside = set(modes)
    exprs = []
    for m in modes:
        exprs += [*automaton.mode(m).flow, automaton.mode(m).lyapunov]
    for tr in automaton.transitions:
        if tr.source in inside or tr.target in inside:
            exprs += [tr.guard.function, tr.provided, *(e for _, e in tr.reset)]
    used = registers_in(automaton, exprs)
    ranged = [r for r in used for m in modes
              if r in options.domain_for(m) and options.domain_for(m)[r][0]
              != options.domain_for(m)[r][1]]
    if ranged:
        return (f"register {ranged[0]} has a range in the domain: the switched "
                "theorems need every register fixed (a domain [a, a])")
    known = register_values(automaton, exact_parameters(automaton))
    return known.reason(r for r in used
                        if not any(r in options.domain_for(m) for m in modes))


def _switched_result(automaton, modes, options) -> LyapunovResult | None:
    t0 = time.perf_counter()
    gap = _register_gap(automaton, modes, options)
    if gap:
        return LyapunovResult(mode=f"{options.switched}({','.join(modes)})",
                              verdict="unknown", property="none",
                              method=f"switched={options.switched}", vdot="",
                              tried=(gap,), obstacles=(gap,),
                              seconds=time.perf_counter() - t0)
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
    timed = _dwell.has_switching(automaton, names)
    free = [m for m in names if options.free_for(m)]
    gaps = [f"mode {free[0]} has free variables: the theorems need the whole state"] \
        if timed and free else []
    if options.switched == "common":
        res = syn.common_quadratic_lyapunov(mats)
        if res.found and timed:
            return _dwell.common_switching_result(automaton, names, mats, var0, center0,
                                                  label, t0, res.p, res.summary(), gaps)
        if res.found:
            v = syn.quadratic_expression(res.p, var0, center0)
            return LyapunovResult(
                mode=label, verdict="proved", property="negative_definite",
                method="common quadratic Lyapunov function (LMI, exact re-check)",
                vdot="", positive_definite="proved", certificate=_jsonable(res.summary()),
                seconds=time.perf_counter() - t0, lyapunov=str(v),
                notes=("V = x^T P x decreases along every listed mode: stable under "
                       "arbitrary switching",))
        hint = ()
        if timed:
            hint = ("the switching transitions' dwell times may still give stability: "
                    "`switched: multiple` tries the dwell-time theorem",)
        if res.dual is not None:
            return LyapunovResult(
                mode=label, verdict="falsified", property="none",
                method="common quadratic Lyapunov function: dual certificate (exact)",
                vdot="", positive_definite="unknown",
                certificate=_jsonable(res.summary()), seconds=time.perf_counter() - t0,
                tried=hint,
                notes=("no common quadratic Lyapunov function exists for these modes "
                       "(this alone does not show instability under switching)",))
        return LyapunovResult(mode=label, verdict="unknown", property="none",
                              method="common quadratic Lyapunov function", vdot="",
                              certificate=_jsonable(res.summary()),
                              tried=(res.message, *hint),
                              seconds=time.perf_counter() - t0)
    if timed:
        given, why_not = _given_quadratics(automaton, names, var0, center0)
        return _dwell.dwell_time_result(automaton, names, mats, var0, center0, label, t0,
                                        given, why_not, gaps)
    return _multiple_result(automaton, names, mats, var0, center0, label, t0)


def _uncovered_jumps(automaton, names, skipped) -> list[str]:
    """Jumps the multiple-Lyapunov argument does not cover, in words: switches whose
    condition could not be imposed, transitions to or from modes outside the argument,
    an initial state where a guard of its mode already holds (it jumps off the
    switching surfaces at once)."""
    gaps = [f"{s} (its switching condition is not imposed)" for s in skipped
            if s.startswith("switch ")]
    inside = set(names)
    for tr in automaton.transitions:
        if (tr.source in inside) != (tr.target in inside):
            gaps.append(f"transition {tr.name} leaves the modes {', '.join(names)}")
    init = automaton.initial
    if init.mode in inside:
        point = {symbol(x): v for x, v in zip(automaton.state, init.state)}
        point.update({symbol(p): _exact(v) for p, v in zip(automaton.parameter_names,
                                                           automaton.parameter_values)})
        point.update({symbol(r): start for r, start in zip(automaton.registers,
                                                           init.registers)})
        for k in automaton.transitions_from(init.mode):
            tr = automaton.transitions[k]
            try:
                g = sympy.N(automaton.expand(tr.guard.function).xreplace(point), 30)
            except (TypeError, ValueError):
                continue
            if tr.guard.either:
                continue       # never holds on entry
            if g.is_number and g.is_real and float(g) < 0:
                gaps.append(f"the initial state lies inside the guard of {tr.name} "
                            f"(value {float(g):.3g} < 0): it jumps off the switching "
                            "surfaces at once, which the argument does not cover")
    return gaps



# --------------------------------------------------------------------------- multiple

#: What a proof of ``switched: multiple`` shows, stated with its hypotheses (each is
#: checked exactly before "proved"; see docs/lyapunov.md).
MULTIPLE_THEOREM = (
    "Theorem (multiple Lyapunov functions, Branicky 1998, non-increasing at switches): "
    "let Omega_q be the closure of mode q's region (its invariant, and where none of "
    "its guards without `provided` holds).  If (H1) V_q > 0 on Omega_q minus the "
    "origin, (H2) V_q decreases along mode q there, (H3) V_j(R x) <= V_i(x) wherever a "
    "switch i -> j with reset R can fire (on its guard's surface, in Omega_i, where the "
    "guard is crossed), (H4) no guard of the new mode holds just after a switch (so "
    "every jump is a crossing of its guard's surface), and (H5) every transition of "
    "these modes stays among them with a homogeneous guard and a linear reset, then "
    "along every run that starts in Omega_q with no guard of q holding, V(q, x) = "
    "V_q(x) never increases and, with a|x|^2 <= V_q <= b|x|^2 on Omega_q and "
    "dV_q/dt <= -c|x|^2, |x(t)|^2 <= (b/a) exp(-c t/b) |x(0)|^2 in flow time t: the "
    "origin is globally uniformly stable, and exponentially attractive along runs "
    "whose flow time is unbounded (a run that ends or is Zeno is bounded up to where "
    "it goes, not shown to converge)")


@dataclass
class _ModeGeometry:
    """Where a mode is active: linear forms l with l.x >= 0 and quadratic forms S with
    x^T S x >= 0 on the closure of its region (invariant, unprovided guards)."""

    linear: list = field(default_factory=list)
    quadratic: list = field(default_factory=list)


@dataclass
class _SurfaceGeometry:
    """A switching surface with the guard it comes from: ``guard_linear`` c (the guard
    function is c.x) or ``guard_quadratic`` G (x^T G x, maybe split into lines)."""

    surface: syn.SwitchSurface
    transition: str
    normal: list | None = None
    guard_linear: list | None = None
    guard_quadratic: list | None = None
    #: Crossed in either direction (``when: g == 0``): the side of the surface the
    #: state lies on after the switch, and the direction of crossing, are not known.
    either: bool = False


@dataclass
class _Structure:
    modes: list
    surfaces: list
    geometry: dict
    surface_geometry: list
    guards: dict
    sources: dict
    skipped: list
    #: Transitions whose guard is crossed in either direction (never hold on entry).
    either: frozenset = frozenset()


def _multiple_result(automaton, names, mats, var0, center0, label, t0) -> LyapunovResult:
    """``switched: multiple``: the file's V_i when every mode has a quadratic one, else
    synthesized ones; "proved" only when every hypothesis of the theorem is checked."""
    st = _switched_structure(automaton, names, mats, var0, center0)
    gaps = _uncovered_jumps(automaton, names, st.skipped)
    entry, entry_gaps = _entry_conditions(st, dict(zip(names, mats)), len(var0))
    gaps += entry_gaps
    fixed, why_not = _given_quadratics(automaton, names, var0, center0)
    tried = []
    res = None
    if fixed is not None:
        res = syn.multiple_quadratic_lyapunov(st.modes, st.surfaces, fixed=fixed)
        if not res.found:
            tried.append(f"the file's V_i: {res.message}; synthesizing P_i")
    else:
        tried.append(why_not)
    if res is None or not res.found:
        res = syn.multiple_quadratic_lyapunov(st.modes, st.surfaces)
        if not res.found:
            tried.append(res.message)
    cert = _jsonable(res.summary())
    if st.skipped:
        cert["skipped"] = st.skipped
    found = res.found and not gaps
    if res.found and gaps:
        tried.append("the multiple quadratic functions were found, but "
                     + "; ".join(gaps))
    hyps = []
    if res.found:
        kinds = {"positive": "H1", "flow": "H2", "switch": "H3"}
        hyps = [f"{kinds[c[0]]} {c[1]}: {c[3]}" for c in res.conditions]
        hyps += [f"H4 {e}" for e in entry]
        touching = sum(1 for tr in automaton.transitions
                       if tr.source in names or tr.target in names)
        hyps.append(f"H5 {touching} transition(s), all among {', '.join(names)} with "
                    "homogeneous guards and linear resets; the file's initial state is "
                    "not inside a guard" if not gaps else "H5 not shown")
        cert["hypotheses"] = hyps
    shown = ""
    if res.found:
        shown = "; ".join(
            f"V_{m} = {syn.quadratic_expression(res.p[m], var0, center0)}" for m in names)
    source = ("the file's V_i, " if res.given else "synthesized V_i, ") if res.found \
        else ""
    return LyapunovResult(
        mode=label, verdict="proved" if found else "unknown",
        property="negative_definite" if found else "none",
        method=(f"multiple quadratic Lyapunov functions ({source}Branicky: V_i > 0 and "
                "V_i decreasing on each region, V_j <= V_i at each switch; S-procedure, "
                "exact re-check)"),
        vdot="", positive_definite="proved" if res.found else "unknown", certificate=cert,
        tried=tuple(tried), seconds=time.perf_counter() - t0, lyapunov=shown,
        notes=(MULTIPLE_THEOREM, "every hypothesis was checked exactly: "
               + "; ".join(hyps)) if found else (),
        obstacles=tuple(gaps))


def _given_quadratics(automaton, names, variables, center):
    """({mode: exact P}, "") of the file's V_q = (x-x*)^T P (x-x*), or (None, why)."""
    consts = _constants(automaton)
    shift = {x: x + sympy.nsimplify(c) for x, c in zip(variables, center)}
    out = {}
    for m in names:
        v = automaton.mode(m).lyapunov
        if v is None:
            return None, f"mode {m} has no lyapunov: synthesizing P_i"
        try:
            e = sympy.expand(_rationalize(iv.normalize_functions(
                automaton.expand(v)).xreplace(consts)).xreplace(shift))
        except (TypeError, ValueError):
            return None, f"the lyapunov of {m} could not be read as a quadratic form"
        p = syn.quadratic_form_matrix(e, variables)
        if p is None:
            return None, (f"the lyapunov of {m} is not a homogeneous quadratic form "
                          "around the equilibrium: synthesizing P_i")
        out[m] = p
    return out, ""


def _constants(automaton):
    consts = {symbol(p): _exact(v) for p, v in zip(automaton.parameter_names,
                                                   automaton.parameter_values)}
    known = register_values(automaton, consts)
    consts.update({symbol(r): known.value(r) if known.value(r) is not None else _exact(d)
                   for r, d in zip(automaton.registers, automaton.register_defaults)})
    return consts


def _quadratic_or_linear(expr, variables):
    """('quadratic', M) or ('linear', c) of a homogeneous form, else None (exact)."""
    m = syn.quadratic_form_matrix(expr, variables)
    if m is not None and any(x != 0 for row in m for x in row):
        return "quadratic", m
    row = syn.linear_flow_matrix([expr], variables)
    if row is not None and any(x != 0 for x in row[0]):
        return "linear", row[0]
    return None


def _switched_structure(automaton, names, mats, variables, center) -> _Structure:
    """Regions (S-procedure terms), switching surfaces and guard forms of the modes."""
    n = len(variables)
    shift = {x: x + sympy.nsimplify(c) for x, c in zip(variables, center)}
    consts = _constants(automaton)

    def norm(e):
        return sympy.expand(_rationalize(automaton.expand(e).xreplace(consts)).xreplace(shift))

    def outer(a, b):
        return [[(a[i] * b[j] + a[j] * b[i]) / 2 for j in range(n)] for i in range(n)]

    inside = set(names)
    guards = {}
    for tr in automaton.transitions:
        if tr.source in inside:
            guards[tr.name] = _quadratic_or_linear(norm(tr.guard.function), variables)
    geometry = {m: _ModeGeometry() for m in names}
    regions: dict[str, list] = {m: [] for m in names}
    skipped = []
    for m in names:
        geo = geometry[m]
        for k in automaton.transitions_from(m):
            tr = automaton.transitions[k]
            if tr.provided is not None or tr.guard.either:
                # it may not fire, or fires from both sides: the mode may be on
                # either side of its surface
                continue
            form = guards[tr.name]
            if form is None:
                skipped.append(f"guard of {tr.name}: not a homogeneous form")
                continue
            (geo.quadratic if form[0] == "quadratic" else geo.linear).append(form[1])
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
                else:
                    (geo.quadratic if form[0] == "quadratic" else geo.linear).append(
                        form[1])
        geo.linear = _distinct_directions(geo.linear)
        regions[m] = list(geo.quadratic)
        # a single half-space says nothing to an even (quadratic) form; two of them
        # bound a cone: (a.x)(b.x) >= 0 on it
        regions[m] += [outer(a, b) for a, b in itertools.combinations(geo.linear, 2)]
    smodes = [syn.SwitchedMode(m, a, tuple(regions[m])) for m, a in zip(names, mats)]
    amap = dict(zip(names, mats))
    surfaces, sgeo = [], []
    eye = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    for tr in automaton.transitions:
        if tr.source not in amap or tr.target not in amap:
            continue
        form = guards[tr.name]
        if form is None:
            skipped.append(f"switch {tr.name}: guard not a homogeneous form")
            continue
        gexpr = norm(tr.guard.function)
        reset = dict(tr.reset)
        r = []
        for x in variables:
            if str(x) in reset:
                row = syn.linear_flow_matrix([norm(reset[str(x)])], variables)
                if row is None:
                    r = None
                    break
                r.append(row[0])
            else:
                r.append(eye[variables.index(x)])
        if r is None:
            skipped.append(f"switch {tr.name}: reset not linear")
            continue
        if form[0] == "quadratic":
            g = form[1]
            ga = _matmul(g, amap[tr.source])
            # crossed downwards (g-dot <= 0) unless crossed in either direction
            crossing = None if tr.guard.either else \
                [[-(ga[i][j] + ga[j][i]) for j in range(n)] for i in range(n)]
            # a guard (a.x)(b.x): one surface per line, each handled exactly
            pieces = [(g, None)]
            try:
                _, facs = sympy.factor_list(gexpr, *variables)
                lines = [f for f, _ in facs if sympy.Poly(f, *variables).total_degree() == 1]
                if lines and sum(k for _, k in facs) == 2 and len(lines) == len(facs):
                    pieces = []
                    for f in lines:
                        c = syn.linear_flow_matrix([f], variables)[0]
                        pieces.append(([[c[i] * c[j] for j in range(n)] for i in range(n)],
                                       c))
            except (sympy.PolynomialError, TypeError):
                pass
            for k, (gp, c) in enumerate(pieces):
                label = tr.name if len(pieces) == 1 else f"{tr.name}[{k + 1}]"
                sf = syn.SwitchSurface(label, tr.source, tr.target, gp, r, crossing)
                surfaces.append(sf)
                sgeo.append(_SurfaceGeometry(sf, tr.name, normal=c, guard_quadratic=g,
                                             either=tr.guard.either))
        else:
            c = form[1]
            sf = syn.SwitchSurface(tr.name, tr.source, tr.target,
                                   [[c[i] * c[j] for j in range(n)] for i in range(n)], r)
            surfaces.append(sf)
            sgeo.append(_SurfaceGeometry(sf, tr.name, normal=c, guard_linear=c,
                                         either=tr.guard.either))
    sources = {tr.name: tr.source for tr in automaton.transitions}
    either = frozenset(tr.name for tr in automaton.transitions if tr.guard.either)
    return _Structure(smodes, surfaces, geometry, sgeo, guards, sources, skipped,
                      either)


def _distinct_directions(forms):
    """Linear forms without repeats (a positive multiple of an earlier one says
    nothing new: an invariant and a guard often bound the region by the same line)."""
    out = []
    for f in forms:
        if not any((lam := _proportional(f, g)) is not None and lam > 0 for g in out):
            out.append(f)
    return out


def _dot(a, b):
    return sum((x * y for x, y in zip(a, b)), Fraction(0))


def _quad(m, x):
    return _dot(x, [_dot(row, x) for row in m])


def _proportional(a, b):
    """lambda with a = lambda * b (b != 0), else None (exact; vectors or matrices)."""
    fa = [x for row in a for x in (row if isinstance(row, (list, tuple)) else [row])]
    fb = [x for row in b for x in (row if isinstance(row, (list, tuple)) else [row])]
    k = next((i for i, x in enumerate(fb) if x != 0), None)
    if k is None:
        return None
    lam = Fraction(fa[k]) / Fraction(fb[k])
    return lam if all(x == lam * y for x, y in zip(fa, fb)) else None


def _jump_rays(sg: _SurfaceGeometry, geo: _ModeGeometry, a) -> list:
    """In the plane: the rays of the switching line where the switch can fire (inside
    the closure of the source region, the guard crossed downwards)."""
    v = [row[0] for row in syn.multiple.null_space_basis(sg.normal)]
    rays = []
    for sign in (1, -1):
        x = [sign * c for c in v]
        if any(_dot(l, x) < 0 for l in geo.linear):
            continue
        if any(_quad(s, x) < 0 for s in geo.quadratic):
            continue
        if sg.either:
            pass               # crossed in either direction: every ray qualifies
        elif sg.guard_linear is not None:
            ax = [_dot(row, x) for row in a]
            if _dot(sg.guard_linear, ax) > 0:
                continue       # the guard function increases there: not crossed down
        elif sg.surface.crossing is not None and _quad(sg.surface.crossing, x) < 0:
            continue
        rays.append(x)
    return rays


def _entry_conditions(st: _Structure, amap, n) -> tuple[list[str], list[str]]:
    """(H4) after each switch i -> j, no guard of j holds: (checked, gaps), in words.

    The simulator leaves a crossed surface strictly on the far side (g_s < 0), so a
    guard of j that is -lambda times the crossed one (lambda > 0) does not hold there;
    otherwise, in the plane, the guard is evaluated on the rays where the switch fires
    (it must be > 0 there); a quadratic guard positive on the whole surface never
    holds.  Anything else is a gap (the jump might leave the switching surfaces)."""
    done, gaps = [], []
    for sg in st.surface_geometry:
        sf = sg.surface
        rays = None
        if sg.normal is not None and n == 2:
            rays = _jump_rays(sg, st.geometry[sf.source], amap[sf.source])
        for name, form in st.guards.items():
            if st.sources[name] != sf.target or form is None:
                continue           # a non-homogeneous guard is a gap already
            if name in st.either:
                done.append(f"after {sf.name}, guard of {name}: crossed in either "
                            "direction, it never holds on entry")
                continue
            why = _entry_ok(sg, form, sf.r, n, rays)
            if why is None:
                gaps.append(f"after {sf.name} the guard of {name} may hold at once "
                            "(not shown not to), so the next jump may be off its surface")
            else:
                done.append(f"after {sf.name}, guard of {name}: {why}")
    return done, gaps


#: Why a guard proportional to the crossed one does not hold after the switch.
_PAST = ("= ({lam}) x the crossed guard's function g, and the state lies where g < 0 "
         "just past the surface: > 0 there")


def _entry_ok(sg: _SurfaceGeometry, form, r, n, rays) -> str | None:
    """Why guard ``form`` of the target does not hold just after the switch, or None."""
    kind, m = form
    if sg.either:
        # The side of the crossed surface the state lies on is not known: only the
        # arguments that need no side remain.
        sg = replace(sg, guard_linear=None, guard_quadratic=None)
    if kind == "linear":
        d = [_dot([r[i][j] for i in range(n)], m) for j in range(n)]   # R^T c
        if all(x == 0 for x in d):
            return None
        if sg.guard_linear is not None:
            lam = _proportional(d, sg.guard_linear)
            if lam is not None:
                return (_PAST.format(lam=lam) if lam < 0 else None)
        if rays is not None:
            if all(_dot(d, x) > 0 for x in rays):
                return ("> 0 on every ray where the switch fires" if rays else
                        "the switch never fires (no ray of its line qualifies)")
        return None
    h = _matmul(_matmul(_transpose(r), m), r)                            # R^T G R
    if sg.guard_quadratic is not None:
        lam = _proportional(h, sg.guard_quadratic)
        if lam is not None and lam < 0:
            return _PAST.format(lam=lam)
    if sg.normal is not None:
        basis = syn.multiple.null_space_basis(sg.normal)
        if basis and basis[0] and syn.is_positive_definite(
                _matmul(_matmul(_transpose(basis), h), basis)):
            return "> 0 on the whole surface (exact LDL^T)"
        if rays is not None and all(_quad(h, x) > 0 for x in rays):
            return ("> 0 on every ray where the switch fires" if rays else
                    "the switch never fires (no ray of its line qualifies)")
        return None
    if syn.is_positive_definite(h):
        return "> 0 everywhere (exact LDL^T)"
    return None
