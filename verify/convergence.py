"""Convergence times: how long a mode takes to reach a target set.

For a mode q and a target condition (``checks.convergence: {mode, target}``):

* **observed times** -- every entry into q over the Monte-Carlo runs (the start of a
  run in q and every jump into q from another mode) is re-simulated with q held
  active, from the entry's state, registers and parameters, until the target holds
  (exact event location: the target becomes the guard of a transition into a sink
  mode).  The entries' *in-situ* fate (reached before leaving q, or left first) is
  reported beside.
* **certified bounds** per entry, where one can be proven:

  - *go-to-goal* (the paper's eqs. (3), (5)-(8)), when the mode's closed loop
    satisfies, symbolically proven from the file, the identities
    d' = -vmax d cos^2(thR)/(1 + d) and thR' = -k2 tanh(k3 thR).  Then exactly
    sinh(k3 thR(t)) = sinh(k3 thR(0)) exp(-k2 k3 t), and while |thR| <= th* the
    distance obeys (1 + d) d'/d <= -vmax cos^2(th*); so for any th* in (0, pi/2)
    T <= t*(th*) + (ln(d0/df) + d0 - df)/(vmax cos^2 th*),
    t*(th*) = max(0, ln(sinh(k3 |thR0|)/sinh(k3 th*))/(k2 k3)) -- the rigorous form
    of the paper's T_f <= Delta t1 + Delta t2, minimised over th*.  The paper's own
    Delta t1 + Delta t2 (tanh ~ 1 - eps1 above 10 degrees, tanh(k3 th) ~ k3 th below,
    cos^2 = 1 - eps2 after Delta t1) and the exact time (the closed form of thR, then
    ln d + d = ln d0 + d0 - vmax int_0^t cos^2 thR) are reported beside it.
    The certificate is used only when its hypotheses hold for every entry (vmax, k2,
    k3, df > 0; d0 >= 0 and thR(0) finite); otherwise the report says which failed.
  - *rate inequalities* proven on a box B by interval arithmetic with outward
    rounding (mpmath.iv, branch and bound): W' <= -c on B where the target does not
    hold gives T <= (W0 - Wf)/c for W the target's function (Wf = 0) or the mode's
    Lyapunov function when the target is a sublevel set V_q <= Vf, and
    V' <= -alpha V gives T <= ln(V0/Vf)/alpha.  The rates are estimated from samples
    of B and then proven; if no proof succeeds the bound is an *unproven estimate*.

Verdict: "pass" when a certified bound holds for every entry and no observed time
exceeds it; "fail" when an observed time (or a stay in q without reaching the target)
exceeds a certified bound; "unknown" otherwise (only an unproven estimate, entries
that did not reach the target within the horizon, or no entry at all).
"""
from __future__ import annotations

__all__ = ["ConvergenceOptions", "Entry", "EntryRecord", "ConvergenceResult",
           "ConvergenceConsumer", "collect_entries", "observe_times",
           "go_to_goal_bound", "go_to_goal_exact", "paper_bound", "prove_rate",
           "interval_eval", "summarize", "check_convergence"]

import math
import time
import warnings
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import mpmath
import numpy as np
import sympy
from mpmath import iv
from scipy import integrate, optimize

from hybrid import CompiledAutomaton, HybridAutomaton, Status, Trace, compile_automaton, \
    simulate
from hybrid.expr import NUMPY_FUNCTIONS, parse_guard, sinc, wrap
from hybrid.model import TIME, Guard, Mode, Scenario, Transition, symbol

from .interval import UnsupportedExpression, compile_program

#: Dense-output points per step for in-situ target times.
PER_STEP = 8
#: Grid of th* in (0, pi/2) over which the go-to-goal bound is minimised.
THETA_GRID = 4000
#: The paper's "theta_R >> 0" threshold (10 degrees) and the end of its exponential
#: phase (1 degree), for the paper's Delta t1 + Delta t2.
PAPER_THETA_A = math.radians(10.0)
PAPER_THETA_B = math.radians(1.0)
#: Relative margin added to certified bounds (floating-point evaluation of them).
BOUND_MARGIN = 1e-9
#: Branch and bound budget of one rate proof (boxes), and random samples of the box.
MAX_BOXES = 3000
RATE_SAMPLES = 4000
#: Upper bounds this close to 0 from the vectorised interval evaluation are
#: re-evaluated with mpmath.iv (exact where the operations are exact).
NEAR_ZERO = 1e-10
#: Boxes for all rate proofs of one check together.
MAX_TOTAL_BOXES = 6000
#: Wall-clock safety limit of all rate proofs [s].  The box budgets decide the
#: outcome; this only stops a pathological case (the explanation then says so, and
#: that result depends on the machine's speed).
TIME_BUDGET = 300.0
#: Largest expression (operations) factored for a second interval form.
FACTOR_MAX_OPS = 200
#: Fractions of the sampled best rate tried for a proof, in order.
RATE_FRACTIONS = (0.9, 0.5, 0.25)
#: Relative enlargement of an observed box used as proof domain.
BOX_MARGIN = 0.05
#: Tolerance of "observed time exceeds the bound" [s] (event location, rounding).
TIME_TOL = 1e-7
#: An observed time above its bound is re-simulated with these settings before it is
#: reported (the file's tolerances can leave a few microseconds of global error on a
#: bound that is exact): Dormand-Prince 8(5,3) at rtol 1e-12.
RECHECK_SETTINGS = {"method": "dop853", "rtol": 1e-12, "atol": 1e-14,
                    "event_tol": 1e-12}


# ------------------------------------------------------------------ options
@dataclass(frozen=True)
class ConvergenceOptions:
    """Options of the convergence check (``checks.convergence``; docs/checks.md).

    mode, target : the mode and the target condition (one comparison); samples,
    horizon, seed : the Monte-Carlo runs whose entries are examined (horizon also
    bounds each re-simulation from an entry); domain : box name -> (lo, hi) for the
    rate proofs (None: the lyapunov check's domain of the mode, else the observed
    box); go_to_goal : names of (distance, heading, vmax, k2, k3) for the paper's
    go-to-goal bound.
    """

    mode: str
    target: str
    samples: int = 200
    horizon: float = 10.0
    seed: int | None = 0
    domain: tuple[tuple[str, float, float], ...] | None = None
    go_to_goal: tuple[str, str, str, str, str] = ("d", "thR", "vmax", "k2", "k3")


# ------------------------------------------------------------------ entries
@dataclass(frozen=True)
class Entry:
    """One entry into the mode in a run.

    seed, run : the run; t : entry time [s]; x (d,), registers (m,), parameters (k,) :
    there; stay : time spent in the mode before leaving it or the run ending [s];
    reached : in-situ time from entry to the target [s] or None; left_by : the
    transition that ended the stay, or the run's final status.
    """

    seed: int | None
    run: int
    t: float
    x: np.ndarray
    registers: np.ndarray
    parameters: np.ndarray
    stay: float
    reached: float | None
    left_by: str


@dataclass(frozen=True)
class EntryRecord:
    """Entries of one run (the convergence consumer's per-run record)."""

    seed: int | None
    run: int
    entries: tuple[Entry, ...]


def _target_guard(a: HybridAutomaton, text: str) -> Guard:
    return parse_guard(text, a.symbols)


def _lambdify(a: HybridAutomaton, expr: sympy.Expr) -> Callable:
    """expr of (t, state, registers, parameters) as a batch function f(t, X, R, P)."""
    e = a.expand(expr)
    syms = [TIME] + [symbol(n) for n in (*a.state, *a.registers, *a.parameter_names)]
    f = sympy.lambdify(syms, e, modules=[NUMPY_FUNCTIONS, "numpy"])

    def fn(t, X, R, P):
        n = np.shape(t)[0]
        out = f(t, *X, *R, *P)
        return np.broadcast_to(np.asarray(out, float), (n,))
    return fn


