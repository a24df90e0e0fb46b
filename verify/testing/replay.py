"""Replaying a run: the ``verify simulate``/``verify plot`` command lines (with
``--seed`` and ``--set``, checked to reproduce it) or else the Python call.
"""
from __future__ import annotations

__all__ = ["replay_commands"]

import math
import shlex
from typing import Mapping

import numpy as np
import sympy

from hybrid import HybridAutomaton, ModelError, sample_scenario
from hybrid.model import symbol

from .cache import _context, _run_parts, compile_cached
from .tuning import REPLAY_RTOL


def _close(x: float, y: float) -> bool:
    return x == y or (math.isfinite(x) and math.isfinite(y)
                      and abs(x - y) <= REPLAY_RTOL * max(1.0, abs(x), abs(y)))


def _numeric(a: HybridAutomaton, expr, values: Mapping) -> float:
    return float(sympy.N(a.expand(expr).xreplace(values)))


def _initial_of(a: HybridAutomaton) -> tuple[np.ndarray, np.ndarray]:
    """The file's initial state and registers with its parameter values."""
    vals = {symbol(n): v for n, v in a.parameter_dict.items()}
    x = [_numeric(a, e, vals) for e in a.initial.state]
    vals.update({symbol(n): v for n, v in zip(a.state, x)})
    r = [_numeric(a, e, vals) for e in a.initial.registers] if a.registers else []
    return np.array(x, float), np.array(r, float)


def _parameter_sets(current, params: Mapping[str, float], exprs: Mapping,
                    exclude=()) -> dict[str, float]:
    """--set values that make the replay's parameters (``current(sets)``) equal
    ``params``: the plain numbers that differ, then the derived ones that still do."""
    def differing(sets):
        now = current(sets)
        return [n for n, v in params.items()
                if n not in exclude and n in now and not _close(now[n], v)]
    sets = {n: float(params[n]) for n in differing({}) if not exprs[n].free_symbols}
    sets.update({n: float(params[n]) for n in differing(sets)})
    return sets


def _used_outside_initial_state(a: HybridAutomaton) -> set[str]:
    """Names used anywhere but in ``initial.state`` (flows, guards, lets, ...)."""
    exprs: list = [e for _, e in a.lets] + [e for _, e in a.parameters]
    exprs += list(a.initial.registers)
    for m in a.modes:
        exprs += [*m.flow, m.invariant, m.lyapunov]
    for tr in a.transitions:
        exprs += [tr.guard.function, tr.provided, *(e for _, e in tr.reset)]
    for _, d in (*a.scenario.state, *a.scenario.parameters):
        exprs += list(d.args)
    return {str(s) for e in exprs if isinstance(e, sympy.Basic) for s in e.free_symbols}


def _cli(kind: str, path: str, seed: int | None, horizon: float, sets: Mapping) -> str:
    text = f"verify {kind} {shlex.quote(path)}"
    if seed is not None:
        text += f" --seed {seed}"
    text += f" --horizon {horizon!r}"
    text += "".join(f" --set {shlex.quote(f'{k}={v!r}')}" for k, v in sets.items())
    return text


