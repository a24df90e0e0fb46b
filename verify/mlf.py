"""Branicky's multiple-Lyapunov-function (MLF) condition, by Monte-Carlo.

For every listed mode q with candidate V_q, along every run:

1. **decrease** -- V_q does not increase while q is active: on each flow segment in q,
   V_q is evaluated on the simulator's dense output (``per_step`` points per step)
   and a violation is a rise above the running minimum by more than
   ``tol(V) = rtol * (1 + |V|) + atol`` (defaults :data:`RTOL_CHECK`,
   :data:`ATOL_CHECK`); at the same points V-dot = dV/dt + grad V . f (derived
   symbolically, :func:`lyapunov_rate`) is evaluated too, since V may rise and fall
   back between samples: a point where it is > 0 beyond rounding (outward-rounded
   interval arithmetic at the exact point, :meth:`RateFunctions.certify`) is a
   decrease violation;
2. **switch-in** -- at each switch into q (every jump whose target is q, and the start
   of the run when q is the initial mode), V_q(t_k) <= max(V_q(t_{k-1}), relax) + tol,
   t_{k-1} the previous switch into q (the relaxation; relax = 0 is Branicky's
   condition).  Values at a switch use the state and registers just after the jump.

The campaign draws ``samples`` runs from the file's ``scenario`` (seeds ``seed``, ``seed
+ 1``, ...; run s is replayed by ``verify simulate FILE --seed s``).  With k violating
runs out of N, the exact one-sided Clopper-Pearson bound (:mod:`verify.stats`) bounds
the probability that a run drawn from the scenario violates the condition.

Runs that end before the horizon (``zeno_instant``, ``max_jumps``, ``non_finite``,
``invariant_violated``, ``step_underflow``) are *incomplete*: the part simulated is
checked (a violation there counts as a violation); an incomplete run without a
violation is not a violation but leaves the question open, so the verdict is
"unknown" unless some run violated the condition.  The report gives, beside the bound
on violations, the bound on "violation or incomplete".  Under sequential testing
(SPRT) incomplete runs count as violations (conservative).
"""
from __future__ import annotations

__all__ = ["MLFOptions", "Violation", "MLFRun", "MLFResult", "MLFConsumer", "check_batch",
           "check_run", "summarize", "RTOL_CHECK", "ATOL_CHECK", "PER_STEP",
           "lyapunov_rate", "rate_functions", "RateFunctions", "violation_rate_text"]

import functools
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np
import sympy

from hybrid import BatchResult, CompiledAutomaton, HybridAutomaton, Status, Trace, \
    compile_automaton
from hybrid.model import TIME, symbol
from hybrid.trace import RowsAt

from .stats import SPRT, SPRTDecision, clopper_pearson_interval, \
    clopper_pearson_upper, sprt_decide

#: Relative tolerance of the decrease and switch-in tests (on 1 + |V|).
RTOL_CHECK = 1e-6
#: Absolute tolerance of the decrease and switch-in tests.
ATOL_CHECK = 1e-9
#: Points per integrator step where V is evaluated on the dense output.
PER_STEP = 4


@dataclass(frozen=True)
class MLFOptions:
    """Options of the MLF check (``checks.mlf`` of the file; see docs/checks.md).

    modes : names of the modes whose V is checked; samples : runs; horizon : s;
    seed : first run seed; confidence : level of the Clopper-Pearson bound;
    relax : delta of the relaxed switch-in condition; rtol, atol : tolerances of the
    tests; per_step : dense-output points per step; sprt : sequential test or None;
    vdot : also test V-dot = dV/dt along the flow at every sample (a point where it is
    > 0 for certain is a decrease violation).
    """

    modes: tuple[str, ...]
    samples: int = 1000
    horizon: float = 10.0
    seed: int | None = 0
    confidence: float = 0.95
    relax: float = 0.0
    rtol: float = RTOL_CHECK
    atol: float = ATOL_CHECK
    per_step: int = PER_STEP
    sprt: SPRT | None = None
    vdot: bool = True