def collect_entries(compiled: CompiledAutomaton, trace: Trace, options: ConvergenceOptions,
                    target_fn: Callable | None = None, strict: bool = False
                    ) -> EntryRecord:
    """Entries into ``options.mode`` of one run, with their in-situ fate.

    The target function g (the target holds iff g <= 0, < 0 if strict) is sampled on
    the dense output of each stay; the in-situ time is interpolated linearly between
    the samples around the first one where it holds.
    """
    mode = options.mode
    segs = trace.segments
    entries = []
    k = 0
    while k < len(segs):
        if segs[k].mode != mode or (k > 0 and segs[k - 1].mode == mode):
            k += 1
            continue
        first = segs[k]
        stay_segs = [first]
        j = k + 1
        while j < len(segs) and segs[j].mode == mode:
            stay_segs.append(segs[j])
            j += 1
        t_end = (segs[j].t[0] if j < len(segs) else trace.t_final)
        left_by = (trace.jumps[j - 1].transition if j <= len(trace.jumps) and j < len(segs)
                   else trace.status.value)
        reached = None
        if target_fn is not None:
            for seg in stay_segs:
                t, x = seg.sample(PER_STEP)
                n = len(t)
                R = np.repeat(seg.registers.reshape(-1, 1), n, axis=1)
                P = np.repeat(trace.parameters.reshape(-1, 1), n, axis=1)
                g = target_fn(t, x.T, R, P)
                hold = g < 0 if strict else g <= 0
                if hold.any():
                    i = int(np.argmax(hold))
                    if i == 0:
                        reached = float(t[0] - first.t[0])
                    else:
                        g0, g1 = g[i - 1], g[i]
                        frac = g0 / (g0 - g1) if g0 != g1 else 1.0
                        reached = float(t[i - 1] + frac * (t[i] - t[i - 1]) - first.t[0])
                    break
        entries.append(Entry(seed=trace.seed, run=trace.index, t=float(first.t[0]),
                             x=first.x[0].copy(), registers=first.registers.copy(),
                             parameters=np.asarray(trace.parameters, float).copy(),
                             stay=float(t_end - first.t[0]), reached=reached,
                             left_by=left_by))
        k = j
    return EntryRecord(seed=trace.seed, run=trace.index, entries=tuple(entries))


@dataclass(frozen=True)
class ConvergenceConsumer:
    """Entries into the mode, as a campaign consumer (see :mod:`verify.campaign`)."""

    options: ConvergenceOptions
    name: str = "convergence"
    record: str = "steps"

    @property
    def samples(self) -> int:
        return self.options.samples

    def analyze(self, compiled: CompiledAutomaton, trace: Trace) -> EntryRecord:
        a = compiled.automaton
        cache = _CONSUMER_CACHE.get("last")
        # The compiled automaton itself is kept and compared by identity, so a cached
        # target function never serves another automaton.
        if cache is None or cache[0] is not compiled or cache[1] != self.options.target:
            guard = _target_guard(a, self.options.target)
            cache = (compiled, self.options.target, _lambdify(a, guard.function),
                     guard.strict)
            _CONSUMER_CACHE["last"] = cache
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            with np.errstate(all="ignore"):
                return collect_entries(compiled, trace, self.options, cache[2], cache[3])

    def keep(self, records) -> int | None:
        return None


#: The last compiled target function (one entry: campaigns use one automaton).
_CONSUMER_CACHE: dict[str, tuple] = {}


# ------------------------------------------------------------------ observed times
_SINK = "__target_reached"


def _isolated(a: HybridAutomaton, mode: str, guard: Guard, horizon: float,
              settings: Mapping[str, Any] | None = None) -> HybridAutomaton:
    """The automaton with only ``mode`` and a transition into a sink at the target
    (simulation ``settings`` replacing the file's)."""
    q = a.mode(mode)
    sink = Mode(name=_SINK, flow=tuple(sympy.S.Zero for _ in a.state))
    reach = Transition(name="target", source=mode, target=_SINK, guard=guard)
    return replace(a, modes=(q, sink), transitions=(reach,),
                   initial=replace(a.initial, mode=mode), scenario=Scenario(),
                   checks=MappingProxyType({}),
                   simulation=replace(a.simulation, horizon=horizon, max_jumps=1,
                                      **(settings or {})))


@dataclass(frozen=True)
class Observation:
    """The re-simulated time from one entry: time [s] or None, status, state box."""

    time: float | None
    status: str
    lo: np.ndarray
    hi: np.ndarray


def observe_times(a: HybridAutomaton, entries: Sequence[Entry], options: ConvergenceOptions,
                  chunk: int = 1000, settings: Mapping[str, Any] | None = None
                  ) -> list[Observation]:
    """Re-simulate every entry with the mode held until the target holds.

    ``settings`` (e.g. :data:`RECHECK_SETTINGS`) replace the file's simulation
    settings.  Returns one Observation per entry (time None when the target was not
    reached within ``options.horizon``, with the status the run ended with).
    """
    if not entries:
        return []
    guard = _target_guard(a, options.target)
    iso = compile_automaton(_isolated(a, options.mode, guard, options.horizon, settings))
    out: list[Observation] = []
    names = a.parameter_names
    for s in range(0, len(entries), chunk):
        part = entries[s:s + chunk]
        X0 = np.stack([e.x for e in part])
        R0 = np.stack([e.registers for e in part]) if a.registers else None
        P = np.stack([e.parameters for e in part], axis=1)
        res = simulate(iso, initial_state=X0, initial_registers=R0,
                       parameters={n: P[i] for i, n in enumerate(names)},
                       horizon=options.horizon, record="steps")
        for i in range(len(part)):
            tr = res.trace(i)
            _, xs, _ = tr.states()
            reached = tr.n_jumps >= 1
            out.append(Observation(time=float(tr.jumps[0].t) if reached else None,
                                   status="reached" if reached else tr.status.value,
                                   lo=xs.min(axis=0), hi=xs.max(axis=0)))
    return out


# ------------------------------------------------------------------ go-to-goal
def _lie(a: HybridAutomaton, mode: str, expr: sympy.Expr) -> sympy.Expr:
    m = a.mode(mode)
    e = a.expand(expr)
    out = sympy.diff(e, TIME)
    for name, f in zip(a.state, m.flow):
        out += sympy.diff(e, symbol(name)) * a.expand(f)
    return out


def _identity_zero(expr: sympy.Expr) -> bool:
    """Whether ``expr`` simplifies to 0, treating wrap(z) as z up to 2 pi.

    wrap(z) is replaced by a symbol W with sin(W) = sin(z), cos(W) = cos(z), which is
    exact since W - z is a multiple of 2 pi; other functions of W stay as they are.
    """
    e = expr
    for k, w in enumerate(sorted(e.atoms(wrap), key=sympy.default_sort_key)):
        W = sympy.Symbol(f"__W{k}", real=True)
        z = w.args[0]
        e = e.xreplace({w: W})
        e = e.subs({sympy.sin(W): sympy.sin(z), sympy.cos(W): sympy.cos(z)})
    e = sympy.expand_trig(e)
    return sympy.simplify(e) == 0


@dataclass(frozen=True)
class GoToGoal:
    """The go-to-goal structure found in a mode: functions and constants."""

    distance: Callable      # batch functions of (t, X, R, P)
    heading: Callable
    vmax: str
    k2: str
    k3: str
    target_distance: float | None
    target_expr: sympy.Expr
    proven: bool
    text: str


