"""Chatter: bursts of alternating jumps between two modes on one switching surface
that slide (Filippov) or whose dwell times shrink."""
from __future__ import annotations

import numpy as np

from hybrid import CompiledAutomaton, Trace

from .findings import Chatter
from .guards import guard_at, rate_along, rows
from .tuning import CHATTER_JUMPS, RATIO_BAND, SHRINK_DECADES, SURFACE_TOL


def find_chatter(compiled: CompiledAutomaton, trace: Trace, *,
                 window: float | None = None, min_jumps: int = CHATTER_JUMPS
                 ) -> Chatter | None:
    """The largest burst of alternating jumps between two modes that is chatter.

    A burst of at least ``min_jumps`` jumps A -> B -> A -> ... is chatter when both
    directions switch on one surface (no hysteresis) and either the switching is
    *sliding* -- at most of its switching points the flows on both sides push toward
    the surface (Filippov: grad g . f_A < 0 < grad g . f_B for the guard g of the
    transition just taken) -- or the dwell times in one of the modes *shrink* (by
    :data:`SHRINK_DECADES` decades over the burst, nearly monotonically).
    Transversal crossings with a steady dwell (an oscillator crossing a surface twice
    per period) are not chatter, however short the dwell.

    Parameters
    ----------
    compiled : CompiledAutomaton
    trace : Trace
    window : float or None
        Optional largest mean dwell time [s] of a chatter burst (None: no bound).
    min_jumps : int
        Least number of jumps of a burst.
    """
    jumps = trace.jumps
    if len(jumps) < min_jumps:
        return None
    a = compiled.automaton
    names = [tr.name for tr in a.transitions]
    bursts = []
    start = 0
    for i in range(1, len(jumps) + 1):
        ok = (i < len(jumps) and jumps[i].source == jumps[i - 1].target
              and jumps[i].target == jumps[i - 1].source
              and jumps[i].source != jumps[i].target
              and (i - start < 2 or jumps[i].transition == jumps[i - 2].transition))
        if not ok:
            if i - start >= min_jumps:
                bursts.append((start, i))
            start = i
    best = None
    for s, e in bursts:
        group = jumps[s:e]
        t = np.array([jp.t for jp in group])
        dwell = np.diff(t)
        mean_dwell = float(np.mean(dwell)) if len(dwell) else 0.0
        if window is not None and mean_dwell > window:
            continue
        ab, ba = group[0], group[1]
        k_ab, k_ba = names.index(ab.transition), names.index(ba.transition)
        common = _common_surface(compiled, trace, group, k_ab, k_ba)
        if not common:
            continue
        sliding = _sliding_fraction(compiled, trace, group, names)
        shrinking = _shrinking(dwell)
        if sliding < 0.5 and not shrinking:
            continue
        c = Chatter(modes=(ab.source, ab.target), transitions=(ab.transition,
                                                               ba.transition),
                    jumps=len(group), t_start=float(t[0]), t_end=float(t[-1]),
                    mean_dwell=mean_dwell,
                    min_dwell=float(np.min(dwell)) if len(dwell) else 0.0,
                    common_surface=common, sliding_fraction=sliding,
                    shrinking=shrinking)
        if best is None or c.jumps > best.jumps:
            best = c
    return best


def _common_surface(compiled, trace, group, k_ab, k_ba) -> bool:
    """Whether A->B's guard is ~0 where B->A fired, and vice versa (no hysteresis)."""
    ok = []
    for k_other, name in ((k_ab, group[1].transition), (k_ba, group[0].transition)):
        sel = [jp for jp in group if jp.transition == name]
        if not sel:
            continue
        t = np.array([jp.t for jp in sel])
        X = rows([jp.after for jp in sel])
        R = rows([jp.registers_after for jp in sel])
        P = np.repeat(trace.parameters.reshape(-1, 1), len(sel), axis=1)
        g = guard_at(compiled, k_other, t, X, R, P)
        ok.append(float(np.median(np.abs(g))) <= SURFACE_TOL)
    return bool(ok) and all(ok)


def _sliding_fraction(compiled, trace, group, names) -> float:
    """Share of the burst's switching points where both flows push toward the
    surface (Filippov's sliding condition).

    At a jump of transition k: A -> B with guard g_k (A -> B when g_k <= 0), the
    state before the jump lies on the surface g_k = 0 where A's flow crosses it
    (grad g_k . f_A < 0); it slides when B's flow, at the state after the jump (on the
    same surface when the reset leaves it there), pushes back (grad g_k . f_B > 0).
    """
    if not group:
        return 0.0
    by_k: dict[int, list] = {}
    for jp in group:
        by_k.setdefault(names.index(jp.transition), []).append(jp)
    hits = 0
    P0 = trace.parameters.reshape(-1, 1)
    for k in sorted(by_k):
        sel = by_k[k]
        t = np.array([jp.t for jp in sel])
        P = np.repeat(P0, len(sel), axis=1)
        Xb = rows([jp.before for jp in sel])
        Rb = rows([jp.registers_before for jp in sel])
        Xa = rows([jp.after for jp in sel])
        Ra = rows([jp.registers_after for jp in sel])
        dst = compiled.targets[k]
        with np.errstate(all="ignore"):
            s_a = np.asarray(compiled.guard_rates[k](t, Xb, Rb, P), float).reshape(-1)
            s_b = rate_along(compiled, k, dst, t, Xa, Ra, P)
            g_a = guard_at(compiled, k, t, Xa, Ra, P)
        on = np.abs(g_a) <= SURFACE_TOL * (1 + np.max(np.abs(Xa), axis=0))
        # A surface crossed either way slides where the two flows push toward it
        # from opposite sides, whichever side A came from.
        pushes = s_a * s_b < 0 if compiled.automaton.transitions[k].guard.either \
            else (s_a < 0) & (s_b > 0)
        hits += int(np.sum(on & pushes))
    return hits / len(group)


def _shrinking(dwell: np.ndarray) -> bool:
    """Whether the dwell times in one of the two modes shrink: by at least
    :data:`SHRINK_DECADES` decades from the first dwell to the smallest, at least four
    dwells later, nearly monotonically (>= 80 % of the steps do not grow)."""
    for d in (dwell[0::2], dwell[1::2]):
        if len(d) < 5 or not d[0] > 0:
            continue
        k = int(np.argmin(d))
        if k < 4 or not d[k] <= d[0] * 10 ** -SHRINK_DECADES:
            continue
        steps = d[1:k + 1] <= d[:k] * (1 + RATIO_BAND)
        if float(np.mean(steps)) >= 0.8:
            return True
    return False