@dataclass(frozen=True)
class Violation:
    """The first violation in a run.

    kind : "decrease" (V rose while the mode was active), "switch_in" (V at a switch
    into the mode above its value at the previous switch in, relaxed), or
    "non_finite" (V not a finite number); t, value : where and what V was;
    t_reference, reference : the value it is compared with (running minimum, or the
    previous switch-in value); limit : the largest allowed value there.
    rate : for a decrease violation found on V-dot (the time derivative of V along the
    mode's flow, positive at a sample point), its value there (value, reference and
    limit are then V at that point); certified_by : how V-dot > 0 was made certain.
    """

    seed: int | None
    run: int
    mode: str
    kind: str
    t: float
    value: float
    t_reference: float
    reference: float
    limit: float
    rate: float | None = None
    certified_by: str = ""

    def to_dict(self) -> dict:
        out = {"seed": self.seed, "mode": self.mode, "kind": self.kind, "t": self.t,
               "value": self.value, "t_reference": self.t_reference,
               "reference": self.reference, "limit": self.limit}
        if self.rate is not None:
            out.update(test="vdot", vdot=self.rate, certified_by=self.certified_by)
        return out

    def describe(self) -> str:
        if self.rate is not None:
            return (f"V_{self.mode}' = grad V . f = {self.rate:.6g} > 0 at t={self.t:.6g} s "
                    f"(V_{self.mode} = {self.value:.6g}; V-dot > 0 {self.certified_by}): "
                    f"V_{self.mode} increases there while {self.mode} is active")
        if self.kind == "decrease":
            return (f"V_{self.mode} rose while {self.mode} was active: "
                    f"{self.reference:.6g} at t={self.t_reference:.6g} s, "
                    f"{self.value:.6g} at t={self.t:.6g} s")
        if self.kind == "switch_in":
            return (f"V_{self.mode} at the switch into {self.mode} at "
                    f"t={self.t:.6g} s is {self.value:.6g} > max(previous "
                    f"{self.reference:.6g} at t={self.t_reference:.6g} s, relax)")
        return f"V_{self.mode} is not finite at t={self.t:.6g} s"


@dataclass(frozen=True)
class MLFRun:
    """Per-run record: status, the first violation (or None), counts checked (switch-ins,
    sample points where V was tested, sample points where V-dot was tested too)."""

    seed: int | None
    run: int
    status: str
    message: str
    t_final: float
    violation: Violation | None
    switch_ins: int
    points: int
    vdot_points: int = 0

    @property
    def complete(self) -> bool:
        return self.status == Status.HORIZON.value


def _tol(v: np.ndarray, rtol: float, atol: float) -> np.ndarray:
    return rtol * (1.0 + np.abs(v)) + atol


# ------------------------------------------------------------------ V-dot
#: Digits of the two mpmath re-evaluations of V-dot used where the interval enclosure
#: at a point is not finite (e.g. a function the interval evaluator widens a lot).
MP_DIGITS = (50, 100)
#: Most candidate points per run re-evaluated with mpmath (after the interval test).
MP_MAX_POINTS = 8


def lyapunov_rate(a: HybridAutomaton, mode: str
                  ) -> tuple[sympy.Expr, list[tuple[sympy.Symbol, sympy.Expr]]] | None:
    """V_mode' = dV/dt + grad V . f along ``mode``'s flow, lets kept as symbols.

    Returns (V-dot, definitions) where the definitions give, in let order, the time
    derivative of every let V depends on (a symbol ``__vdot_<let>`` each, chain rule
    through earlier lets), so that nested lets never blow up into a tree; None when
    the mode has no candidate.  Registers and parameters are constant along a flow.
    """
    m = a.mode(mode)
    if m.lyapunov is None:
        return None
    state = [symbol(s) for s in a.state]
    flow = list(m.flow)
    lets = [(symbol(n), e) for n, e in a.lets]
    index = {s: k for k, (s, _) in enumerate(lets)}
    need: set = set()
    stack = [x for x in m.lyapunov.free_symbols if x in index]
    while stack:
        x = stack.pop()
        if x not in need:
            need.add(x)
            stack += [u for u in lets[index[x]][1].free_symbols if u in index]
    dots: dict = {}

    def rate(expr):
        out = sympy.diff(expr, TIME) + sum((sympy.diff(expr, x) * f
                                            for x, f in zip(state, flow)), sympy.S.Zero)
        for L in sorted(expr.free_symbols & set(dots), key=lambda u: index[u]):
            out += sympy.diff(expr, L) * dots[L]
        return out

    defs = []
    for L, definition in lets:
        if L not in need:
            continue
        d = symbol(f"__vdot_{L.name}")
        defs.append((d, rate(definition)))
        dots[L] = d
    return rate(m.lyapunov), defs