def detect_go_to_goal(a: HybridAutomaton, options: ConvergenceOptions) -> GoToGoal | None:
    """The paper's go-to-goal closed loop in ``options.mode``, if the identities hold.

    Needs lets (or parameters) named by ``options.go_to_goal`` and a target
    ``distance <= df`` with df free of the state.
    """
    dname, hname, vname, k2name, k3name = options.go_to_goal
    lets = dict(a.lets)
    if dname not in lets or hname not in lets:
        return None
    params = set(a.parameter_names)
    if not {vname, k2name, k3name} <= params:
        return None
    try:
        guard = _target_guard(a, options.target)
    except Exception:  # noqa: BLE001 - any parse problem: not this structure
        return None
    d = a.expand(symbol(dname))
    th = a.expand(symbol(hname))
    g = a.expand(guard.function)
    rest = sympy.expand(g - d)
    state_syms = {symbol(s) for s in (*a.state, *a.registers)}
    if rest.free_symbols & state_syms:
        return None
    df_expr = -rest
    v, k2, k3 = symbol(vname), symbol(k2name), symbol(k3name)
    e_d = _lie(a, options.mode, d) + v * d * sympy.cos(th) ** 2 / (1 + d)
    e_th = _lie(a, options.mode, th) + k2 * sympy.tanh(k3 * th)
    try:
        proven = _identity_zero(e_d) and _identity_zero(e_th)
    except Exception:  # noqa: BLE001 - sympy failures: not proven
        proven = False
    if not proven:
        return None
    text = (f"closed loop of {options.mode} proven symbolically: {dname}' = "
            f"-{vname} {dname} cos^2({hname})/(1 + {dname}) (eq. 7) and {hname}' = "
            f"-{k2name} tanh({k3name} {hname}) (eq. 6)")
    return GoToGoal(distance=_lambdify(a, symbol(dname)), heading=_lambdify(a, symbol(hname)),
                    vmax=vname, k2=k2name, k3=k3name, target_distance=None,
                    target_expr=df_expr, proven=True, text=text)


def _go_to_goal_inputs(a: HybridAutomaton, gtg: "GoToGoal", entries: Sequence[Entry]
                       ) -> tuple[list[tuple[float, ...]], dict | None]:
    """(d0, th0, df, vmax, k2, k3) per entry, and None, or a dict saying which of the
    certificate's hypotheses fail (then the certificate is not used at all).

    The bound needs vmax > 0, k2 > 0, k3 > 0 (thR' = -k2 tanh(k3 thR) then brings thR
    to 0 and eq. (7) makes d decrease), 0 < df and finite d0 >= 0, th0 (the logarithms
    ln(d0/df) and ln sinh(k3 |thR|)).
    """
    out, failed = [], []
    for e in entries:
        pv = dict(zip(a.parameter_names, e.parameters))
        t_ = np.zeros(1)
        X, R, Pm = e.x.reshape(-1, 1), e.registers.reshape(-1, 1), \
            e.parameters.reshape(-1, 1)
        why = []
        try:
            with np.errstate(all="ignore"):
                d0 = float(gtg.distance(t_, X, R, Pm)[0])
                th0 = float(gtg.heading(t_, X, R, Pm)[0])
            df = float(a.substitute_parameters(gtg.target_expr).subs(
                {symbol(k): v for k, v in pv.items()}))
        except (TypeError, ValueError, ArithmeticError) as exc:
            d0 = th0 = df = math.nan
            why.append(f"not evaluated ({exc})")
        vm, k2, k3 = (float(pv[n]) for n in (gtg.vmax, gtg.k2, gtg.k3))
        for name, value, ok in ((gtg.vmax, vm, vm > 0), (gtg.k2, k2, k2 > 0),
                                (gtg.k3, k3, k3 > 0), ("df", df, df > 0),
                                ("d0", d0, d0 >= 0 and math.isfinite(d0)),
                                ("thR0", th0, math.isfinite(th0))):
            if not (ok and math.isfinite(value)):
                why.append(f"{name} = {value:g}")
        if why:
            failed.append((e, why))
        out.append((d0, th0, df, vm, k2, k3))
    if not failed:
        return out, None
    e, why = failed[0]
    return out, {"entries": len(failed), "of": len(entries), "first_seed": e.seed,
                 "failed": why,
                 "hypotheses": f"{gtg.vmax} > 0, {gtg.k2} > 0, {gtg.k3} > 0, df > 0, "
                               "d0 >= 0 finite, thR0 finite"}


def go_to_goal_bound(d0: float, th0: float, df: float, vmax: float, k2: float,
                     k3: float, grid: int = THETA_GRID) -> tuple[float, float]:
    """Certified time for d to fall from d0 to df under eqs. (6)-(7).

    Parameters
    ----------
    d0, df : float
        Initial and target distance [m], d0 > 0, df > 0.
    th0 : float
        Initial heading error theta_R [rad], |th0| <= pi.
    vmax, k2, k3 : float
        Gains of eq. (3) [m/s], [rad/s], [1/rad].

    Returns
    -------
    (bound [s], th* [rad]) minimising t*(th*) + (ln(d0/df) + d0 - df)/(vmax cos^2 th*)
    over a grid of th* in (0, pi/2); every grid value is itself a valid bound.

    Raises ValueError when the hypotheses fail (vmax, k2, k3, df > 0; d0, th0 finite):
    the bound is then not a bound.
    """
    _check_hypotheses(d0, th0, df, vmax, k2, k3)
    if d0 <= df:
        return 0.0, 0.0
    L = math.log(d0 / df) + d0 - df
    ths = np.linspace(0, math.pi / 2, grid + 2)[1:-1]
    a0 = abs(th0)
    with np.errstate(over="ignore"):
        # ln(sinh(k3 a0)/sinh(k3 th)) computed stably for large arguments.
        t_star = np.where(a0 > ths, (_log_sinh(k3 * a0) - _log_sinh(k3 * ths)) / (k2 * k3),
                          0.0)
    total = t_star + L / (vmax * np.cos(ths) ** 2)
    i = int(np.argmin(total))
    return float(total[i]) * (1 + BOUND_MARGIN), float(ths[i])


def _check_hypotheses(d0, th0, df, vmax, k2, k3) -> None:
    bad = [f"{n} = {v!r}" for n, v, ok in
           (("vmax", vmax, vmax > 0), ("k2", k2, k2 > 0), ("k3", k3, k3 > 0),
            ("df", df, df > 0), ("d0", d0, d0 >= 0), ("th0", th0, True))
           if not (ok and math.isfinite(v))]
    if bad:
        raise ValueError("the go-to-goal bound needs vmax > 0, k2 > 0, k3 > 0, df > 0 "
                         "and finite d0 >= 0, th0: " + ", ".join(bad))


def _log_sinh(x):
    x = np.asarray(x, float)
    return np.where(x > 20, x - math.log(2), np.log(np.sinh(np.minimum(x, 20)) + 1e-300))


def go_to_goal_exact(d0: float, th0: float, df: float, vmax: float, k2: float,
                     k3: float) -> float:
    """Exact time for d: d0 -> df from the closed-form solution of eqs. (6)-(7).

    sinh(k3 thR(t)) = sinh(k3 thR(0)) exp(-k2 k3 t), and
    ln d(t) + d(t) = ln d0 + d0 - vmax int_0^t cos^2 thR(s) ds.
    Raises ValueError when the hypotheses of :func:`go_to_goal_bound` fail.
    """
    _check_hypotheses(d0, th0, df, vmax, k2, k3)
    if d0 <= df:
        return 0.0
    L = math.log(d0 / df) + d0 - df
    s0 = math.sinh(k3 * th0) if abs(k3 * th0) < 700 else math.copysign(math.inf, th0)

    def theta(t):
        return math.asinh(s0 * math.exp(-k2 * k3 * t)) / k3 if math.isfinite(s0) else \
            math.copysign(abs(th0) - k2 * t, th0)

    def integral(T):
        val, _ = integrate.quad(lambda s: math.cos(theta(s)) ** 2, 0, T, limit=200,
                                epsabs=1e-13, epsrel=1e-12)
        return vmax * val - L

    hi, _ = go_to_goal_bound(d0, th0, df, vmax, k2, k3, grid=200)
    hi = max(hi, 1e-9) * 1.01 + 1e-9
    if integral(hi) < 0:
        return math.inf
    return float(optimize.brentq(integral, 0.0, hi, xtol=1e-13, rtol=1e-13))


