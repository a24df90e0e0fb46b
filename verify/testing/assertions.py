"""The assertions: Lyapunov decrease at a state, and along a run Branicky's MLF
condition, no Zeno behaviour and the convergence bound; each failure names the
counterexample and the commands that replay it.
"""
from __future__ import annotations

__all__ = ["assert_lyapunov_decrease", "assert_mlf", "assert_no_zeno", "assert_converges"]

import math
import shlex
from dataclasses import replace
from typing import Mapping, Sequence

from hybrid import HybridAutomaton, ModelError
from hybrid.expr import parse_guard

from .cache import _context, _Context, _run_parts
from .evaluation import _batch, lyapunov_rate
from .replay import _replay_text
from .strategies import _scenario_values
from .tuning import LYAPUNOV_TOL, TIME_TOL
from .values import Run


def _where(ctx: _Context) -> str:
    return ctx.path or ctx.automaton.source or ctx.automaton.name


def _seed_text(run, ctx: _Context) -> str:
    """Which run: its seed, the nominal run, or drawn values."""
    trace = run.trace if isinstance(run, Run) else run
    if trace.seed is not None:
        return f"seed {trace.seed}"
    if not isinstance(run, Run):
        return "no seed"
    nominal = _scenario_values(ctx, {}, {})
    if isinstance(run, Run) and not run.scenario.parameters \
            and run.scenario.state == nominal.state:
        return "the nominal run"
    return "drawn values, no seed"


def _fmt_point(point: Mapping[str, float]) -> str:
    return ", ".join(f"{k} = {float(v):.17g}" for k, v in point.items())


# ====================================================================== lyapunov
def assert_lyapunov_decrease(automaton, mode: str, state: Mapping[str, float], *,
                             strict: bool = False, tol: float = LYAPUNOV_TOL,
                             registers: Mapping[str, float] | None = None,
                             t: float | None = None,
                             parameters: Mapping[str, float] | None = None) -> float:
    """Assert that V_mode decreases at ``state``: V-dot <= tol, or with ``strict``
    V-dot < 0 except at the equilibrium (where V <= tol and |V-dot| <= tol).

    Returns V-dot.  The AssertionError gives the state, V, V-dot and the command
    ``verify check FILE --only lyapunov``.  Arguments as :func:`lyapunov_rate`.
    """
    ctx = _context(automaton)
    V, vdot = lyapunov_rate(ctx, mode, state, registers=registers, t=t,
                            parameters=parameters)
    at_eq = abs(V) <= tol and abs(vdot) <= tol
    ok = math.isfinite(vdot) and (vdot < 0 or at_eq if strict else vdot <= tol)
    if ok:
        return vdot
    need = ("V-dot < 0 away from the equilibrium" if strict else f"V-dot <= {tol:g}")
    lines = [f"Lyapunov decrease fails in mode {mode} of {_where(ctx)}:",
             f"  at {_fmt_point(state)}"]
    extra = {k: v for k, v in (registers or {}).items()}
    if t is not None:
        extra["t"] = t
    if extra:
        lines.append(f"  with {_fmt_point(extra)}")
    if parameters:
        lines.append(f"  parameters {_fmt_point(parameters)}")
    lines.append(f"  V = {V:.17g}, V-dot = {vdot:.17g} (required: {need})")
    if ctx.path:
        lines.append(f"  check:  verify check {shlex.quote(ctx.path)} --only lyapunov")
    raise AssertionError("\n".join(lines))


# ====================================================================== mlf
def _plan(a: HybridAutomaton, check: str):
    from ..check import plan_checks
    return getattr(plan_checks(a, only=check), check)