@dataclass(frozen=True)
class RateFunctions:
    """V-dot of one mode: a compiled batch function, an interval program, or why not.

    numeric : ``(t, X, R, P) -> (k,)`` (see :mod:`hybrid.compile`), or None;
    program : :class:`verify.interval.Program` over (t, state, registers, parameters),
    or None; reason : why one of them is missing ("" when both are there).
    """

    numeric: Callable | None
    program: object | None
    reason: str = ""

    def certify(self, t: np.ndarray, X: np.ndarray, R: np.ndarray, P: np.ndarray
                ) -> tuple[np.ndarray, list[str]]:
        """Which points (rows; X (k, d), R (k, m), P (k, p)) have V-dot > 0 for certain.

        First the outward-rounded interval enclosure of V-dot at the exact point (lower
        bound > 0: certain); where the enclosure is not finite, V-dot evaluated with
        mpmath at :data:`MP_DIGITS` digits, certain when both are > 0 and agree to 1e-8
        (at most :data:`MP_MAX_POINTS` points).  Returns (bool (k,), how per point).
        """
        k = len(t)
        ok = np.zeros(k, bool)
        how = [""] * k
        if self.program is None or k == 0:
            return ok, how
        cols = [np.asarray(t, float).reshape(k, 1)]
        for part in (X, R, P):
            part = np.asarray(part, float)
            cols.append(part.reshape(k, part.size // k))
        pts = np.concatenate(cols, axis=1)
        with np.errstate(all="ignore"):
            lo, hi = self.program.interval(pts, pts)
        good = lo > 0
        ok |= good
        for i in np.flatnonzero(good):
            how[i] = "certified by interval arithmetic with outward rounding"
        rest = np.flatnonzero(~good & ~(np.isfinite(lo) & np.isfinite(hi)))
        for i in rest[:MP_MAX_POINTS]:
            vals = []
            for dps in MP_DIGITS:
                try:
                    v = self.program.mp([float(x) for x in pts[i]], dps=dps)
                except Exception:  # noqa: BLE001 - no value: not certain
                    v = None
                vals.append(v)
            if all(v is not None and v > 0 for v in vals) and \
                    abs(vals[0] - vals[1]) <= 1e-8 * abs(vals[1]):
                ok[i] = True
                how[i] = (f"re-evaluated with mpmath at {MP_DIGITS[0]} and "
                          f"{MP_DIGITS[1]} digits")
        return ok, how


#: Rate functions per automaton (kept with the automaton: compared by identity).
_RATE_CACHE: list[tuple[HybridAutomaton, dict[str, RateFunctions]]] = []


def rate_functions(compiled: CompiledAutomaton, mode: str) -> RateFunctions:
    """V-dot of ``mode`` compiled (cached per automaton and mode)."""
    a = compiled.automaton
    for auto, table in _RATE_CACHE:
        if auto is a:
            break
    else:
        table = {}
        _RATE_CACHE.append((a, table))
        del _RATE_CACHE[:-4]
    if mode not in table:
        table[mode] = _build_rate(a, mode)
    return table[mode]


def _build_rate(a: HybridAutomaton, mode: str) -> RateFunctions:
    try:
        built = lyapunov_rate(a, mode)
    except Exception as exc:  # noqa: BLE001 - sympy cannot differentiate: no V-dot
        return RateFunctions(None, None, f"V-dot not derived: {exc}")
    if built is None:
        return RateFunctions(None, None, "no candidate")
    vdot, defs = built
    # d/dx of sign/Heaviside: 0 away from the jump (at the jump V itself jumps, which
    # the test on V sees).
    def smooth(e):
        return e.replace(sympy.DiracDelta, lambda *args: sympy.S.Zero)
    vdot, defs = smooth(vdot), [(d, smooth(e)) for d, e in defs]
    if vdot.has(sympy.Derivative) or vdot.has(sympy.Subs) or \
            any(e.has(sympy.Derivative) or e.has(sympy.Subs) for _, e in defs):
        return RateFunctions(None, None, "V is not differentiable symbolically")
    m = a.mode(mode)
    # Only the lets V-dot uses (directly or through each other): the compiler
    # differentiates every let it is given.
    table = [(symbol(n), e) for n, e in a.lets] + list(defs)
    index = {x: k for k, (x, _) in enumerate(table)}
    used: set = set()
    stack = [x for x in vdot.free_symbols if x in index]
    while stack:
        x = stack.pop()
        if x not in used:
            used.add(x)
            stack += [u for u in table[index[x]][1].free_symbols if u in index]
    derived = replace(a, modes=(replace(m, lyapunov=vdot, invariant=None),),
                      transitions=(), initial=replace(a.initial, mode=m.name),
                      lets=tuple((x.name, e) for x, e in table if x in used))
    try:
        numeric = compile_automaton(derived).lyapunov[0]
    except Exception as exc:  # noqa: BLE001 - not compilable: no V-dot test
        return RateFunctions(None, None, f"V-dot not compiled: {exc}")
    program, reason = None, ""
    try:
        from .interval import compile_program
        done: dict = {}
        for x, e in table:
            if x in used:
                done[x] = e.xreplace(done)
        variables = [TIME] + [symbol(n) for n in (*a.state, *a.registers,
                                                  *a.parameter_names)]
        program = compile_program(vdot.xreplace(done), variables)
    except Exception as exc:  # noqa: BLE001 - no rigorous re-evaluation
        reason = f"V-dot > 0 cannot be certified: {exc}"
    return RateFunctions(numeric, program, reason)


def _mode_points(trace: Trace, mode: str, per_step: int):
    """Samples of all segments in ``mode``: t (k,), X (d,k), R (m,k), segment id (k,)."""
    ts, xs, rs, ids = [], [], [], []
    for k, seg in enumerate(trace.segments):
        if seg.mode != mode:
            continue
        t, x = seg.sample(per_step)
        ts.append(t)
        xs.append(x)
        rs.append(np.repeat(seg.registers.reshape(1, -1), len(t), axis=0))
        ids.append(np.full(len(t), k))
    if not ts:
        return None
    return (np.concatenate(ts), np.concatenate(xs).T, np.concatenate(rs).T,
            np.concatenate(ids))


def _check_mode(compiled: CompiledAutomaton, trace: Trace, mode: str,
                options: MLFOptions) -> tuple[Violation | None, int, int, int]:
    q = compiled.automaton.mode_index(mode)
    fn = compiled.lyapunov[q]
    pts = _mode_points(trace, mode, options.per_step)
    if fn is None or pts is None:
        return None, 0, 0, 0
    t, X, R, ids = pts
    P = np.repeat(np.asarray(trace.parameters, float).reshape(-1, 1), len(t), axis=1)
    with np.errstate(all="ignore"):
        V = np.asarray(fn(t, X, R, P), float)
    rf = rate_functions(compiled, mode) if options.vdot else None
    vdot = certify = None
    if rf is not None and rf.numeric is not None and rf.program is not None:
        with np.errstate(all="ignore"):
            vdot = np.broadcast_to(np.asarray(rf.numeric(t, X, R, P), float), t.shape)
        certify = lambda idx: rf.certify(t[idx], X[:, idx].T, R[:, idx].T,  # noqa: E731
                                         P[:, idx].T)
    v, n_in, n_pts = _first_violation(t, V, ids, mode, trace.seed, trace.index, options,
                                      vdot, certify)
    return v, n_in, n_pts, (n_pts if vdot is not None else 0)


def _first_violation(t: np.ndarray, V: np.ndarray, ids: np.ndarray, mode: str,
                     seed: int | None, run: int, options: MLFOptions,
                     vdot: np.ndarray | None = None,
                     certify: Callable | None = None
                     ) -> tuple[Violation | None, int, int]:
    """The earliest violation in one run's samples of one mode.

    t, V, ids : (k,) times, values of V_mode and segment ids of the samples of every
    segment in ``mode``, ordered by segment then time.  vdot : (k,) V-dot at the same
    points, or None; certify : ``indices -> (bool array, how)``, which of the points
    where the float V-dot is > 0 have V-dot > 0 for certain (the first such point is a
    decrease violation: V increases there along the flow).
    Returns (violation or None, number of switch-ins, number of samples).
    """
    found: list[Violation] = []

    def violation(kind, i, ref_t, ref, limit, rate=None, how=""):
        found.append(Violation(seed, run, mode, kind, float(t[i]),
                               float(V[i]), float(ref_t), float(ref), float(limit),
                               None if rate is None else float(rate), how))

    bad = ~np.isfinite(V)
    if bad.any():
        i = int(np.argmax(bad))
        violation("non_finite", i, t[i], np.nan, np.nan)
    # Decrease along each segment: rise above the running minimum.
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    ends = np.r_[starts[1:], len(t)]
    for s, e in zip(starts, ends):
        if e - s < 2:
            continue
        seg_v = V[s:e]
        if not np.all(np.isfinite(seg_v)):
            continue
        low = np.minimum.accumulate(seg_v)
        rise = seg_v - low > _tol(low, options.rtol, options.atol)
        if rise.any():
            i = int(np.argmax(rise))
            j = int(np.argmin(seg_v[:i + 1]))
            violation("decrease", s + i, t[s + j], low[i],
                      low[i] + _tol(low[i], options.rtol, options.atol))
    # Switch-in values: the first point of every segment in the mode.
    entries = starts
    for prev, cur in zip(entries[:-1], entries[1:]):
        ref = V[prev]
        limit = max(ref, options.relax) + _tol(np.float64(max(ref, options.relax)),
                                              options.rtol, options.atol)
        if np.isfinite(V[cur]) and np.isfinite(ref) and V[cur] > limit:
            violation("switch_in", cur, t[prev], ref, limit)
    # V-dot > 0 at a sample (between samples V may rise and fall back unseen).
    if vdot is not None and certify is not None:
        with np.errstate(invalid="ignore"):
            cand = np.flatnonzero(np.isfinite(vdot) & (vdot > 0))
        if found:
            cand = cand[t[cand] < min(v.t for v in found)]
        for chunk in (cand[:64], cand[64:]):
            if not chunk.size:
                continue
            ok, how = certify(chunk)
            ok = np.asarray(ok, bool)
            if ok.any():
                j = int(np.argmax(ok))
                i = int(chunk[j])
                violation("decrease", i, t[i], V[i], V[i], rate=vdot[i], how=how[j])
                break
    first = min(found, key=lambda v: v.t) if found else None
    return first, len(entries), len(t)


def _suspects(V: np.ndarray, seg: np.ndarray, run: np.ndarray, starts: np.ndarray,
              n: int, options: MLFOptions, vdot: np.ndarray | None = None) -> np.ndarray:
    """Runs (n,) bool that may hold a violation; the others certainly hold none.

    V, seg, run : (k,) values, segment ids and run ids of the points, ordered by run,
    segment, time; starts : (g,) first point of each segment; vdot : (k,) V-dot at the
    points or None.  A run is a suspect when some V is not finite, when the increases
    of V inside one of its segments add up to more than half the smallest tolerance
    rtol + atol (a rise above the running minimum is at most that sum, up to rounding
    far below the factor 1/2), when a switch-in test fails, or when the float V-dot is
    > 0 at some point (the exact test only certifies such points).  Suspects get the
    exact test of :func:`_first_violation`.
    """
    flag = np.zeros(n, bool)
    if not len(V):
        return flag
    flag[run[~np.isfinite(V)]] = True
    if vdot is not None:
        with np.errstate(invalid="ignore"):
            flag[run[np.isfinite(vdot) & (vdot > 0)]] = True
    with np.errstate(invalid="ignore"):
        rise = np.maximum(np.diff(V), 0.0)
    rise[seg[1:] != seg[:-1]] = 0.0
    rise = np.where(np.isfinite(rise), rise, 0.0)
    total = np.add.reduceat(np.r_[rise, 0.0], starts)
    flag[run[starts[total > 0.5 * (options.rtol + options.atol)]]] = True
    prev, cur = starts[:-1], starts[1:]
    same = run[prev] == run[cur]
    ref = np.maximum(V[prev], options.relax)
    with np.errstate(invalid="ignore"):
        bad = same & np.isfinite(V[cur]) & np.isfinite(V[prev]) & \
            (V[cur] > ref + _tol(ref, options.rtol, options.atol))
    flag[run[cur[bad]]] = True
    return flag


def _certify_rows(rf: RateFunctions, t, X, registers, seg, parameters, point_run,
                  start: int, idx: np.ndarray):
    """:meth:`RateFunctions.certify` at points ``start + idx`` of a batch's samples."""
    g = start + idx
    return rf.certify(t[g], X[g], registers[seg[g]], parameters[point_run[g]])


def check_batch(compiled: CompiledAutomaton, result: BatchResult, options: MLFOptions,
                offset: int = 0) -> list[MLFRun]:
    """:func:`check_run` on every run of a batch at once (the same records).

    V_q is evaluated on the samples of all runs in one vectorised call per mode
    (:meth:`hybrid.BatchResult.tables`), instead of building each run's trace.

    Parameters
    ----------
    result : BatchResult
        Simulated with ``record="dense"`` (or ``"steps"``: step ends only).
    offset : int
        Index of the batch's first run in the campaign (``MLFRun.run``).
    """
    tb = result.tables()
    n = len(result)
    run_of_segment = np.repeat(np.arange(n), np.diff(tb.segment_offset))
    per_run: list[list[tuple]] = [[] for _ in range(n)]
    names = compiled.automaton.mode_names
    for mode in options.modes:
        q = names.index(mode)
        fn = compiled.lyapunov[q]
        in_mode = tb.segment_mode == q
        if fn is None or not in_mode.any():
            continue
        t_q, X, seg_q = tb.sample(options.per_step, segments=in_mode)
        point_run = run_of_segment[seg_q]
        R_q, P_q = RowsAt(tb.segment_registers, seg_q), RowsAt(tb.parameters, point_run)
        with np.errstate(all="ignore"):
            V = np.asarray(fn(t_q, X.T, R_q, P_q), float)
        rf = rate_functions(compiled, mode) if options.vdot else None
        vdot = None
        if rf is not None and rf.numeric is not None and rf.program is not None:
            with np.errstate(all="ignore"):
                vdot = np.broadcast_to(np.asarray(rf.numeric(t_q, X.T, R_q, P_q), float),
                                       t_q.shape)
        bounds = np.searchsorted(point_run, np.arange(n + 1))  # points are in run order
        starts = np.flatnonzero(np.r_[True, seg_q[1:] != seg_q[:-1]]) if len(seg_q) \
            else np.zeros(0, int)
        entries = np.bincount(point_run[starts], minlength=n)
        suspect = _suspects(V, seg_q, point_run, starts, n, options, vdot)
        for i in range(n):
            a, b = bounds[i], bounds[i + 1]
            if a == b:
                continue
            if not suspect[i]:
                per_run[i].append((None, int(entries[i]), int(b - a),
                                   int(b - a) if vdot is not None else 0))
                continue
            seed = None if result.seeds is None else result.seeds[i]
            certify = None if vdot is None else functools.partial(
                _certify_rows, rf, t_q, X, tb.segment_registers, seg_q, tb.parameters,
                point_run, a)
            found = _first_violation(t_q[a:b], V[a:b], seg_q[a:b], mode, seed, offset + i,
                                     options, None if vdot is None else vdot[a:b],
                                     certify)
            per_run[i].append((*found, int(b - a) if vdot is not None else 0))
    out = []
    for i in range(n):
        firsts = [r[0] for r in per_run[i] if r[0] is not None]
        first = min(firsts, key=lambda v: v.t) if firsts else None
        out.append(MLFRun(seed=None if result.seeds is None else result.seeds[i],
                          run=offset + i, status=result.status[i].value,
                          message=result.messages[i], t_final=float(result.t[i]),
                          violation=first,
                          switch_ins=sum(r[1] for r in per_run[i]),
                          points=sum(r[2] for r in per_run[i]),
                          vdot_points=sum(r[3] for r in per_run[i])))
    return out


def check_run(compiled: CompiledAutomaton, trace: Trace, options: MLFOptions) -> MLFRun:
    """Check the MLF condition on one run.

    Parameters
    ----------
    compiled : CompiledAutomaton
    trace : Trace
        Recorded with dense output (``record="dense"``) for the decrease test between
        step ends; with ``"steps"`` only step ends are tested.
    options : MLFOptions

    Returns
    -------
    MLFRun
        With the earliest violation over the listed modes, or None.
    """
    firsts, switch_ins, points, vdot_points = [], 0, 0, 0
    for mode in options.modes:
        v, n_in, n_pts, n_vd = _check_mode(compiled, trace, mode, options)
        switch_ins += n_in
        points += n_pts
        vdot_points += n_vd
        if v is not None:
            firsts.append(v)
    first = min(firsts, key=lambda v: v.t) if firsts else None
    return MLFRun(seed=trace.seed, run=trace.index, status=trace.status.value,
                  message=trace.message, t_final=float(trace.t_final), violation=first,
                  switch_ins=switch_ins, points=points, vdot_points=vdot_points)


@dataclass(frozen=True)
class MLFConsumer:
    """The MLF per-run check as a campaign consumer (see :mod:`verify.campaign`)."""

    options: MLFOptions
    name: str = "mlf"
    record: str = "dense"

    @property
    def samples(self) -> int:
        return self.options.samples

    def analyze(self, compiled: CompiledAutomaton, trace: Trace) -> MLFRun:
        return check_run(compiled, trace, self.options)

    def analyze_batch(self, compiled: CompiledAutomaton, result: BatchResult,
                      offset: int, count: int) -> list[MLFRun]:
        """Records of the first ``count`` runs of a chunk (same as ``analyze``)."""
        return check_batch(compiled, result, self.options, offset)[:count]

    def keep(self, records: Sequence[MLFRun]) -> int | None:
        if self.options.sprt is None:
            return None
        d = sprt_decide(self.options.sprt, (_counts_against(r) for r in records))
        return d.runs if d.decision != "undecided" else None


def _counts_against(r: MLFRun) -> bool:
    return r.violation is not None or not r.complete


@dataclass(frozen=True)
class MLFResult:
    """Outcome of the MLF check (the report's JSON fields plus evidence)."""

    verdict: str
    samples: int
    violations: int
    incomplete: int
    violation_probability_upper: float
    incomplete_or_violation_upper: float
    confidence: float
    modes: tuple[str, ...]
    relax: float
    horizon: float
    seed: int | None
    first_violation: dict | None
    first_incomplete: dict | None
    incomplete_statuses: dict = field(default_factory=dict)
    violating_seeds: tuple = ()
    switch_ins: int = 0
    sprt: dict | None = None
    tolerances: dict = field(default_factory=dict)
    method: str = ""
    explanation: str = ""
    seconds: float = 0.0
    check: str = "mlf"

    def to_dict(self) -> dict:
        return {"check": "mlf", "verdict": self.verdict, "samples": self.samples,
                "violations": self.violations, "incomplete": self.incomplete,
                "violation_probability_upper": self.violation_probability_upper,
                "incomplete_or_violation_upper": self.incomplete_or_violation_upper,
                "confidence": self.confidence, "modes": list(self.modes),
                "relax": self.relax, "horizon": self.horizon, "seed": self.seed,
                "first_violation": self.first_violation,
                "first_incomplete": self.first_incomplete,
                "incomplete_statuses": dict(self.incomplete_statuses),
                "violating_seeds": list(self.violating_seeds),
                "switch_ins": self.switch_ins, "sprt": self.sprt,
                "tolerances": dict(self.tolerances), "method": self.method,
                "explanation": self.explanation, "seconds": self.seconds}

    def summary(self) -> str:
        bound = violation_rate_text(self.violations, self.samples, self.confidence,
                                    self.violation_probability_upper)
        text = (f"mlf {','.join(self.modes)}: {self.verdict} -- {self.violations} "
                f"violating of {_runs(self.samples)}"
                + (f" ({bound})" if self.violations else f"; {bound}"))
        if self.incomplete:
            text += f"; {self.incomplete} incomplete"
        if self.first_violation:
            fv = self.first_violation
            if fv.get("vdot") is not None:
                text += (f"; first: seed {fv['seed']}, decrease of V_{fv['mode']} at "
                         f"t={fv['t']:.6g} s (V-dot = {fv['vdot']:.6g} > 0)")
            else:
                text += (f"; first: seed {fv['seed']}, {fv['kind']} of V_{fv['mode']} at "
                         f"t={fv['t']:.6g} s ({fv['reference']:.6g} -> {fv['value']:.6g})")
        return text


def violation_rate_text(violations: int, runs: int, confidence: float,
                        upper: float) -> str:
    """What the runs say of the violation probability, in words.

    With no violating run, the one-sided upper bound ``upper``; with some, the
    observed rate and its two-sided Clopper-Pearson interval (a bare upper bound of
    1 when every run violates would say nothing).
    """
    if violations == 0 or runs == 0:
        return f"P(violation) <= {upper:.3g} at {confidence:.0%} confidence"
    low, high = clopper_pearson_interval(violations, runs, confidence)
    return (f"rate {violations / runs:.3g}, {confidence:.0%} interval "
            f"[{low:.3g}, {high:.3g}]")


def _runs(n: int) -> str:
    return f"{n} run" if n == 1 else f"{n} runs"


#: Most violating seeds listed in a report.
MAX_SEEDS_LISTED = 20


def summarize(runs: Sequence[MLFRun], options: MLFOptions, *,
              replay=None, seconds: float = 0.0,
              compiled: CompiledAutomaton | None = None) -> MLFResult:
    """Aggregate per-run records into the check's result.

    Parameters
    ----------
    runs : sequence of MLFRun, in seed order
    options : MLFOptions
    replay : callable seed -> dict of commands, optional
        Commands that replay a run (added to the first violation / incomplete run).
    seconds : float
        Wall time to report.
    compiled : CompiledAutomaton, optional
        Where given, the report says for which modes V-dot could not be tested and why.
    """
    n = len(runs)
    bad = [r for r in runs if r.violation is not None]
    incomplete = [r for r in runs if r.violation is None and not r.complete]
    k, m = len(bad), len(incomplete)
    c = options.confidence
    upper = clopper_pearson_upper(k, n, c) if n else 1.0
    upper_all = clopper_pearson_upper(k + m, n, c) if n else 1.0
    first = None
    if bad:
        r0 = min(bad, key=lambda r: (r.run if r.seed is None else r.seed))
        first = r0.violation.to_dict()
        first["description"] = r0.violation.describe()
        if replay is not None:
            first["replay"] = replay(r0.seed)
    first_inc = None
    if incomplete:
        r0 = incomplete[0]
        first_inc = {"seed": r0.seed, "status": r0.status, "message": r0.message,
                     "t": r0.t_final}
        if replay is not None:
            first_inc["replay"] = replay(r0.seed)
    statuses = dict(Counter(r.status for r in runs if not r.complete))
    sprt_info, decision = None, None
    if options.sprt is not None:
        decision = sprt_decide(options.sprt, (_counts_against(r) for r in runs))
        sprt_info = {**options.sprt.to_dict(), "decision": decision.decision,
                     "runs": decision.runs, "log_ratio": decision.log_ratio}
    verdict = _verdict(n, k, m, decision)
    relax_text = (f"V_q(t_k) <= max(V_q(t_k-1), {options.relax:g})" if options.relax
                  else "V_q(t_k) <= V_q(t_k-1)")
    if options.seed is None:
        runs_text = ("The file has no scenario: its single nominal run was checked "
                     f"(horizon {options.horizon:g} s)")
    else:
        runs_text = (f"{n} runs of the scenario (seeds {options.seed}.."
                     f"{options.seed + n - 1}, horizon {options.horizon:g} s)")
    points = sum(r.points for r in runs)
    vdot_points = sum(r.vdot_points for r in runs)
    no_vdot = {}
    if options.vdot and compiled is not None:
        for mode in options.modes:
            rf = rate_functions(compiled, mode)
            if rf.numeric is None or rf.program is None:
                no_vdot[mode] = rf.reason or "not available"
    if not options.vdot:
        vdot_text = "V-dot not tested (vdot: false)"
    else:
        vdot_text = (f"and V-dot = dV/dt + grad V . f at the same points ({vdot_points} of "
                     f"{points}; a point with V-dot > 0 beyond rounding -- outward-rounded "
                     f"interval arithmetic at the point -- is a decrease violation, since V "
                     f"rises just after it however fine the sampling)")
        if no_vdot:
            vdot_text += "; V-dot not tested for " + "; ".join(
                f"{m}: {why}" for m, why in no_vdot.items())
    explanation = (
        f"{runs_text}; per run and mode in {list(options.modes)}: V_q non-increasing "
        f"while q is active (V at {points} sample points: dense output, "
        f"{options.per_step} points per step, tolerance {options.rtol:g}*(1+|V|) + "
        f"{options.atol:g}; {vdot_text}) and the switch-in "
        f"condition {relax_text}; the start of a run counts as the first switch into "
        f"the initial mode. ")
    if k:
        explanation += (f"{_runs(k)} violate{'s' if k == 1 else ''} the condition, "
                        f"e.g. seed {first['seed']}: "
                        f"{first['description']}. ")
    else:
        explanation += "No run violates the condition. "
    if k:
        low, high = clopper_pearson_interval(k, n, c)
        explanation += (f"With {k} of {n}, the violation rate is {k / n:.3g}, in "
                        f"[{low:.3g}, {high:.3g}] with confidence {c:g} (exact "
                        f"two-sided Clopper-Pearson). ")
    else:
        explanation += (f"With {k} of {n}, the violation probability is at most "
                        f"{upper:.3g} with confidence {c:g} (exact one-sided "
                        f"Clopper-Pearson). ")
    if m:
        explanation += (f"{_runs(m)} ended before the horizon ({statuses}) without a "
                        f"violation up to their end; they are not counted as "
                        f"violations, which leaves the verdict unknown (bound on "
                        f"violation-or-incomplete: {upper_all:.3g}). ")
    if decision is not None:
        explanation += (f"SPRT (H0: p <= {options.sprt.p0:g}, H1: p >= "
                        f"{options.sprt.p1:g}, alpha {options.sprt.alpha:g}, beta "
                        f"{options.sprt.beta:g}, incomplete runs counted as violations): "
                        f"{decision.decision.replace('_', ' ')} after {decision.runs} "
                        f"runs. ")
    return MLFResult(
        verdict=verdict, samples=n, violations=k, incomplete=m,
        violation_probability_upper=upper, incomplete_or_violation_upper=upper_all,
        confidence=c, modes=tuple(options.modes), relax=options.relax,
        horizon=options.horizon, seed=options.seed, first_violation=first,
        first_incomplete=first_inc, incomplete_statuses=statuses,
        violating_seeds=tuple(r.seed for r in bad[:MAX_SEEDS_LISTED]),
        switch_ins=sum(r.switch_ins for r in runs), sprt=sprt_info,
        tolerances={"rtol": options.rtol, "atol": options.atol,
                    "per_step": options.per_step, "points": points,
                    "vdot": bool(options.vdot), "vdot_points": vdot_points,
                    **({"vdot_not_tested": no_vdot} if no_vdot else {})},
        method=(f"Monte-Carlo over the scenario, batch simulator with dense output, "
                f"exact Clopper-Pearson bound"
                + (", Wald SPRT" if options.sprt is not None else "")),
        explanation=explanation.strip(), seconds=seconds)


def _verdict(n: int, k: int, m: int, decision: SPRTDecision | None) -> str:
    if decision is not None:
        return {"below_target": "pass", "above_target": "fail"}.get(decision.decision,
                                                                     "unknown")
    if n == 0:
        return "unknown"
    if k:
        return "fail"
    if m:
        return "unknown"
    return "pass"