def paper_bound(d0: float, th0: float, df: float, vmax: float, k2: float, k3: float,
                theta_a: float = PAPER_THETA_A, theta_b: float = PAPER_THETA_B
                ) -> tuple[float, dict]:
    """The paper's T_f <= Delta t1 + Delta t2 (Section III-C) with its epsilons.

    Delta t1: the linear phase from |thR0| to theta_a with tanh(k3 thR) >= 1 - eps1,
    eps1 = 1 - tanh(k3 theta_a), then the paper's exponential phase (tanh(x) ~ x) from
    theta_a to theta_b, ln(theta_a/theta_b)/(k2 k3); Delta t2 = eq. (8) from d0 to df
    with cos^2 thR = 1 - eps2, eps2 = 1 - cos^2(theta_b).  (The exponential phase is an
    approximation from below -- tanh(x) <= x -- so this is an estimate, not a bound.)
    Raises ValueError when the hypotheses of :func:`go_to_goal_bound` fail.
    """
    _check_hypotheses(d0, th0, df, vmax, k2, k3)
    a0 = abs(th0)
    eps1 = 1 - math.tanh(k3 * theta_a)
    eps2 = 1 - math.cos(theta_b) ** 2
    dt1_lin = max(0.0, a0 - theta_a) / (k2 * (1 - eps1))
    dt1_exp = (math.log(min(a0, theta_a) / theta_b) / (k2 * k3)) if a0 > theta_b else 0.0
    dt2 = ((math.log(d0 / df) + d0 - df) / (vmax * (1 - eps2))) if d0 > df else 0.0
    return dt1_lin + dt1_exp + dt2, {"eps1": eps1, "eps2": eps2, "theta_a": theta_a,
                                     "theta_b": theta_b, "delta_t1": dt1_lin + dt1_exp,
                                     "delta_t2": dt2}


# ------------------------------------------------------------------ intervals
_IV_PI = iv.pi


def _iv_monotone(f: Callable, x) -> Any:
    """Enclosure of an increasing function from enclosures at the endpoints."""
    lo = f(iv.mpf(x.a))
    hi = f(iv.mpf(x.b))
    return iv.mpf([lo.a, hi.b])


def _iv_tanh(x):
    return _iv_monotone(lambda y: 1 - 2 / (iv.exp(2 * y) + 1), x)


def _iv_atan(x):
    return _iv_monotone(lambda y: iv.atan2(y, iv.mpf(1)), x)


def _iv_sinh(x):
    return _iv_monotone(lambda y: (iv.exp(y) - iv.exp(-y)) / 2, x)


def _iv_cosh(x):
    e = (iv.exp(x) + iv.exp(-x)) / 2
    if x.a <= 0 <= x.b:
        return iv.mpf([1, e.b])
    return e


def _iv_abs(x):
    if x.a >= 0:
        return x
    if x.b <= 0:
        return -x
    return iv.mpf([0, max(-x.a, x.b).b])


def _iv_hull(*xs):
    return iv.mpf([min(x.a for x in xs).a, max(x.b for x in xs).b])


def interval_eval(expr: sympy.Basic, env: Mapping[sympy.Symbol, Any]) -> Any:
    """Rigorous enclosure (mpmath.iv, outward rounding) of ``expr`` over a box.

    Parameters
    ----------
    expr : sympy expression of the symbols in ``env`` (lets expanded)
    env : symbol -> mpmath.iv.mpf interval

    Raises NotImplementedError for functions without an interval extension here.
    """
    e = expr
    if e.is_Symbol:
        return env[e]
    if e is sympy.pi:
        return _IV_PI
    if e.is_Integer:
        return iv.mpf(int(e))
    if e.is_Rational:
        return iv.mpf(int(e.p)) / iv.mpf(int(e.q))
    if e.is_Float:
        return iv.mpf(mpmath.mpf(e._mpf_))
    if e.is_NumberSymbol:
        return iv.mpf(str(sympy.N(e, 30)))  # pragma: no cover - only pi/E in practice
    args = [interval_eval(x, env) for x in e.args] if not isinstance(e, sympy.Piecewise) \
        else None
    if e.is_Add:
        out = args[0]
        for x in args[1:]:
            out = out + x
        return out
    if e.is_Mul:
        out = args[0]
        for x in args[1:]:
            out = out * x
        return out
    if e.is_Pow:
        base, ex = args
        p = e.args[1]
        if p.is_Integer:
            n = int(p)
            if n >= 0:
                return base ** n
            return iv.mpf(1) / (base ** (-n))
        if p == sympy.Rational(1, 2):
            if base.a < 0:
                raise NotImplementedError("sqrt of an interval reaching below 0")
            return iv.sqrt(base)
        if p == sympy.Rational(-1, 2):
            if base.a <= 0:
                raise NotImplementedError("1/sqrt of an interval reaching 0")
            return 1 / iv.sqrt(base)
        if base.a <= 0:
            raise NotImplementedError("real power of an interval reaching 0")
        return iv.exp(ex * iv.log(base))
    f = type(e)
    table = {sympy.sin: iv.sin, sympy.cos: iv.cos, sympy.exp: iv.exp,
             sympy.tanh: _iv_tanh, sympy.atan: _iv_atan, sympy.sinh: _iv_sinh,
             sympy.cosh: _iv_cosh, sympy.Abs: _iv_abs}
    if f in table:
        return table[f](args[0])
    if f is sympy.log:
        if args[0].a <= 0:
            raise NotImplementedError("log of an interval reaching 0")
        return iv.log(args[0])
    if f is sympy.tan:
        lo, hi = args[0].a, args[0].b
        if (hi - lo).b >= math.pi or math.floor(float((lo / _IV_PI).a) + 0.5) != \
                math.floor(float((hi / _IV_PI).b) + 0.5):
            raise NotImplementedError("tan over a pole")
        return iv.tan(args[0])
    if f is sympy.atan2:
        return iv.atan2(args[0], args[1])
    if f is sympy.sign:
        x = args[0]
        if x.a > 0:
            return iv.mpf(1)
        if x.b < 0:
            return iv.mpf(-1)
        return iv.mpf([-1, 1])
    if f is sympy.Min:
        return iv.mpf([min(x.a for x in args).a, min(x.b for x in args).b])
    if f is sympy.Max:
        return iv.mpf([max(x.a for x in args).a, max(x.b for x in args).b])
    if f is wrap:
        x = args[0]
        if x.a > -_IV_PI.a and x.b <= _IV_PI.a:
            return x
        return iv.mpf([-_IV_PI.b, _IV_PI.b])
    if f is sinc:
        x = args[0]
        if x.a > 0 or x.b < 0:
            return iv.sin(x) / x
        return iv.mpf([-0.2173, 1])       # global range of sin(x)/x (min -0.21723...)
    if isinstance(e, sympy.Piecewise):
        return _iv_hull(*(interval_eval(branch, env) for branch, _ in e.args))
    raise NotImplementedError(f"no interval extension of {f.__name__}")


@dataclass(frozen=True)
class RateProof:
    """Outcome of one rate inequality: W' <= -c (kind "linear") or W' <= -alpha W
    ("exponential") on the box where the target does not hold."""

    kind: str
    function: str
    rate: float
    proven: bool
    boxes: int
    reason: str
    level: float

    def to_dict(self) -> dict:
        return {"kind": self.kind, "function": self.function, "rate": self.rate,
                "proven": self.proven, "boxes": self.boxes, "reason": self.reason,
                "level": self.level}