def assert_mlf(run, automaton=None, modes: Sequence[str] | None = None,
               relax: float | None = None, *, rtol: float | None = None,
               atol: float | None = None, per_step: int | None = None):
    """Assert Branicky's MLF condition along one run (:func:`verify.mlf.check_run`):
    V_q non-increasing while q is active, and V_q at each switch into q at most
    max(its value at the previous switch into q, relax) (plus the tolerance).

    ``run`` is a :class:`Run` (from :func:`runs`) or a :class:`hybrid.Trace` with
    ``automaton``.  ``modes``, ``relax``, ``rtol``, ``atol`` and ``per_step`` default
    to the file's ``checks.mlf`` (then the check's defaults).  A run that ended
    before its horizon is checked up to its end.  Returns the
    :class:`verify.mlf.MLFRun`; the AssertionError gives the seed, mode, time, the
    two values and the replay commands.
    """
    from .. import mlf as _mlf
    trace, ctx, _ = _run_parts(run, automaton)
    a = ctx.automaton
    if modes is None and relax is None and rtol is None and atol is None \
            and per_step is None:
        base = _plan(a, "mlf")
    else:
        try:
            base = _plan(a, "mlf")
        except ModelError:
            if modes is None:
                raise
            base = _mlf.MLFOptions(modes=tuple(modes))
    opts = replace(base, modes=tuple(modes) if modes is not None else base.modes,
                   relax=float(relax) if relax is not None else base.relax,
                   rtol=float(rtol) if rtol is not None else base.rtol,
                   atol=float(atol) if atol is not None else base.atol,
                   per_step=int(per_step) if per_step is not None else base.per_step,
                   sprt=None)
    for m in opts.modes:
        if ctx.compiled.lyapunov[a.mode_index(m)] is None:
            raise ValueError(f"mode {m!r} of {a.name} has no lyapunov candidate")
    result = _mlf.check_run(ctx.compiled, trace, opts)
    v = result.violation
    if v is None:
        return result
    lines = [f"MLF condition violated in {_where(ctx)} ({_seed_text(run, ctx)}): "
             f"{v.describe()}",
             f"  mode {v.mode}, {v.kind} at t = {v.t:.17g} s: V = {v.value:.17g}, "
             f"reference {v.reference:.17g} (t = {v.t_reference:.17g} s), allowed up "
             f"to {v.limit:.17g}",
             f"  relax {opts.relax:g}, tolerance {opts.rtol:g}*(1+|V|) + {opts.atol:g}; "
             f"run status {trace.status.value} at t = {trace.t_final:.6g} s",
             _replay_text(run, automaton, "mlf")]
    raise AssertionError("\n".join(lines))


# ====================================================================== zeno
def assert_no_zeno(run, automaton=None, *, window: float | None = None,
                   min_jumps: int | None = None, allow_undecided: bool = False):
    """Assert that a run shows no Zeno accumulation, chatter or instant loop
    (:func:`verify.zeno.analyze_run`), nor -- unless ``allow_undecided`` -- a stop
    at ``max_jumps`` without a recognised pattern.

    ``window`` and ``min_jumps`` default to the file's ``checks.zeno``.  Returns the
    :class:`verify.zeno.ZenoRun`.
    """
    from .. import zeno as _zeno
    trace, ctx, horizon = _run_parts(run, automaton)
    base = _plan(ctx.automaton, "zeno")
    opts = replace(base, horizon=horizon, structural=False,
                   window=window if window is not None else base.window,
                   min_jumps=min_jumps if min_jumps is not None else base.min_jumps)
    zr = _zeno.analyze_run(ctx.compiled, trace, opts)
    bad = {"zeno", "chatter", "zeno_instant"} | (set() if allow_undecided
                                                 else {"undecided"})
    if zr.kind not in bad:
        return zr
    lines = [f"{zr.kind.replace('_', ' ')} in {_where(ctx)} ({_seed_text(run, ctx)}): "
             f"{trace.n_jumps} jumps, status {trace.status.value} at "
             f"t = {trace.t_final:.6g} s"]
    if zr.kind == "zeno" and zr.accumulation is not None:
        acc = zr.accumulation
        lines.append(f"  jump times contract geometrically (ratio {acc.ratio:.4g} per "
                     f"jump over {acc.jumps} jumps in [{acc.t_first:.6g}, "
                     f"{acc.t_last:.10g}] s): accumulation at t_Z = "
                     f"{acc.zeno_time:.10g} +- {acc.zeno_time_error:.2g} s")
    elif zr.kind == "chatter" and zr.chatter is not None:
        ch = zr.chatter
        lines.append(f"  {ch.jumps} jumps {' <-> '.join(ch.modes)} "
                     f"({', '.join(ch.transitions)}) in [{ch.t_start:.6g}, "
                     f"{ch.t_end:.6g}] s, mean dwell {ch.mean_dwell:.3g} s"
                     + (", sliding" if ch.sliding else ""))
    elif zr.kind == "zeno_instant" and zr.instant is not None:
        lines.append(f"  transitions kept firing at t = {zr.instant.t:.10g} s: "
                     f"{' -> '.join(zr.instant.cycle)}")
    elif getattr(zr, "reason", None) and "max_jumps" not in str(trace.status):
        lines.append(f"  undecided: {zr.reason}")
    else:
        lines.append(f"  the run stopped at max_jumps without a recognised pattern: "
                     f"{trace.message}")
    lines.append(_replay_text(run, automaton, "zeno"))
    raise AssertionError("\n".join(lines))