def replay_commands(run, automaton=None) -> list[str]:
    """Commands that replay a run: ``verify simulate``/``verify plot`` with
    ``--seed`` and/or ``--set`` when they reproduce it exactly (checked), else the
    Python call of :func:`hybrid.simulate`."""
    trace, ctx, horizon = _run_parts(run, automaton)
    a = ctx.automaton
    names = trace.parameter_names or a.parameter_names
    params = dict(zip(names, map(float, trace.parameters)))
    seg0 = trace.segments[0] if trace.segments else None
    x0 = seg0.x[0] if seg0 is not None else trace.x_final
    r0 = seg0.registers if seg0 is not None else trace.registers_final
    mode0 = seg0.mode if seg0 is not None else trace.mode_final
    path = ctx.path
    if path is not None:
        try:
            nominal = _context(path).automaton
            same = (nominal.state == a.state and nominal.registers == a.registers
                    and nominal.parameter_names == a.parameter_names)
        except ModelError:
            same = False
        if same and mode0 == nominal.initial.mode:
            sets = _cli_sets(nominal, trace, params, x0, r0)
            if sets is not None:
                return [_cli("simulate", path, trace.seed, horizon, sets),
                        _cli("plot", path, trace.seed, horizon, sets)]
    where = f"hybrid.load({path!r})" if path else "<the automaton>"
    differing = {k: v for k, v in params.items()
                 if not _close(v, a.parameter_dict.get(k, math.nan))}
    args = [f"initial_state=[{[float(v) for v in x0]!r}]"]
    if differing:
        args.append(f"parameters={differing!r}")
    if a.registers:
        args.append(f"initial_registers=[{[float(v) for v in r0]!r}]")
    if mode0 != a.initial.mode:
        args.append(f"initial_mode={mode0!r}")
    args.append(f"horizon={horizon!r}")
    return [f"hybrid.simulate({where}, {', '.join(args)}).trace(0)"]


def _cli_sets(nominal, trace, params, x0, r0) -> dict | None:
    """--set values for a command-line replay of ``trace``, or None if none exists."""
    seed = trace.seed
    exprs = dict(nominal.parameters)
    try:
        if seed is not None:
            drawn = {n for n, _ in nominal.scenario.parameters}
            fixed = {n: params[n] for n in drawn if n in params}
            sets = _parameter_sets(
                lambda s: nominal.with_parameters({**s, **fixed}).parameter_dict,
                params, exprs, exclude=drawn)
            cb = compile_cached(nominal.with_parameters(sets) if sets else nominal)
            draw = sample_scenario(cb, [seed])
            P = cb.parameter_matrix(1, draw.parameters or None)
            R = cb.initial_registers(draw.state.T.copy(), P)
            ok = (all(_close(float(u), float(v)) for u, v in zip(draw.state[0], x0))
                  and all(_close(float(u), params[n])
                          for n, u in zip(cb.automaton.parameter_names, P[:, 0]))
                  and all(_close(float(u), float(v)) for u, v in zip(R[:, 0], r0)))
            return sets if ok else None
        sets = _parameter_sets(
            lambda s: (nominal.with_parameters(s) if s else nominal).parameter_dict,
            params, exprs)
        base = nominal.with_parameters(sets) if sets else nominal
        x_file, _ = _initial_of(base)
        used = _used_outside_initial_state(nominal)
        free = set()          # parameters that only set the initial state
        for i, name in enumerate(nominal.state):
            if _close(x_file[i], float(x0[i])):
                continue
            e = nominal.initial.state[i]
            pname = str(e) if isinstance(e, sympy.Symbol) else None
            if pname not in nominal.parameter_names or pname in used:
                return None
            sets[pname] = float(x0[i])
            free.add(pname)
        base = nominal.with_parameters(sets) if sets else nominal
        x_file, r_file = _initial_of(base)
        ok = (all(_close(u, float(v)) for u, v in zip(x_file, x0))
              and all(_close(u, float(v)) for u, v in zip(r_file, r0))
              and all(_close(base.parameter_dict[n], v) for n, v in params.items()
                      if n not in free))
        return sets if ok else None
    except (ModelError, ValueError, TypeError, ZeroDivisionError):
        return None


def _replay_text(run, automaton, check: str) -> str:
    trace, ctx, _ = _run_parts(run, automaton)
    lines = replay_commands(run, automaton)
    label = "replay:" if lines[0].startswith("verify") else "replay in Python:"
    out = [f"  {label} {lines[0]}"] + [f"  {' ' * len(label)} {x}" for x in lines[1:]]
    if ctx.path:
        out.append(f"  check:  verify check {shlex.quote(ctx.path)} --only {check}")
    return "\n".join(out)