def _forms(F: sympy.Expr) -> list[sympy.Expr]:
    """Equivalent forms of F whose enclosures are intersected (each is rigorous):
    the expanded and, for small expressions, the factored form (fewer repeated
    variables, less overestimation)."""
    forms = [F]
    if sympy.count_ops(F) <= FACTOR_MAX_OPS:
        try:
            f = sympy.factor(F)
            if f != F:
                forms.append(f)
        except (sympy.PolynomialError, NotImplementedError, ValueError):
            pass
    return forms


def prove_rate(F: sympy.Expr, H: sympy.Expr, box: Mapping[sympy.Symbol, tuple[float, float]],
               *, max_boxes: int = MAX_BOXES, deadline: float | None = None,
               equivalent: Sequence[sympy.Expr] = ()) -> tuple[bool, int, str]:
    """Prove F <= 0 on the part of ``box`` where H > 0, by interval branch and bound.

    Returns (proven, boxes examined, reason when not proven).  A box is settled when
    the enclosure of F is <= 0 or that of H is <= 0; otherwise its centre is checked
    (F > 0 and H > 0 there: a counterexample) and it is bisected along its widest
    side relative to the original box.  ``equivalent`` : other forms of F (equal to it
    identically, e.g. before expansion); the smallest upper bound of all is used.
    Variables are bisected in the order of ``box`` (give it sorted: the order decides
    ties).
    """
    syms = list(box)
    width0 = {s: max(box[s][1] - box[s][0], 1e-300) for s in syms}
    forms = _forms(F) + [f for f in equivalent if f != F]
    try:
        return _prove_batched(forms, H, syms, box, max_boxes, deadline)
    except UnsupportedExpression:
        pass                      # a function verify.interval does not know: mpmath.iv
    f_num = sympy.lambdify(syms, F, modules=[NUMPY_FUNCTIONS, "numpy"])
    h_num = sympy.lambdify(syms, H, modules=[NUMPY_FUNCTIONS, "numpy"])
    stack = [dict(box)]
    n = 0
    while stack:
        if n >= max_boxes:
            return False, n, f"budget of {max_boxes} boxes exhausted"
        if deadline is not None and time.perf_counter() > deadline:
            return False, n, "time budget exhausted"
        b = stack.pop()
        n += 1
        env = {s: iv.mpf([lo, hi]) for s, (lo, hi) in b.items()}
        try:
            hv = interval_eval(H, env)
            if hv.b <= 0:
                continue
            if min(interval_eval(f, env).b for f in forms) <= 0:
                continue
        except (NotImplementedError, ZeroDivisionError) as exc:
            if all(hi - lo <= 1e-9 * width0[s] for s, (lo, hi) in b.items()):
                return False, n, f"interval evaluation failed: {exc}"
        mid = [0.5 * (lo + hi) for lo, hi in (b[s] for s in syms)]
        with np.errstate(all="ignore"):
            fm, hm = float(f_num(*mid)), float(h_num(*mid))
        if hm > 0 and fm > 0:
            return False, n, ("counterexample at "
                              + ", ".join(f"{s}={v:.6g}" for s, v in zip(syms, mid)))
        s_split = max(syms, key=lambda s: (b[s][1] - b[s][0]) / width0[s])
        lo, hi = b[s_split]
        if hi - lo <= 1e-12 * max(1.0, abs(lo), abs(hi)):
            return False, n, "boxes too small (the inequality is tight somewhere)"
        m = 0.5 * (lo + hi)
        stack.append({**b, s_split: (lo, m)})
        stack.append({**b, s_split: (m, hi)})
    return True, n, ""


def _prove_batched(forms: Sequence[sympy.Expr], H: sympy.Expr, syms: Sequence[sympy.Symbol],
                   box: Mapping[sympy.Symbol, tuple[float, float]], max_boxes: int,
                   deadline: float | None) -> tuple[bool, int, str]:
    """:func:`prove_rate` with :mod:`verify.interval` (outward rounding, vectorised):
    all pending boxes are examined together, generation after generation (children
    in a fixed order), so the outcome and the count of boxes are deterministic.

    Raises UnsupportedExpression when a form has a construct verify.interval lacks.
    """
    progs = [compile_program(f, syms) for f in forms]
    prog_h = compile_program(H, syms)
    lo = np.array([[float(box[s][0]) for s in syms]])
    hi = np.array([[float(box[s][1]) for s in syms]])
    width0 = np.maximum(hi[0] - lo[0], 1e-300)
    n = 0
    while len(lo):
        if n >= max_boxes:
            return False, n, f"budget of {max_boxes} boxes exhausted"
        if deadline is not None and time.perf_counter() > deadline:
            return False, n, "time budget exhausted"
        take = min(len(lo), max_boxes - n)
        L, U, lo, hi = lo[:take], hi[:take], lo[take:], hi[take:]
        n += take
        with np.errstate(all="ignore"):
            _, h_hi = prog_h.interval(L, U)
            f_hi = np.min(np.stack([p.interval(L, U)[1] for p in progs]), axis=0)
            open_ = ~((h_hi <= 0) | (f_hi <= 0))
        # A bound that is 0 up to outward rounding (e.g. 1/2 - x at the edge x = 1/2
        # of a box): mpmath.iv, which keeps exact results exact, may settle it.
        for i in np.flatnonzero(open_ & ((np.abs(h_hi) <= NEAR_ZERO) |
                                         (np.abs(f_hi) <= NEAR_ZERO))):
            env = {s: iv.mpf([L[i, c], U[i, c]]) for c, s in enumerate(syms)}
            try:
                if interval_eval(H, env).b <= 0 or \
                        min(interval_eval(f, env).b for f in forms) <= 0:
                    open_[i] = False
            except (NotImplementedError, ZeroDivisionError, TypeError, KeyError):
                pass
        with np.errstate(all="ignore"):
            L, U = L[open_], U[open_]
            if not len(L):
                continue
            mid = 0.5 * (L + U)
            fm = np.broadcast_to(progs[0].numeric(mid), (len(mid),))
            hm = np.broadcast_to(prog_h.numeric(mid), (len(mid),))
        bad = np.flatnonzero((hm > 0) & (fm > 0))
        if bad.size:
            at = mid[bad[0]]
            return False, n, ("counterexample at "
                              + ", ".join(f"{s}={v:.6g}" for s, v in zip(syms, at)))
        j = np.argmax((U - L) / width0, axis=1)
        rows = np.arange(len(L))
        a, b = L[rows, j], U[rows, j]
        if np.any(b - a <= 1e-12 * np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))):
            return False, n, "boxes too small (the inequality is tight somewhere)"
        m = 0.5 * (a + b)
        U1, L2 = U.copy(), L.copy()
        U1[rows, j] = m
        L2[rows, j] = m
        lo = np.concatenate([lo, L, L2])
        hi = np.concatenate([hi, U1, U])
    return True, n, ""


# ------------------------------------------------------------------ result
@dataclass(frozen=True)
class ConvergenceResult:
    """Outcome of the convergence check (DESIGN.md fields plus evidence)."""

    verdict: str
    mode: str
    target: str
    bound: float | None
    bound_kind: str | None
    observed_max: float | None
    entries: int
    reached: int
    samples: int
    method: str
    worst: dict | None = None
    a_priori_bound: float | None = None
    in_situ: dict = field(default_factory=dict)
    go_to_goal: dict | None = None
    rate: dict | None = None
    explanation: str = ""
    seconds: float = 0.0
    check: str = "convergence"

    def to_dict(self) -> dict:
        return {"check": "convergence", "mode": self.mode, "target": self.target,
                "verdict": self.verdict, "bound": self.bound,
                "bound_kind": self.bound_kind, "observed_max": self.observed_max,
                "entries": self.entries, "reached": self.reached,
                "samples": self.samples, "a_priori_bound": self.a_priori_bound,
                "worst": self.worst, "in_situ": dict(self.in_situ),
                "go_to_goal": self.go_to_goal, "rate": self.rate,
                "method": self.method, "explanation": self.explanation,
                "seconds": self.seconds}

    def summary(self) -> str:
        b = ("no bound" if self.bound is None
             else f"bound {self.bound:.4g} s ({self.bound_kind})")
        o = ("no observed time" if self.observed_max is None
             else f"observed max {self.observed_max:.4g} s")
        return (f"convergence {self.mode} -> {self.target}: {self.verdict} -- {b}, {o} "
                f"over {self.entries} entries ({self.reached} reached)")