# ====================================================================== convergence
def assert_converges(run, mode: str, target: str, bound: float, automaton=None, *,
                     hold: bool = False) -> list[float | None]:
    """Assert that after each entry into ``mode`` the ``target`` condition (one
    comparison, e.g. ``"d <= dmin"``) holds within ``bound`` seconds.

    Times are measured in the run itself (:func:`verify.convergence.collect_entries`,
    on the dense output).  An entry that stays in the mode longer than ``bound``
    without reaching the target fails; one that leaves the mode (or whose run ends)
    sooner is not decided by the run -- unless ``hold``: then it is re-simulated with
    the mode held active (exact event location, as the convergence check does) for
    ``bound`` seconds.  Returns the time of each entry (None: undecided).
    """
    from .. import convergence as _conv
    trace, ctx, horizon = _run_parts(run, automaton)
    a = ctx.automaton
    a.mode_index(mode)
    guard = parse_guard(target, a.symbols)
    if guard.either:
        raise ValueError(f"target={target!r}: `==` is a surface, not a set a run can "
                         "be in; expected one comparison with < <= > >=")
    key = ("target", target)
    if key not in ctx.cache:
        ctx.cache[key] = _batch(a, guard.function)
    opts = _conv.ConvergenceOptions(mode=mode, target=target, samples=1,
                                    horizon=horizon)
    record = _conv.collect_entries(ctx.compiled, trace, opts, ctx.cache[key],
                                   guard.strict)
    times: list[float | None] = []
    failure = None
    for k, e in enumerate(record.entries):
        if e.reached is not None:
            times.append(e.reached)
            if e.reached > bound + TIME_TOL:
                failure = failure or (k, e, f"the target holds only {e.reached:.10g} s "
                                            f"after the entry")
            continue
        if e.stay > bound + TIME_TOL:
            times.append(None)
            failure = failure or (k, e, f"the run stayed {e.stay:.10g} s in {mode} "
                                        f"without reaching the target (left by "
                                        f"{e.left_by})")
            continue
        if hold:
            held = replace(opts, horizon=float(bound) + TIME_TOL)
            obs = _conv.observe_times(a, [e], held)[0]
            times.append(obs.time)
            if obs.time is None or obs.time > bound + TIME_TOL:
                failure = failure or (k, e, f"with {mode} held from the entry the "
                                            f"target is not reached within {bound:g} s "
                                            f"({obs.status})")
            continue
        times.append(None)
    if failure is None:
        return times
    k, e, why = failure
    point = dict(zip(a.state, map(float, e.x)))
    lines = [f"convergence bound exceeded in {_where(ctx)} ({_seed_text(run, ctx)}): "
             f"entry {k + 1} into {mode} at t = {e.t:.10g} s: {why}; bound "
             f"{bound:g} s for {target!r}",
             f"  state at the entry: {_fmt_point(point)}",
             _replay_text(run, automaton, "convergence")]
    raise AssertionError("\n".join(lines))