def _box_for(a: HybridAutomaton, options: ConvergenceOptions, syms: set,
             entries: Sequence[Entry], obs: Sequence[Observation]
             ) -> tuple[dict, str]:
    """The proof box: declared domain where given, observed hull (+margin) elsewhere."""
    declared: dict[str, tuple[float, float]] = {}
    source = "observed"
    if options.domain:
        declared = {n: (lo, hi) for n, lo, hi in options.domain}
        source = "checks.convergence.domain"
    else:
        lyap = a.checks.get("lyapunov") if isinstance(a.checks.get("lyapunov"), Mapping) \
            else None
        dom = None
        if lyap:
            doms = lyap.get("domains")
            if isinstance(doms, Mapping) and isinstance(doms.get(options.mode), Mapping):
                dom = doms[options.mode]
            elif isinstance(lyap.get("domain"), Mapping):
                dom = lyap["domain"]
        if dom:
            try:
                declared = {str(k): (float(v[0]), float(v[1])) for k, v in dom.items()}
                source = "checks.lyapunov domain of the mode"
            except (TypeError, ValueError, IndexError):
                declared = {}
    box: dict[sympy.Symbol, tuple[float, float]] = {}
    values: dict[str, np.ndarray] = {}
    if entries:
        X = np.stack([e.x for e in entries])
        lo = np.min(np.stack([o.lo for o in obs] + [X.min(axis=0)]), axis=0)
        hi = np.max(np.stack([o.hi for o in obs] + [X.max(axis=0)]), axis=0)
        for i, n in enumerate(a.state):
            values[n] = np.array([lo[i], hi[i]])
        for i, n in enumerate(a.registers):
            values[n] = np.array([e.registers[i] for e in entries])
        for i, n in enumerate(a.parameter_names):
            values[n] = np.array([e.parameters[i] for e in entries])
    for s in sorted(syms, key=lambda u: u.name):
        n = s.name
        if n in declared:
            box[s] = declared[n]
        elif n in values:
            lo, hi = float(np.min(values[n])), float(np.max(values[n]))
            if n in a.state:
                pad = BOX_MARGIN * (hi - lo) + 1e-9 * (1 + abs(hi))
                lo, hi = lo - pad, hi + pad
            box[s] = (lo, hi)
    return box, source


def _candidates(a: HybridAutomaton, mode: str, g: sympy.Expr
                ) -> list[tuple[str, sympy.Expr, sympy.Expr]]:
    """Functions W and levels Wf with {W <= Wf} = the target {g <= 0}."""
    state = {symbol(s) for s in a.state}
    out = [(f"g = {g}", g, sympy.S.Zero)]
    const = sympy.Add(*[t for t in sympy.Add.make_args(g) if not t.free_symbols & state])
    W = sympy.expand(g - const)
    if const != 0 and W != 0:
        out.append((str(W), W, -const))
    q = a.mode(mode)
    if q.lyapunov is not None:
        V = a.expand(q.lyapunov)
        rest = sympy.expand(g - V)
        if not rest.free_symbols & state and sympy.expand(V - W) != 0:
            out.append((f"V_{mode}", V, -rest))
    return out


def _rate_bounds(a: HybridAutomaton, options: ConvergenceOptions, entries, obs,
                 deadline: float) -> tuple[list[float] | None, dict | None, bool]:
    """Per-entry bounds from proven (or estimated) rate inequalities.

    For each candidate (W, Wf) with {W <= Wf} the target: W' <= -c (linear) and, when
    Wf > 0 on the box, W' <= -alpha W (exponential), on the box where W > Wf.  Rates
    are estimated on random points of the box, then proven by branch and bound at
    :data:`RATE_FRACTIONS` of the estimate.  Per entry the smallest bound among the
    proven candidates is used (among the estimates when none is proven).
    """
    guard = _target_guard(a, options.target)
    g = sympy.expand(a.expand(guard.function))
    q = a.mode(options.mode)
    if TIME in g.free_symbols or any(TIME in a.expand(f).free_symbols for f in q.flow):
        return None, {"reason": "the flow or target depends on t"}, False
    results: list = []
    jobs = []
    for label, W, level in _candidates(a, options.mode, g):
        Wdot_raw = _lie(a, options.mode, W)
        Wdot = sympy.expand(Wdot_raw)
        # Sorted by name: a set's order follows the string hash (PYTHONHASHSEED) and
        # would decide which random numbers go to which variable, and the order of
        # bisection, so the verdict would change from one interpreter to the next.
        syms = sorted((Wdot.free_symbols | W.free_symbols | level.free_symbols) - {TIME},
                      key=lambda u: u.name)
        box, source = _box_for(a, options, syms, entries, obs)
        if set(box) != set(syms):
            missing = sorted(s.name for s in set(syms) - set(box))
            results.append({"function": label, "proven": False,
                            "reason": f"no range for {missing}"})
            continue
        H = W - level                                  # > 0: target not reached
        syml = list(syms)
        env = {s: iv.mpf(list(box[s])) for s in syml}
        try:
            level_positive = bool(interval_eval(level, env).a > 0)
        except (NotImplementedError, ZeroDivisionError):
            level_positive = False
        # Each inequality in the expanded form and as derived (products of factors
        # such as (v - vref)*(-k*(v - vref)) enclose far tighter than expanded sums).
        kinds = [("linear", lambda c, Wdot=Wdot, Wr=Wdot_raw: (Wdot + c, [Wr + c]))]
        if level_positive:
            kinds.append(("exponential", lambda al, Wdot=Wdot, W=W, Wr=Wdot_raw:
                          (Wdot + al * W, [Wr + al * W])))
        rng = np.random.default_rng(0)
        pts = [rng.uniform(box[s][0], box[s][1], RATE_SAMPLES) for s in syml]
        f_w = sympy.lambdify(syml, W, modules=[NUMPY_FUNCTIONS, "numpy"])
        f_l = sympy.lambdify(syml, level, modules=[NUMPY_FUNCTIONS, "numpy"])
        f_wd = sympy.lambdify(syml, Wdot, modules=[NUMPY_FUNCTIONS, "numpy"])
        with np.errstate(all="ignore"):
            wv = np.broadcast_to(np.asarray(f_w(*pts), float), (RATE_SAMPLES,))
            lv = np.broadcast_to(np.asarray(f_l(*pts), float), (RATE_SAMPLES,))
            wdv = np.broadcast_to(np.asarray(f_wd(*pts), float), (RATE_SAMPLES,))
            region = (wv - lv > 0) & np.isfinite(wdv)
        common = {"function": label, "W": W, "Wfn": f_w, "Lfn": f_l, "syms": syml,
                  "box": {s.name: list(box[s]) for s in syml}, "box_source": source}
        for kind, make in kinds:
            if not region.any():
                continue
            with np.errstate(all="ignore"):
                if kind == "linear":
                    est = float(np.min(-wdv[region]))
                else:
                    est = float(np.min(-wdv[region] / wv[region]))
            if not (est > 0 and math.isfinite(est)):
                results.append({"function": label, "kind": kind, "proven": False,
                                "rate": est if math.isfinite(est) else None,
                                "reason": "sampled rate not negative"})
                continue
            jobs.append((kind, est, make, H, {s: box[s] for s in syml}, common))
    # Exponential rates first (usually cheap to prove and the tighter bound for
    # exponentially converging modes), then linear ones; one budget of boxes for all
    # proofs (deterministic, unlike a wall-clock budget).
    jobs.sort(key=lambda j: j[0] != "exponential")
    spent = 0
    for kind, est, make, H, box, common in jobs:
        done, boxes, why = False, 0, ""
        for frac in RATE_FRACTIONS:
            left = MAX_TOTAL_BOXES - spent
            if left <= 0:
                why = f"total budget of {MAX_TOTAL_BOXES} boxes for all proofs exhausted"
                break
            rate = est * frac
            F, other = make(sympy.Float(rate))
            ok, boxes, why = prove_rate(F, H, box, max_boxes=min(MAX_BOXES, left),
                                        deadline=deadline, equivalent=other)
            spent += boxes
            if ok:
                results.append({**common, "kind": kind, "rate": rate,
                                "proven": True, "boxes": boxes})
                done = True
                break
            if "budget" in why:
                break          # a smaller rate would not be cheaper to prove
        if not done:
            results.append({**common, "kind": kind, "rate": est * RATE_FRACTIONS[0],
                            "proven": False, "boxes": boxes, "reason": why})
    usable = [r for r in results if "Wfn" in r]
    if not usable:
        return None, {"candidates": [_clean(r) for r in results]}, False
    proven = [r for r in usable if r["proven"]]
    chosen_set = proven or usable

    def bound_of(r, e: Entry) -> float:
        env = []
        for s in r["syms"]:
            n = s.name
            if n in a.state:
                env.append(e.x[a.state.index(n)])
            elif n in a.registers:
                env.append(e.registers[a.registers.index(n)])
            else:
                env.append(e.parameters[a.parameter_names.index(n)])
        w0, wf = float(r["Wfn"](*env)), float(r["Lfn"](*env))
        if w0 <= wf:
            return 0.0
        if r["kind"] == "linear":
            return (w0 - wf) / r["rate"] * (1 + BOUND_MARGIN)
        return math.log(w0 / wf) / r["rate"] * (1 + BOUND_MARGIN)

    per_candidate = [[bound_of(r, e) for e in entries] for r in chosen_set]
    best = [min(range(len(chosen_set)), key=lambda j: per_candidate[j][i])
            for i in range(len(entries))]
    bounds = [per_candidate[best[i]][i] for i in range(len(entries))]
    # Report first the candidate that gives the largest (worst-case) bound.
    worst_i = max(range(len(entries)), key=lambda i: bounds[i]) if entries else 0
    order = sorted(range(len(chosen_set)), key=lambda j: j != best[worst_i])
    info = {"candidates": [_clean(r) for r in results],
            "used": [_clean(chosen_set[j]) for j in order]}
    return bounds, info, bool(proven)


def _clean(r: dict) -> dict:
    return {k: v for k, v in r.items() if k not in ("W", "Wfn", "Lfn", "syms")}


def _in_box(obs: Observation, a: HybridAutomaton, box: Mapping[str, list]) -> bool:
    for i, n in enumerate(a.state):
        if n in box:
            lo, hi = box[n]
            if obs.lo[i] < lo - 1e-12 or obs.hi[i] > hi + 1e-12:
                return False
    return True


def summarize(a: HybridAutomaton, records: Sequence[EntryRecord],
              options: ConvergenceOptions, *, replay=None, seconds: float = 0.0,
              time_budget: float = TIME_BUDGET) -> ConvergenceResult:
    """Observed times of every entry, certified bounds, and the verdict.

    Floating-point warnings (overflow, log of a negative number in a user's
    expression, ...) are not printed: every such value is handled (nan/inf are
    reported as such, never used as a bound).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with np.errstate(all="ignore"):
            return _summarize(a, records, options, replay=replay, seconds=seconds,
                              time_budget=time_budget)


def _summarize(a: HybridAutomaton, records: Sequence[EntryRecord],
               options: ConvergenceOptions, *, replay=None, seconds: float = 0.0,
               time_budget: float = TIME_BUDGET) -> ConvergenceResult:
    t0 = time.perf_counter()
    entries = [e for r in records for e in r.entries]
    obs = observe_times(a, entries, options)
    times = [o.time for o in obs]
    in_situ = {"reached_before_leaving": sum(e.reached is not None for e in entries),
               "left_first": sum(e.reached is None and e.left_by != Status.HORIZON.value
                                 for e in entries),
               "run_ended_first": sum(e.reached is None and e.left_by == Status.HORIZON.value
                                      for e in entries),
               "left_by": _count(e.left_by for e in entries)}
    bounds: list[float] | None = None
    kind = None
    gtg_info = rate_info = None
    method = "re-simulation of every entry with the mode held (exact event location)"
    gtg = detect_go_to_goal(a, options)
    gtg_rejected = None
    gtg_values = []
    if gtg is not None and entries:
        gtg_values, gtg_rejected = _go_to_goal_inputs(a, gtg, entries)
    if gtg is not None and entries and gtg_rejected is None:
        bounds, exact, paper, paper_parts = [], [], [], []
        d0s = []
        for d0, th0, df, vm, k2, k3 in gtg_values:
            b, _ = go_to_goal_bound(d0, th0, df, vm, k2, k3)
            bounds.append(b)
            try:
                exact.append(go_to_goal_exact(d0, th0, df, vm, k2, k3))
            except (ArithmeticError, ValueError, RuntimeError):
                exact.append(math.nan)
            pb, parts = paper_bound(d0, th0, df, vm, k2, k3)
            paper.append(pb)
            paper_parts.append(parts)
            d0s.append((d0, df, vm, k2, k3))
        kind = "certified"
        method = ("go-to-goal: " + gtg.text + "; bound min over th* of t*(th*) + "
                  "(ln(d0/df) + d0 - df)/(vmax cos^2 th*) from the exact thR(t); "
                  + method)
        errs = [abs(t - x) for t, x in zip(times, exact) if t is not None
                and math.isfinite(x)]
        over_paper = sum(1 for t, p in zip(times, paper) if t is not None and t > p)
        slowest = max(range(len(entries)), key=lambda i: -1.0 if times[i] is None
                      else times[i])
        paper_eps = {**paper_parts[slowest], "entry": "the slowest observed entry"}
        dmax = max(d0s, key=lambda v: v[0])
        a_priori, _ = go_to_goal_bound(dmax[0], math.pi, *dmax[1:])
        finite_paper = [p for p in paper if math.isfinite(p)]
        gtg_info = {"identities": gtg.text,
                    "paper_bound_max": max(finite_paper) if finite_paper else None,
                    "paper_epsilons": paper_eps, "entries_over_paper_bound": over_paper,
                    "exact_max": max((x for x in exact if math.isfinite(x)), default=None),
                    "observed_vs_exact_max_error": max(errs) if errs else None,
                    "a_priori": {"bound": a_priori, "d0_max": dmax[0],
                                 "theta0_max": math.pi}}
    elif entries:
        deadline = t0 + time_budget
        bounds, rate_info, proven = _rate_bounds(a, options, entries, obs, deadline)
        if bounds is not None:
            kind = "certified" if proven else "unproven estimate"
            used = rate_info["used"][0]
            method = (f"rate inequality {used['function']}' <= "
                      + (f"-{used['rate']:.4g}" if used["kind"] == "linear"
                         else f"-{used['rate']:.4g} {used['function']}")
                      + (" proven by interval branch and bound (mpmath.iv) on the box "
                         f"({used['box_source']})" if proven else
                         " estimated from samples (not proven: "
                         f"{used.get('reason', '')})") + "; " + method)
            if proven:
                covered = [_in_box(o, a, used["box"]) for o in obs]
                if not all(covered):
                    rate_info["entries_outside_box"] = int(sum(not c for c in covered))
                    bounds = [b if c else math.nan for b, c in zip(bounds, covered)]
    # Verdict.
    worst = None
    violations = []
    above: list[int] = []
    if bounds is not None:
        above = [i for i, (o, b) in enumerate(zip(obs, bounds))
                 if math.isfinite(b) and o.time is not None and o.time > b + TIME_TOL]
        recheck = dict(zip(above, observe_times(a, [entries[i] for i in above], options,
                                                settings=RECHECK_SETTINGS)))
        recheck_how = ", ".join(f"{k} {v}" for k, v in RECHECK_SETTINGS.items())
        for i, (e, o, b) in enumerate(zip(entries, obs, bounds)):
            if not math.isfinite(b):
                continue
            if i in recheck:
                if recheck[i].time is not None:
                    times[i] = recheck[i].time
                if recheck[i].time is None or times[i] > b + TIME_TOL:
                    violations.append((e, times[i], b, "observed time above the bound "
                                       f"(also when re-simulated with {recheck_how})"))
            elif o.time is None and options.horizon > b + TIME_TOL:
                violations.append((e, options.horizon, b,
                                   f"not reached within the horizon ({o.status})"))
            elif e.reached is None and e.stay > b + TIME_TOL and \
                    e.left_by != Status.HORIZON.value:
                violations.append((e, e.stay, b, "stayed longer without reaching"))
    if violations:
        e, t_, b, why = violations[0]
        worst = {"seed": e.seed, "t_entry": e.t, "time": t_, "bound": b, "why": why}
    elif entries:
        i = max(range(len(entries)), key=lambda i: (times[i] if times[i] is not None
                                                     else -1.0))
        e = entries[i]
        worst = {"seed": e.seed, "t_entry": e.t, "time": times[i],
                 "bound": bounds[i] if bounds else None}
    if worst is not None and replay is not None and worst.get("seed") is not None:
        worst["replay"] = replay(worst["seed"])
    finite = [b for b in (bounds or []) if math.isfinite(b)]
    bound = max(finite) if finite else None
    unreached = sum(t is None for t in times)
    covered_all = bounds is not None and len(finite) == len(entries)
    if not entries:
        verdict = "unknown"
    elif violations and kind == "certified":
        verdict = "fail"
    elif kind == "certified" and covered_all and not unreached:
        verdict = "pass"
    else:
        verdict = "unknown"
    reached_t = [t for t in times if t is not None]
    observed_max = max(reached_t) if reached_t else None
    text = _explain(options, entries, times, bound, kind, observed_max, in_situ,
                    gtg_info, rate_info, violations, unreached, verdict, gtg_rejected)
    if above:
        cleared = len(above) - sum(v[3].startswith("observed time above") for v in violations)
        text += (f" {len(above)} observed time(s) above their bound with the file's "
                 f"settings were re-simulated with {recheck_how}: {cleared} within it "
                 "(integration error, not a counterexample).")
    return ConvergenceResult(
        verdict=verdict, mode=options.mode, target=options.target, bound=bound,
        bound_kind=kind, observed_max=observed_max, entries=len(entries),
        reached=len(reached_t), samples=len(records), method=method, worst=worst,
        a_priori_bound=(gtg_info or {}).get("a_priori", {}).get("bound"),
        in_situ=in_situ,
        go_to_goal=(gtg_info if gtg_info else
                    {"used": False, "hypotheses_failed": gtg_rejected} if gtg_rejected
                    else None),
        rate=_jsonable(rate_info) if rate_info else None, explanation=text,
        seconds=seconds + time.perf_counter() - t0)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, sympy.Basic):
        return str(x)
    return x


def _count(items) -> dict:
    out: dict[str, int] = {}
    for i in items:
        out[i] = out.get(i, 0) + 1
    return out


def _num(x, spec: str = ".6g") -> str:
    """A number for the explanation: "n/a" for None, "inf"/"nan" spelled out."""
    if x is None:
        return "n/a"
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return format(x, spec)


def _explain(options, entries, times, bound, kind, observed_max, in_situ, gtg, rate,
             violations, unreached, verdict, gtg_rejected=None) -> str:
    if not entries:
        return (f"No run entered mode {options.mode} within {_num(options.horizon, 'g')} "
                f"s: nothing to bound.")
    parts = [f"{len(entries)} entries into {options.mode} over {options.samples} runs; "
             f"each re-simulated with {options.mode} held until {options.target}: "
             f"{len(entries) - unreached} reached it"
             + (f", max {_num(observed_max)} s" if observed_max is not None else "")
             + (f", {unreached} not within {_num(options.horizon, 'g')} s" if unreached
                else "")
             + "."]
    parts.append(f"In the runs themselves {in_situ.get('reached_before_leaving', 0)} "
                 f"reached the target before leaving {options.mode}, "
                 f"{in_situ.get('left_first', 0)} left first "
                 f"({in_situ.get('left_by', {})}).")
    if gtg_rejected:
        parts.append(
            f"Go-to-goal identities hold, but the certificate was not used: its "
            f"hypotheses ({gtg_rejected['hypotheses']}) fail for "
            f"{gtg_rejected['entries']} of {gtg_rejected['of']} entries (e.g. run seed "
            f"{gtg_rejected['first_seed']}: {', '.join(gtg_rejected['failed'])}).")
    if gtg:
        eps = gtg.get("paper_epsilons") or {}
        apr = gtg.get("a_priori") or {}
        err = gtg.get("observed_vs_exact_max_error")
        parts.append(
            f"Go-to-goal: {gtg.get('identities', '')}. Certified per-entry bound (the "
            f"paper's Delta t1 + Delta t2 made rigorous: exact thR(t) from sinh(k3 "
            f"thR(t)) = sinh(k3 thR(0)) exp(-k2 k3 t), then eq. (7) with cos^2 thR >= "
            f"cos^2 th*), max {_num(bound)} s; a priori over |thR(0)| <= pi and d0 <= "
            f"{_num(apr.get('d0_max'), '.4g')}: {_num(apr.get('bound'))} s. The "
            f"paper's own estimate (eps1 = 1 - tanh(k3*10deg) = "
            f"{_num(eps.get('eps1'), '.3g')}, exponential phase to 1deg, eps2 = 1 - "
            f"cos^2(1deg) = {_num(eps.get('eps2'), '.2g')}) is max "
            f"{_num(gtg.get('paper_bound_max'))} s and is below the observed time for "
            f"{gtg.get('entries_over_paper_bound', 0)} entries. Exact solution vs "
            f"simulation: max difference "
            + (f"{_num(err, '.2g')} s." if err is not None else "n/a."))
    elif rate and rate.get("used"):
        u = rate["used"][0]
        parts.append(f"Rate inequality on {u.get('function')} ({u.get('kind')}, rate "
                     f"{_num(u.get('rate'), '.4g')}) on the box {u.get('box')} "
                     f"({u.get('box_source')}): "
                     + ("proven by interval branch and bound" if u.get("proven") else
                        f"unproven estimate ({u.get('reason', '')})")
                     + (f"; bound max {_num(bound)} s" if bound is not None else "") + ".")
        if rate.get("entries_outside_box"):
            parts.append(f"{rate['entries_outside_box']} entries left the proof box: "
                         f"not covered.")
    else:
        parts.append("No bound could be derived" + (f" ({_jsonable(rate)})" if rate else "")
                     + ".")
    if violations:
        e, t_, b, why = violations[0]
        parts.append(f"Violation: run seed {e.seed}, entry at t={_num(e.t)} s: {why} "
                     f"({_num(t_)} s > {_num(b)} s).")
    elif verdict == "pass":
        parts.append("No observed time exceeds its certified bound.")
    return " ".join(parts)


def check_convergence(compiled: CompiledAutomaton, traces: Sequence[Trace],
                      options: ConvergenceOptions, **kwargs) -> ConvergenceResult:
    """Convenience: entries from ``traces``, then :func:`summarize`."""
    consumer = ConvergenceConsumer(options)
    records = [consumer.analyze(compiled, tr) for tr in traces]
    return summarize(compiled.automaton, records, options, **kwargs)
