"""Zeno behaviour, chatter and instant loops, from traces and from the model.

From each run's jump times and jump states:

* **Zeno accumulation** -- successive inter-jump intervals Delta_k shrink
  geometrically.  For every pattern period p from 1 to :data:`MAX_PERIOD` (1 for a
  bouncing ball, 2 for the two-tank system, 5 for a ball cycling through five
  restitutions; at most a third of the intervals) the ratios
  R_k = Delta_{k+p} / Delta_k are scanned for *every* stretch of at least
  :data:`MIN_WINDOW` (and 2p) that agree (within :data:`RATIO_BAND` plus the
  event-location noise).  Each stretch with a per-jump ratio below
  :data:`ZENO_RATIO_MAX` and :data:`MIN_DECADES` decades of contraction is a burst; its
  accumulation time is extrapolated as t_Z = t_last + S_last R / (1 - R) (S_last the
  last p intervals), with an error bar that adds the spread of estimates from earlier
  tails, the standard error and drift of the fitted ratio, the spread over the
  periods that fit the same burst, and the event-location tolerance accumulated over
  the jumps (plus the integrator's rtol times t_Z).  A burst is

  - *reached* when its jumps went on (fitted or below the time resolution) until the
    remaining time to t_Z is below :data:`REACH_NOISE` times the time resolution, or
    the simulator stopped at t_Z (max_jumps, an instant loop, an error);
  - *stopped* when the run flowed on past the next due jump of the pattern with no
    such jump (the jumps stop: a ball that comes to rest is not Zeno);
  - *cut* when the run ended before either could be seen (undecided); a shorter
    (below MIN_DECADES) but steady contraction still going on at the end of the run
    is cut too.

  Every burst of a run counts: a simulator that leaks through the accumulation point
  and starts a second burst still shows the first one.
* **chatter** -- a burst of at least ``min_jumps`` jumps alternating between the same
  two modes, both directions on one surface (the guard of A->B is within
  :data:`SURFACE_TOL` of zero at the states where B->A fired: no hysteresis), that is
  *sliding* (at most switching points both flows push toward the surface:
  grad g . f_A < 0 < grad g . f_B, Filippov) or whose dwell times *shrink*.  A steady
  transversal crossing (an oscillator crossing a surface twice per period) is not
  chatter, whatever its dwell time.
* **instant loops** -- runs that stopped with status ``zeno_instant`` (the simulator's
  message names the cycle of transitions fired at one instant).

A run that ended before its horizon (max_jumps, non_finite, step_underflow,
invariant_violated, ...) without one of these findings is *undecided*: nothing is
claimed about the part of the horizon that was not simulated.

Structurally, for every transition k: A -> B and every transition m leaving B, is m's
condition already true right after k's reset?  Symbolically when k's guard can be
solved for a state variable and m's guard after the reset becomes a number;
otherwise on points of k's guard surface (states visited in A, projected onto the
surface by Newton steps).  Cycles of such transitions are possible instant loops.
"""
from __future__ import annotations

__all__ = ["ZenoOptions", "Accumulation", "Chatter", "InstantLoop", "ZenoRun",
           "InstantEdge", "ZenoResult", "ZenoConsumer", "fit_accumulation",
           "find_accumulations", "find_chatter", "instant_loop", "analyze_run",
           "structural_check", "campaign_evidence", "summarize", "REGULARISATIONS",
           "SCENARIO_SAMPLES", "ZENO_LIKE_STATUSES"]

import math
import re
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import sympy

from hybrid import CompiledAutomaton, Status, Trace
from hybrid.model import TIME, symbol
from hybrid.trace import repeating_cycle

#: Agreeing ratios needed to call a contraction geometric.
MIN_WINDOW = 8
#: Longest period of the interval pattern tried (jumps per cycle of modes).
MAX_PERIOD = 64
#: Largest per-jump contraction ratio counted as Zeno (closer to 1: undecided).
ZENO_RATIO_MAX = 0.99
#: Decades of contraction of the intervals needed over the fitted stretch.
MIN_DECADES = 2.0
#: Relative agreement band of log ratios (plus the event-location noise).
RATIO_BAND = 0.01
#: Time resolution assumed for jump times [s] (a few simulator event tolerances).
TIME_NOISE = 1e-9
#: The simulator's default event-location tolerance [s].
EVENT_TOL = 1e-10
#: Ratios whose relative noise exceeds this are not used (intervals near resolution).
RESOLVED_NOISE = 0.05
#: A burst is reached when the time left to t_Z is below this many time resolutions.
REACH_NOISE = 100.0
#: A burst stopped when the run flowed on this many next-cycle lengths with no jump.
STOP_FACTOR = 2.0
#: Default least number of alternating jumps of a chatter burst.
CHATTER_JUMPS = 10
#: Decades a mode's dwell time must shrink over a burst for chatter without sliding.
SHRINK_DECADES = 1.0
#: |guard| below this at the other direction's jump states: one switching surface.
SURFACE_TOL = 1e-6
#: Default runs of the zeno check when the file has a scenario.
SCENARIO_SAMPLES = 20
#: Statuses of the simulator that hint at Zeno behaviour (a run of another campaign
#: that ended so is re-simulated and analysed by the zeno check).
ZENO_LIKE_STATUSES = ("zeno_instant", "max_jumps", "step_underflow")
#: Most runs of other campaigns re-analysed by the zeno check.
EVIDENCE_RUNS = 10
#: Points per mode and run kept for the structural check.
POINTS_PER_RUN = 16
#: Surface points tried per transition pair in the structural check.
SURFACE_SAMPLES = 200
#: Newton iterations projecting points onto a guard surface.
NEWTON_STEPS = 8
#: Tolerance of "a guard holds" in the symbolic structural check.
HOLD_TOL = 1e-9
#: |guard| below this after a reset: on the surface just crossed (structural check).
BOUNDARY_TOL = 1e-6

REGULARISATIONS = (
    "hysteresis: switch A->B at g <= 0 but back B->A only at g >= h > 0 (two "
    "surfaces), e.g. leave obstacle avoidance at D > R_i + h",
    "dwell time: a register t_in set by the reset (t_in: t) and `provided: t - t_in "
    ">= tau` on the way back, so no mode is left sooner than tau seconds",
    "a third mode, as in the paper: a go-to-goal mode between obstacle avoidance and "
    "trajectory tracking that is left only when the MLF condition holds",
    "temporal regularisation (Johansson et al., ref. [7]): a short intermediate mode "
    "of fixed duration epsilon at each switch",
    "for a sliding surface: a mode with the sliding (Filippov) dynamics on the "
    "surface (Egerstedt et al., ref. [6]) -- the paper avoids it as it mixes two "
    "controllers in one mode",
)


# ------------------------------------------------------------------ options
@dataclass(frozen=True)
class ZenoOptions:
    """Options of the Zeno check (``checks.zeno``; see docs/checks.md).

    samples : runs (scenario draws; the nominal run when the file has no scenario);
    horizon : s; seed : first run seed; window : optional largest mean dwell [s] of a
    chatter burst (None: no bound -- chatter is decided by the flows at the surface,
    not by a dwell scale); min_jumps : jumps of a chatter burst; structural : run the
    structural check.
    """

    samples: int = 1
    horizon: float = 10.0
    seed: int | None = 0
    window: float | None = None
    min_jumps: int = CHATTER_JUMPS
    structural: bool = True

    @property
    def dwell_window(self) -> float | None:
        return self.window


# ------------------------------------------------------------------ findings
@dataclass(frozen=True)
class Accumulation:
    """A geometric accumulation of jump times (a burst).

    ratio : contraction R^(1/period) per jump; period_ratio : R per period;
    ratio_error : its uncertainty; period : jumps per repeating pattern; jumps : jumps
    of the fitted stretch; t_first, t_last : its first and last jump [s];
    zeno_time, zeno_time_error : extrapolated accumulation time and its error bar [s];
    decades : log10 of the contraction over the stretch; outcome : "reached" (the
    jumps went on to t_Z, or the simulator stopped there), "stopped" (the run flowed
    on past the next due jump: the jumps stop, not Zeno) or "cut" (the run ended
    before t_Z could be seen); t_burst_end : last jump of the burst (fitted or not)
    [s]; remaining : estimated time from it to t_Z [s]; first_interval,
    last_interval : interval indices of the burst; error_parts : the error bar's
    terms (name, seconds).
    """

    ratio: float
    period_ratio: float
    ratio_error: float
    period: int
    jumps: int
    t_first: float
    t_last: float
    zeno_time: float
    zeno_time_error: float
    decades: float
    outcome: str = "reached"
    t_burst_end: float = math.nan
    remaining: float = 0.0
    first_interval: int = 0
    last_interval: int = 0
    error_parts: tuple = ()

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"

    def to_dict(self) -> dict:
        return {"ratio": self.ratio, "period_ratio": self.period_ratio,
                "ratio_error": self.ratio_error, "period": self.period,
                "jumps": self.jumps, "t_first": self.t_first, "t_last": self.t_last,
                "zeno_time": self.zeno_time, "zeno_time_error": self.zeno_time_error,
                "decades": self.decades, "outcome": self.outcome,
                "t_burst_end": self.t_burst_end, "remaining": self.remaining,
                "error_parts": dict(self.error_parts)}


@dataclass(frozen=True)
class Chatter:
    """A burst of alternating jumps between two modes that chatters.

    modes : the pair; transitions : the two transition names; jumps : in the burst;
    t_start, t_end : [s]; mean_dwell, min_dwell : [s]; common_surface : both
    directions on one surface (no hysteresis); sliding_fraction : share of switching
    points where both flows push toward the surface (Filippov); shrinking : the dwell
    times shrink over the burst.
    """

    modes: tuple[str, str]
    transitions: tuple[str, str]
    jumps: int
    t_start: float
    t_end: float
    mean_dwell: float
    min_dwell: float
    common_surface: bool
    sliding_fraction: float
    shrinking: bool = False

    @property
    def sliding(self) -> bool:
        return self.sliding_fraction >= 0.5

    def to_dict(self) -> dict:
        return {"modes": list(self.modes), "transitions": list(self.transitions),
                "jumps": self.jumps, "t_start": self.t_start, "t_end": self.t_end,
                "mean_dwell": self.mean_dwell, "min_dwell": self.min_dwell,
                "common_surface": self.common_surface,
                "sliding_fraction": self.sliding_fraction, "sliding": self.sliding,
                "shrinking": self.shrinking}


@dataclass(frozen=True)
class InstantLoop:
    """Jumps that kept firing at one instant (status ``zeno_instant``)."""

    t: float
    cycle: tuple[str, ...]
    jumps: int
    message: str

    def to_dict(self) -> dict:
        return {"t": self.t, "cycle": list(self.cycle), "jumps": self.jumps,
                "message": self.message}


@dataclass(frozen=True)
class ZenoRun:
    """Per-run record: what the run shows, and a few visited points per mode.

    kind : "zeno_instant", "zeno", "chatter", "undecided" (stopped before the horizon
    -- max_jumps, an error -- with no pattern recognised, or contracting toward a t_Z
    the run did not reach) or "none"; reason : why undecided; accumulations : every
    burst found; horizon : the horizon simulated [s]; source : "zeno" (the check's own
    runs) or the campaign a re-analysed run came from.
    """

    seed: int | None
    run: int
    status: str
    message: str
    jumps: int
    t_final: float
    kind: str
    accumulation: Accumulation | None
    chatter: Chatter | None
    instant: InstantLoop | None
    points: tuple = ()
    reason: str = ""
    accumulations: tuple = ()
    horizon: float | None = None
    source: str = "zeno"

    def to_dict(self) -> dict:
        return {"seed": self.seed, "status": self.status, "jumps": self.jumps,
                "t_final": self.t_final, "horizon": self.horizon, "kind": self.kind,
                "reason": self.reason, "source": self.source,
                "accumulation": self.accumulation and self.accumulation.to_dict(),
                "accumulations": [a.to_dict() for a in self.accumulations[:10]],
                "chatter": self.chatter and self.chatter.to_dict(),
                "instant": self.instant and self.instant.to_dict()}


@dataclass(frozen=True)
class InstantEdge:
    """After transition ``after``'s reset, transition ``fires`` may hold at once.

    how : "always" (proven symbolically), "boundary" (its guard is exactly at zero
    after the reset: it fires as soon as the flow crosses, chatter or sliding),
    "sometimes" (on sampled surface points); fraction : share of sampled surface
    points where it holds; example : one such point (state and registers before the
    jump); method : "symbolic" or "sampled"; note : the simulator's rule when relevant.
    """

    after: str
    fires: str
    how: str
    fraction: float
    method: str
    example: dict | None = None
    note: str = ""

    def to_dict(self) -> dict:
        return {"after": self.after, "fires": self.fires, "how": self.how,
                "fraction": self.fraction, "method": self.method,
                "example": self.example, "note": self.note}


# ------------------------------------------------------------------ accumulation
def _stretches(logr: np.ndarray, noise: np.ndarray, valid: np.ndarray, window: int
               ) -> list[tuple[int, int]]:
    """Every maximal [start, end) of >= ``window`` ratios agreeing with the median of
    their first ``window`` (left to right, not overlapping)."""
    n = len(logr)
    if n < window or int(np.count_nonzero(valid)) < window:
        return []
    # Windows of only valid ratios (run lengths of the valid mask).
    csum = np.concatenate([[0], np.cumsum(valid)])
    full = np.flatnonzero(csum[window:] - csum[:-window] == window)
    if not full.size:
        return []
    idx = full[:, None] + np.arange(window)[None, :]
    win, nwin = logr[idx], noise[idx]
    med_full = np.median(win, axis=1)
    band_full = RATIO_BAND * np.maximum(1.0, np.abs(med_full))
    ok_full = np.all(np.abs(win - med_full[:, None]) <= band_full[:, None] + nwin, axis=1)
    ok = np.zeros(n - window + 1, bool)
    med = np.zeros(n - window + 1)
    band = np.zeros(n - window + 1)
    ok[full], med[full], band[full] = ok_full, med_full, band_full
    out = []
    i = 0
    while True:
        starts = np.flatnonzero(ok[i:])
        if not starts.size:
            break
        s = i + int(starts[0])
        m, b = med[s], band[s]
        bad = np.flatnonzero(~valid[s:] | (np.abs(logr[s:] - m) > b + noise[s:]))
        e = s + int(bad[0]) if bad.size else n
        e = max(e, s + window)
        out.append((s, e))
        i = e
        if i > n - window:
            break
    return out


def _extrapolate(delta, t, last, p, period_ratio):
    """t_Z from the end of interval ``last``: t + S R / (1 - R), S the last p intervals."""
    s_last = float(np.sum(delta[last - p + 1:last + 1]))
    return float(t[last + 1] + s_last * period_ratio / (1 - period_ratio)), s_last


def _candidate(t, delta, p, s, e, logr, time_noise, time_rtol, event_tol, t_end, ended,
               labels=None) -> Accumulation | None:
    """The accumulation of the agreeing ratios [s, e) of period ``p``, or None."""
    w = logr[s:e]
    med = float(np.median(w))
    period_ratio = math.exp(med)
    per_jump = period_ratio ** (1.0 / p)
    if not per_jump <= ZENO_RATIO_MAX:
        return None
    # Ratio k relates delta[k] and delta[k+p]; the stretch covers intervals s..e+p-1.
    last = e + p - 1
    decades = float(np.log10(delta[s] / delta[last]))
    tz, s_last = _extrapolate(delta, t, last, p, period_ratio)
    # --- error bar (a sum of bounds, each of which may dominate):
    # the model: extrapolations from earlier tails (one to three periods back),
    tails = [_extrapolate(delta, t, last - k * p, p, period_ratio)[0]
             for k in range(1, 4) if last - k * p - p + 1 >= s]
    err_tail = max((abs(x - tz) for x in tails), default=abs(tz - t[last + 1]))
    # the fitted ratio: its standard error and its drift between the whole stretch
    # and its last ratios (a ratio that still changes is not yet its limit),
    tail = w[-min(len(w), max(MIN_WINDOW, 2 * p)):]
    if not math.exp(float(np.median(tail)) / p) <= ZENO_RATIO_MAX:
        return None     # the contraction fades out at the end of the stretch
    dlog = max(float(np.std(w)) / math.sqrt(len(w)) if len(w) > 1 else 0.0,
               abs(float(np.median(tail)) - med))
    err_ratio = s_last * period_ratio * dlog / (1 - period_ratio) ** 2
    # the simulated jump times: event location at every jump so far (it shifts all
    # later jumps), the last cycle's endpoints, and the integrator's relative error.
    err_event = (event_tol * (last + 2) + time_noise * (1 + 2 * period_ratio
                                                        / (1 - period_ratio))
                 + time_rtol * abs(tz))
    err = err_tail + err_ratio + err_event
    # Where the burst ends: later jumps that keep to the contraction (possibly below
    # the time resolution, not fitted), up to t_Z.
    cycle_max = float(np.max(delta[last - p + 1:last + 1]))
    slack = max(REACH_NOISE * time_noise, 3 * err)
    j = last
    while (j + 1 < len(delta) and delta[j + 1] <= 2 * cycle_max + time_noise
           and t[j + 2] <= tz + slack):
        j += 1
    t_burst = float(t[j + 1])
    cycle = float(np.sum(delta[max(0, j - p + 1):j + 1]))
    remaining = cycle * period_ratio / (1 - period_ratio)
    end = float(t[-1]) if t_end is None else float(t_end)
    flowed_on = end - t_burst > STOP_FACTOR * cycle * period_ratio + slack
    # The burst ends with a transition taken nowhere else in it (a ball that comes to
    # rest through a `stop` transition) and the run flows on: the jumps stop.
    ends_apart = (labels is not None and not ended and flowed_on
                  and bool(labels[j + 1] - set().union(*labels[s:j + 1])))
    if ends_apart:
        outcome = "stopped"
    elif remaining <= REACH_NOISE * time_noise:
        outcome = "reached"           # jumps went on down to the time resolution
    elif ended and end <= t_burst + max(2 * cycle, slack) and abs(end - tz) <= slack:
        outcome = "reached"           # the simulator stopped at t_Z
    elif flowed_on:
        outcome = "stopped"           # flowed on, no jump where the next was due
    else:
        outcome = "cut"               # the run ended before t_Z could be reached
    if decades < MIN_DECADES and (outcome != "cut" or abs(
            float(np.median(tail)) - float(np.median(w[:len(tail)]))) > 0.2 * abs(med)):
        return None     # too little (or not geometric) contraction to claim anything
    return Accumulation(ratio=per_jump, period_ratio=period_ratio,
                        ratio_error=float(period_ratio * dlog), period=p,
                        jumps=int(last - s + 2), t_first=float(t[s]),
                        t_last=float(t[last + 1]), zeno_time=float(tz),
                        zeno_time_error=float(err), decades=decades, outcome=outcome,
                        t_burst_end=t_burst, remaining=float(remaining),
                        first_interval=int(s), last_interval=int(j),
                        error_parts=(("tails", float(err_tail)),
                                     ("ratio", float(err_ratio)),
                                     ("events", float(err_event))))


def find_accumulations(times: Sequence[float], *, min_window: int = MIN_WINDOW,
                       max_period: int = MAX_PERIOD, time_noise: float = TIME_NOISE,
                       time_rtol: float = 1e-8, event_tol: float = EVENT_TOL,
                       t_end: float | None = None, ended: bool = False,
                       labels: Sequence[str] | None = None) -> list[Accumulation]:
    """Every geometric accumulation of jump times, in time order.

    Parameters
    ----------
    times : (n,) jump times [s], non-decreasing (jumps at one instant are merged).
    min_window : agreeing ratios needed.
    max_period : longest pattern period tried (jumps per cycle; every period from 1 up
        to this, and up to a third of the intervals, is tried).
    time_noise : resolution of the jump times [s].
    time_rtol : relative accuracy of the simulated jump times (the simulator's rtol).
    event_tol : the simulator's event-location tolerance [s] (accumulates over jumps).
    t_end : when the run ended [s] (None: at the last jump); ended : whether it stopped
        before its horizon (max_jumps, an instant loop, an error).
    labels : (n,) transition names of the jumps, or None; a burst whose last jump is a
        transition taken nowhere else in it, after which the run flows on, stopped.

    Returns
    -------
    list of Accumulation
        One per burst of contracting jumps (``outcome`` "reached", "cut" or
        "stopped", see :class:`Accumulation`), in order of ``zeno_time``.
    """
    raw = np.asarray(times, float)
    t, inverse = np.unique(raw, return_inverse=True)
    sets = None
    if labels is not None and len(labels) == len(raw):
        sets = [set() for _ in range(len(t))]
        for i, name in zip(np.asarray(inverse).reshape(-1), labels):
            sets[int(i)].add(str(name))
    keep = np.isfinite(t)
    if not keep.all():
        t = t[keep]
        sets = None if sets is None else [x for x, k in zip(sets, keep) if k]
    if len(t) < min_window + 3:
        return []
    delta = np.diff(t)
    cands: list[Accumulation] = []
    top = min(max_period, len(delta) // 3)
    for p in range(1, top + 1):
        need = max(min_window, 2 * p)
        if len(delta) < p + need:
            break
        with np.errstate(all="ignore"):
            r = delta[p:] / delta[:-p]
            logr = np.log(r)
            noise = 2 * time_noise * (1 / delta[p:] + 1 / delta[:-p])
        valid = np.isfinite(logr) & (noise <= RESOLVED_NOISE)
        for s, e in _stretches(np.where(valid, logr, 0.0), np.where(valid, noise, 0.0),
                               valid, need):
            c = _candidate(t, delta, p, s, e, logr, time_noise, time_rtol, event_tol,
                           t_end, ended, sets)
            if c is not None:
                cands.append(c)
    # Group the candidates of different periods that describe one burst (overlapping
    # intervals); keep the shortest period that explains nearly all the contraction.
    cands.sort(key=lambda c: (c.first_interval, c.period))
    groups: list[list[Accumulation]] = []
    for c in cands:
        for g in groups:
            if any(c.first_interval <= o.last_interval and o.first_interval
                   <= c.last_interval for o in g):
                g.append(c)
                break
        else:
            groups.append([c])
    out = []
    for g in groups:
        top_dec = max(c.decades for c in g)
        good = [c for c in g if c.decades >= 0.8 * top_dec]
        best = min(good, key=lambda c: (c.period, c.first_interval))
        fair = [c for c in g if c.decades >= 0.5 * top_dec]
        spread = max(abs(c.zeno_time - best.zeno_time) for c in fair)
        if spread > 0:
            best = replace(best, zeno_time_error=best.zeno_time_error + float(spread),
                           error_parts=best.error_parts + (("periods", float(spread)),))
        out.append(best)
    out.sort(key=lambda c: c.zeno_time)
    return out


def fit_accumulation(times: Sequence[float], *, min_window: int = MIN_WINDOW,
                     max_period: int = MAX_PERIOD, time_noise: float = TIME_NOISE,
                     time_rtol: float = 1e-8, event_tol: float = EVENT_TOL,
                     t_end: float | None = None, ended: bool = False,
                     labels: Sequence[str] | None = None) -> Accumulation | None:
    """The first accumulation of jump times that the run reached (see
    :func:`find_accumulations`; ``outcome == "reached"``), else the first one the run
    ended before ("cut"), else None (refuted "stopped" bursts are never returned)."""
    accs = find_accumulations(times, min_window=min_window, max_period=max_period,
                              time_noise=time_noise, time_rtol=time_rtol,
                              event_tol=event_tol, t_end=t_end, ended=ended,
                              labels=labels)
    for want in ("reached", "cut"):
        for a in accs:
            if a.outcome == want:
                return a
    return None


# ------------------------------------------------------------------ chatter
def _rows(values: Sequence[np.ndarray]) -> np.ndarray:
    return np.stack([np.asarray(v, float) for v in values], axis=1)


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


def _guard_at(compiled, k, t, X, R, P) -> np.ndarray:
    return np.asarray(compiled.guards[k](t, X, R, P), float)


def _common_surface(compiled, trace, group, k_ab, k_ba) -> bool:
    """Whether A->B's guard is ~0 where B->A fired, and vice versa (no hysteresis)."""
    ok = []
    for k_other, name in ((k_ab, group[1].transition), (k_ba, group[0].transition)):
        sel = [jp for jp in group if jp.transition == name]
        if not sel:
            continue
        t = np.array([jp.t for jp in sel])
        X = _rows([jp.after for jp in sel])
        R = _rows([jp.registers_after for jp in sel])
        P = np.repeat(trace.parameters.reshape(-1, 1), len(sel), axis=1)
        g = _guard_at(compiled, k_other, t, X, R, P)
        ok.append(float(np.median(np.abs(g))) <= SURFACE_TOL)
    return bool(ok) and all(ok)


def _rate_along(compiled, k, mode, t, X, R, P) -> np.ndarray:
    """d/dt of transition k's guard along mode ``mode``'s flow at (t, X), (n,)
    (central differences along the flow, time included)."""
    with np.errstate(all="ignore"):
        F = np.asarray(compiled.flows[mode](t, X, R, P), float).reshape(X.shape)
        speed = np.max(np.abs(F), axis=0) if X.shape[0] else np.zeros(X.shape[1])
        size = 1 + (np.max(np.abs(X), axis=0) if X.shape[0] else 0) + np.abs(t)
        h = 1e-7 * size / np.maximum(1.0, speed)
        gp = _guard_at(compiled, k, t + h, X + h * F, R, P)
        gm = _guard_at(compiled, k, t - h, X - h * F, R, P)
        return (gp - gm) / (2 * h)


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
        Xb = _rows([jp.before for jp in sel])
        Rb = _rows([jp.registers_before for jp in sel])
        Xa = _rows([jp.after for jp in sel])
        Ra = _rows([jp.registers_after for jp in sel])
        dst = compiled.targets[k]
        with np.errstate(all="ignore"):
            s_a = np.asarray(compiled.guard_rates[k](t, Xb, Rb, P), float).reshape(-1)
            s_b = _rate_along(compiled, k, dst, t, Xa, Ra, P)
            g_a = _guard_at(compiled, k, t, Xa, Ra, P)
        on = np.abs(g_a) <= SURFACE_TOL * (1 + np.max(np.abs(Xa), axis=0))
        hits += int(np.sum(on & (s_a < 0) & (s_b > 0)))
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


# ------------------------------------------------------------------ instant loops
_CYCLE = re.compile(r"cycle:\s*(.*)$")


def instant_loop(trace: Trace) -> InstantLoop | None:
    """The cycle of a run that stopped with status ``zeno_instant``, named."""
    if trace.status != Status.ZENO_INSTANT:
        return None
    t = trace.t_final
    at = [jp.transition for jp in trace.jumps if jp.t == t]
    if at:
        # From the recorded jumps: transition names may themselves contain "->".
        cycle = repeating_cycle(at)
    else:
        m = _CYCLE.search(trace.message or "")
        cycle = [s.strip() for s in m.group(1).split("->")] if m else []
    return InstantLoop(t=float(t), cycle=tuple(cycle), jumps=len(at),
                       message=trace.message)


# ------------------------------------------------------------------ per run
def _visited_points(compiled: CompiledAutomaton, trace: Trace, per_run: int) -> tuple:
    """Up to ``per_run`` (state, registers) points per mode along the run."""
    out = []
    by_mode: dict[str, list] = {}
    for seg in trace.segments:
        by_mode.setdefault(seg.mode, []).append(seg)
    for mode, segs in by_mode.items():
        xs = np.concatenate([s.x for s in segs])
        rs = np.concatenate([np.repeat(s.registers.reshape(1, -1), len(s.x), axis=0)
                             for s in segs])
        pick = np.unique(np.linspace(0, len(xs) - 1, min(per_run, len(xs))).astype(int))
        out.append((mode, xs[pick].copy(), rs[pick].copy(),
                    np.asarray(trace.parameters, float).copy()))
    return tuple(out)


def analyze_run(compiled: CompiledAutomaton, trace: Trace, options: ZenoOptions, *,
                horizon: float | None = None, source: str = "zeno") -> ZenoRun:
    """Classify one run: instant loop, Zeno accumulation, chatter, undecided or none.

    ``horizon`` is the horizon the run was simulated over (default
    ``options.horizon``); ``source`` names the campaign it came from.
    """
    sim = compiled.automaton.simulation
    instant = instant_loop(trace)
    ended = trace.status != Status.HORIZON
    accs = (find_accumulations([jp.t for jp in trace.jumps], time_rtol=sim.rtol,
                               time_noise=max(TIME_NOISE, 10 * sim.event_tol),
                               event_tol=sim.event_tol, t_end=float(trace.t_final),
                               ended=ended,
                               labels=[jp.transition for jp in trace.jumps])
            if trace.n_jumps else [])
    reached = [a for a in accs if a.outcome == "reached"]
    cut = [a for a in accs if a.outcome == "cut"]
    acc = reached[0] if reached else (cut[0] if cut else None)
    chat = find_chatter(compiled, trace, window=options.window,
                        min_jumps=options.min_jumps)
    reason = ""
    if instant is not None and not any(_at_accumulation(instant, a) for a in reached):
        kind = "zeno_instant"
    elif reached:
        kind = "zeno"
    elif chat is not None:
        kind = "chatter"
    elif ended:
        kind = "undecided"
        reason = (f"the run stopped with status {trace.status.value} at "
                  f"t={float(trace.t_final):.6g} s, before the horizon, with no "
                  f"accumulation, chatter or instant loop recognised"
                  + (f" (its jumps were contracting toward t_Z = {cut[0].zeno_time:.6g}"
                     f" s)" if cut else ""))
    elif cut:
        kind = "undecided"
        reason = (f"jump times contract geometrically toward t_Z = "
                  f"{cut[0].zeno_time:.6g} s, which the run did not reach (it ended at "
                  f"t={float(trace.t_final):.6g} s)")
    else:
        kind = "none"
    points = _visited_points(compiled, trace, POINTS_PER_RUN) if options.structural else ()
    return ZenoRun(seed=trace.seed, run=trace.index, status=trace.status.value,
                   message=trace.message, jumps=trace.n_jumps,
                   t_final=float(trace.t_final), kind=kind, accumulation=acc,
                   chatter=chat, instant=instant, points=points, reason=reason,
                   accumulations=tuple(accs),
                   horizon=float(options.horizon if horizon is None else horizon),
                   source=source)


def _at_accumulation(instant: InstantLoop, acc: Accumulation) -> bool:
    """Whether an instant loop is the numerical end of an accumulation (at t_Z)."""
    slack = max(1e-6 * (1 + abs(acc.zeno_time)), 100 * acc.zeno_time_error)
    return abs(instant.t - acc.zeno_time) <= slack


@dataclass(frozen=True)
class ZenoConsumer:
    """The per-run Zeno analysis as a campaign consumer."""

    options: ZenoOptions
    name: str = "zeno"
    record: str = "steps"

    @property
    def samples(self) -> int:
        return self.options.samples

    def analyze(self, compiled: CompiledAutomaton, trace: Trace) -> ZenoRun:
        return analyze_run(compiled, trace, self.options)

    def keep(self, records) -> int | None:
        return None


def campaign_evidence(compiled: CompiledAutomaton, records: Sequence, runs:
                      Sequence[ZenoRun], options: ZenoOptions, *, horizon: float,
                      source: str, limit: int = EVIDENCE_RUNS) -> list[ZenoRun]:
    """Zeno records of another campaign's runs that ended with a Zeno-like status.

    ``records`` are that campaign's per-run records (anything with ``seed`` and
    ``status``, e.g. :class:`verify.mlf.MLFRun`), simulated over ``horizon``.  Runs
    with a status in :data:`ZENO_LIKE_STATUSES` that the zeno check did not analyse
    itself (same seed and horizon) are simulated again -- the same seed and horizon
    give the same run -- and analysed, at most ``limit`` of them, in seed order.  So
    the zeno verdict of a report never ignores an instant loop or a max_jumps stop
    seen by another check of the same report.
    """
    from .campaign import simulate_chunk     # noqa: PLC0415 - avoids an import cycle
    seen = {(r.seed, r.horizon) for r in runs}
    picks: list = []
    for rec in records:
        status = getattr(rec, "status", None)
        status = getattr(status, "value", status)
        seed = getattr(rec, "seed", None)
        if status not in ZENO_LIKE_STATUSES or (seed, float(horizon)) in seen \
                or seed in picks:
            continue
        picks.append(seed)
        if len(picks) >= limit:
            break
    if not picks:
        return []
    out = []
    if picks == [None]:
        traces = simulate_chunk(compiled, None, horizon, "steps").traces()
    else:
        seeds = tuple(s for s in picks if s is not None)
        traces = simulate_chunk(compiled, seeds, horizon, "steps").traces()
    for tr in traces:
        out.append(analyze_run(compiled, tr, options, horizon=horizon, source=source))
    return out


# ------------------------------------------------------------------ structural
def _on_surface(a, k: int, expr: sympy.Expr) -> sympy.Expr:
    """``expr`` after k's reset and on k's guard surface (solved for one state
    variable where k's guard is linear in it); unchanged where that is impossible."""
    tk = a.transitions[k]
    gk = sympy.expand(a.expand(tk.guard.function))
    reset = {symbol(n): a.expand(e) for n, e in tk.reset}
    G = sympy.expand(expr.xreplace(reset)) if reset else sympy.expand(expr)
    if G.is_number:
        return G
    for name in a.state:
        s = symbol(name)
        if not gk.has(s):
            continue
        slope = sympy.diff(gk, s)
        if slope.has(s) or slope == 0:
            continue
        # Valid when k's reset leaves s alone or is written in the pre-jump state.
        sol = sympy.expand(s - gk / slope)      # g_k = 0 <=> s = sol
        return sympy.expand(G.xreplace({s: sol}))
    return G


def _number(a, e: sympy.Expr) -> float | None:
    if not e.is_number:
        e = a.substitute_parameters(e)
        if not e.is_number:
            return None
    try:
        return float(e)
    except (TypeError, ValueError):
        return None


def _symbolic_edge(a, k: int, m: int) -> str | None:
    """"always", "never", "boundary" or None (undecided) for k's reset then m's guard.

    "boundary": m's guard is exactly zero after k's reset and the flow of k's target
    mode drives it to fire (its rate along that flow is negative): sliding, chatter
    or an instant loop.  On the boundary with a rate >= 0 the flow leaves: "never".
    """
    tm = a.transitions[m]
    if tm.provided is not None:
        return None
    try:
        gm = a.expand(tm.guard.function)
        value = _number(a, _on_surface(a, k, gm))
        if value is None:
            return None
        if abs(value) > HOLD_TOL:
            return "always" if value < 0 else "never"
        flow = a.mode(tm.source).flow
        rate = sympy.diff(gm, TIME) + sum(sympy.diff(gm, symbol(n)) * a.expand(f)
                                          for n, f in zip(a.state, flow))
        r = _number(a, _on_surface(a, k, rate))
    except (TypeError, ValueError, ZeroDivisionError, sympy.SympifyError):
        return None
    if r is None:
        return None
    return "boundary" if r < 0 else "never"


def _project(compiled, k, X, R, P) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps onto g_k = 0 along the state gradient; (X, converged)."""
    n = X.shape[1]
    t = np.zeros(n)
    X = X.copy()
    with np.errstate(all="ignore"):
        for _ in range(NEWTON_STEPS):
            g = _guard_at(compiled, k, t, X, R, P)
            grad = np.empty_like(X)
            for j in range(X.shape[0]):
                h = 1e-6 * (1 + np.abs(X[j]))
                Xp, Xm = X.copy(), X.copy()
                Xp[j] += h
                Xm[j] -= h
                grad[j] = (_guard_at(compiled, k, t, Xp, R, P)
                           - _guard_at(compiled, k, t, Xm, R, P)) / (2 * h)
            norm2 = np.sum(grad ** 2, axis=0)
            step = np.where(norm2 > 0, g / np.where(norm2 > 0, norm2, 1), 0.0)
            X = X - grad * step
        g = _guard_at(compiled, k, t, X, R, P)
    scale = 1 + np.max(np.abs(X), axis=0) if n else np.zeros(0)
    ok = np.isfinite(g) & (np.abs(g) <= 1e-9 * scale) & np.all(np.isfinite(X), axis=0)
    # The state just after the crossing lies on the holding side.
    return X, ok


def structural_check(compiled: CompiledAutomaton, runs: Sequence[ZenoRun], *,
                     samples: int = SURFACE_SAMPLES, seed: int = 0
                     ) -> tuple[tuple[InstantEdge, ...], tuple[tuple[str, ...], ...],
                                tuple[str, ...]]:
    """Which transitions may hold right after each reset, and the cycles they form.

    Parameters
    ----------
    compiled : CompiledAutomaton
    runs : per-run records carrying visited points per mode (``ZenoRun.points``).
    samples : surface points per transition.
    seed : seed of the choice of points.

    Returns
    -------
    edges : InstantEdge per (k, m) that may fire at once
    cycles : cycles of transition names among the edges (possible instant loops)
    notes : transitions not examined and why
    """
    a = compiled.automaton
    names = [tr.name for tr in a.transitions]
    pool: dict[str, list] = {}
    # In seed order whatever the order of ``runs`` (the choice of points is seeded).
    for run in sorted(runs, key=lambda r: (r.source, r.seed is None, r.seed or 0,
                                           r.run)):
        for mode, X, R, P in run.points:
            pool.setdefault(mode, []).append((X, R, P))
    rng = np.random.default_rng(seed)
    edges: list[InstantEdge] = []
    notes: list[str] = []
    for k, tk in enumerate(a.transitions):
        followers = compiled.transitions_from[compiled.targets[k]]
        if not followers:
            continue
        surface = None
        if tk.source in pool:
            X = np.concatenate([x for x, _, _ in pool[tk.source]]).T
            R = np.concatenate([r for _, r, _ in pool[tk.source]]).T
            P = np.concatenate([np.repeat(p.reshape(-1, 1), len(x), axis=1)
                                for x, _, p in pool[tk.source]], axis=1)
            if X.shape[1] > samples:
                pick = np.sort(rng.choice(X.shape[1], samples, replace=False))
                X, R, P = X[:, pick], R[:, pick], P[:, pick]
            Xs, ok = _project(compiled, k, X, R, P)
            if ok.any():
                # Only where the source mode's flow crosses into the guard.
                with np.errstate(all="ignore"):
                    rate = compiled.guard_rates[k](np.zeros(Xs.shape[1]), Xs, R, P)
                ok &= np.asarray(rate, float) <= 0
            if compiled.provided[k] is not None and ok.any():
                ok &= np.asarray(compiled.provided[k](np.zeros(Xs.shape[1]), Xs, R, P),
                                 bool)
            if ok.any():
                surface = (Xs[:, ok], R[:, ok], P[:, ok])
        for m in followers:
            how = _symbolic_edge(a, k, m)
            note = ""
            if m == k:
                note = ("the simulator does not re-fire the transition just taken while "
                        "its guard stays within the band of the surface it came through")
            if how == "never" or (how == "boundary" and m == k):
                continue
            if how in ("always", "boundary"):
                edges.append(InstantEdge(names[k], names[m], how, 1.0, "symbolic",
                                         None, note))
                continue
            if surface is None:
                notes.append(f"{names[k]} -> {names[m]}: not examined ({tk.source} "
                             f"was not visited or no point of the guard surface of "
                             f"{names[k]} was found)")
                continue
            Xs, Rs, Ps = surface
            n = Xs.shape[1]
            t = np.zeros(n)
            with np.errstate(all="ignore"):
                Z = compiled.resets[k](t, Xs, Rs, Ps)
                Xn, Rn = Z[:compiled.dim], Z[compiled.dim:]
                g = _guard_at(compiled, m, t, Xn, Rn, Ps)
                allowed = np.isfinite(g)
                if compiled.provided[m] is not None:
                    allowed &= np.asarray(compiled.provided[m](t, Xn, Rn, Ps), bool)
            # Clearly holding: fires at once.  Within BOUNDARY_TOL of zero: the next
            # guard's surface is the one just crossed (fires as soon as the flow
            # pushes back: chatter, sliding or an instant loop).
            # (The simulator does not re-fire the transition just taken on its own
            # surface, so for m == k only clear holds count.)
            with np.errstate(all="ignore"):
                rate_m = np.asarray(compiled.guard_rates[m](t, Xn, Rn, Ps), float)
            clear = allowed & (g < -BOUNDARY_TOL)
            boundary = allowed & (np.abs(g) <= BOUNDARY_TOL) & (m != k) & (rate_m < 0)
            if not (clear.any() or boundary.any()):
                continue
            pick = clear if clear.any() else boundary
            i = int(np.argmax(pick))
            example = {**{s: float(v) for s, v in zip(a.state, Xs[:, i])},
                       **{r: float(v) for r, v in zip(a.registers, Rs[:, i])}}
            how = "sometimes" if clear.any() else "boundary"
            frac = float(np.mean(pick))
            edges.append(InstantEdge(names[k], names[m], how, frac, "sampled", example,
                                     note))
    cycles = _cycles([(e.after, e.fires) for e in edges])
    return tuple(edges), tuple(cycles), tuple(notes)


def _cycles(pairs: list[tuple[str, str]]) -> list[tuple[str, ...]]:
    """Elementary cycles of the graph "after k, m fires" (each found once)."""
    succ: dict[str, list[str]] = {}
    for u, v in pairs:
        succ.setdefault(u, []).append(v)
    nodes = sorted(succ)
    found = []
    for start in nodes:
        stack = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for nxt in succ.get(node, ()):
                if nxt == start:
                    found.append(tuple(path + [start]))
                elif nxt not in path and nxt > start:
                    stack.append((nxt, path + [nxt]))
    return found


# ------------------------------------------------------------------ result
@dataclass(frozen=True)
class ZenoResult:
    """Outcome of the Zeno check."""

    verdict: str
    kind: str
    zeno_time: float | None
    zeno_time_error: float | None
    jumps: int
    samples: int
    horizon: float
    counts: dict
    worst: dict | None
    edges: tuple[InstantEdge, ...] = ()
    cycles: tuple[tuple[str, ...], ...] = ()
    notes: tuple[str, ...] = ()
    regularisations: tuple[str, ...] = ()
    method: str = ""
    explanation: str = ""
    seconds: float = 0.0
    check: str = "zeno"
    sampled: dict | None = None

    def to_dict(self) -> dict:
        return {"check": "zeno", "verdict": self.verdict, "kind": self.kind,
                "zeno_time": self.zeno_time, "zeno_time_error": self.zeno_time_error,
                "jumps": self.jumps, "samples": self.samples, "horizon": self.horizon,
                "sampled": self.sampled,
                "counts": dict(self.counts), "worst": self.worst,
                "instant_edges": [e.to_dict() for e in self.edges],
                "possible_instant_loops": [list(c) for c in self.cycles],
                "notes": list(self.notes),
                "regularisations": list(self.regularisations),
                "method": self.method, "explanation": self.explanation,
                "seconds": self.seconds}

    def summary(self) -> str:
        text = f"zeno: {self.verdict} -- {self.kind}"
        if self.zeno_time is not None:
            text += f" at t_Z = {self.zeno_time:.9g} +- {self.zeno_time_error:.2g} s"
        if self.worst and self.worst.get("chatter") and self.kind == "chatter":
            ch = self.worst["chatter"]
            text += (f" ({ch['jumps']} jumps {'<->'.join(ch['modes'])} in "
                     f"[{ch['t_start']:.4g}, {ch['t_end']:.4g}] s)")
        if self.worst and self.worst.get("instant") and self.kind == "zeno_instant":
            text += f" (cycle {' -> '.join(self.worst['instant']['cycle'])})"
        return text + (f"; {self.samples} run{'s' if self.samples != 1 else ''}, max "
                       f"{self.jumps} jumps")


_SEVERITY = {"zeno_instant": 4, "zeno": 3, "chatter": 2, "undecided": 1, "none": 0}


def _seed_text(seeds: Sequence[int | None]) -> str:
    """"the nominal run", "seed 3", "seeds 0-19", "seeds 0-4, 7, 9" (sorted)."""
    if not seeds:
        return "no run"
    if all(s is None for s in seeds):
        return "the nominal run"
    vals = sorted({int(s) for s in seeds if s is not None})
    parts, i = [], 0
    while i < len(vals):
        j = i
        while j + 1 < len(vals) and vals[j + 1] == vals[j] + 1:
            j += 1
        parts.append(str(vals[i]) if i == j else f"{vals[i]}-{vals[j]}")
        i = j + 1
    return ("seed " if len(vals) == 1 else "seeds ") + ", ".join(parts)


def _sampled(runs: Sequence[ZenoRun], options: ZenoOptions) -> tuple[dict, str]:
    """What was simulated, as a record and as a sentence."""
    raw: dict[tuple, list] = {}
    for r in runs:
        key = (r.source, r.horizon if r.horizon is not None else options.horizon)
        raw.setdefault(key, []).append(r.seed)
    # The check's own runs first, then by campaign name and horizon (not run order).
    groups = {k: raw[k] for k in sorted(raw, key=lambda k: (k[0] != "zeno", k[0], k[1]))}
    record = {"runs": len(runs),
              "groups": [{"source": src, "horizon": h, "runs": len(seeds),
                          "seeds": [s for s in sorted(seeds, key=lambda s: (s is None,
                                                                            s or 0))]}
                         for (src, h), seeds in groups.items()]}
    texts = []
    for (src, h), seeds in groups.items():
        n = len(seeds)
        what = (_seed_text(seeds) if all(s is None for s in seeds)
                else f"{n} scenario run{'s' if n != 1 else ''} ({_seed_text(seeds)})")
        extra = "" if src == "zeno" else (f", re-simulated from the {src} campaign where "
                                          f"they ended with a Zeno-like status")
        texts.append(f"{what} over {h:g} s{extra}")
    return record, "Sampled: " + "; ".join(texts) + "." if texts else "Sampled: no run."


def summarize(runs: Sequence[ZenoRun], options: ZenoOptions, *,
              structural: tuple | None = None, replay=None, seconds: float = 0.0
              ) -> ZenoResult:
    """Aggregate per-run findings (and the structural check) into the result."""
    runs = list(runs)
    counts = {k: 0 for k in _SEVERITY}
    for r in runs:
        counts[r.kind] += 1
    # Worst run: most severe finding, then the earliest t_Z / most jumps, then the
    # smallest seed (reproducible whatever the order of the records).
    def rank(r: ZenoRun):
        tz = r.accumulation.zeno_time if (r.kind == "zeno" and r.accumulation) else 0.0
        return (-_SEVERITY[r.kind], tz, -r.jumps, r.seed is None, r.seed or 0,
                r.source)
    worst_run = min(runs, key=rank, default=None)
    kind = worst_run.kind if worst_run else "none"
    edges, cycles, notes = structural or ((), (), ())
    definite = [c for c in cycles
                if all(_edge(edges, u, v).how == "always" for u, v in zip(c, c[1:]))]
    if kind in ("none", "undecided") and definite:
        kind = "zeno_instant"
    verdict = ("fail" if kind in ("zeno_instant", "zeno", "chatter")
               else "unknown" if kind == "undecided" or not runs else "pass")
    worst = None
    if worst_run is not None:
        worst = worst_run.to_dict()
        if replay is not None and worst_run.seed is not None:
            h = worst_run.horizon
            if h is not None and h != options.horizon:
                try:        # a run re-simulated from another campaign's horizon
                    worst["replay"] = replay(worst_run.seed, h)
                except TypeError:
                    worst["replay"] = replay(worst_run.seed)
            else:
                worst["replay"] = replay(worst_run.seed)
    zt = zerr = None
    if worst_run is not None and worst_run.accumulation is not None and kind == "zeno":
        zt = worst_run.accumulation.zeno_time
        zerr = worst_run.accumulation.zeno_time_error
    sampled, sampled_text = _sampled(runs, options)
    text = _explain(runs, worst_run, kind, counts, options, edges, cycles, definite,
                    sampled_text)
    return ZenoResult(
        verdict=verdict, kind=kind, zeno_time=zt, zeno_time_error=zerr,
        jumps=max((r.jumps for r in runs), default=0), samples=len(runs),
        horizon=options.horizon, counts=counts, worst=worst, edges=tuple(edges),
        cycles=tuple(cycles), notes=tuple(notes),
        regularisations=REGULARISATIONS if verdict != "pass" or cycles else (),
        method=("trace analysis (geometric fit of inter-jump intervals over every "
                "period up to 64 and every burst, Filippov sliding and shrinking dwell "
                "for chatter, instant loops) and structural check of guards after "
                "resets"),
        explanation=text, seconds=seconds, sampled=sampled)


def _run_name(run: ZenoRun) -> str:
    return "The nominal run" if run.seed is None else f"Run seed {run.seed}"


def _edge(edges, u, v) -> InstantEdge:
    return next(e for e in edges if e.after == u and e.fires == v)


def _explain(runs, worst, kind, counts, options, edges, cycles, definite,
             sampled_text="") -> str:
    parts = [f"{len(runs)} run{'s' if len(runs) != 1 else ''}: "
             + ", ".join(f"{v} {k}" for k, v in counts.items() if v) + "."]
    if sampled_text:
        parts.append(sampled_text)
    if worst is not None and worst.kind == "zeno_instant" and worst.instant:
        parts.append(f"{_run_name(worst)}: {worst.instant.jumps} jumps at the "
                     f"instant t={worst.instant.t:.9g} s, cycle "
                     f"{' -> '.join(worst.instant.cycle)} (a reset lands where the next "
                     f"guard already holds).")
    elif worst is not None and worst.kind == "zeno" and worst.accumulation:
        acc = worst.accumulation
        parts.append(
            f"{_run_name(worst)}: {acc.jumps} jump times in [{acc.t_first:.6g}, "
            f"{acc.t_last:.9g}] s contract geometrically (ratio {acc.ratio:.6g} per jump"
            + (f", {acc.period_ratio:.6g} per {acc.period} jumps" if acc.period > 1
               else "") + f", {acc.decades:.1f} decades) and go on to within "
            f"{max(acc.remaining, 0.0):.2g} s of the extrapolated accumulation (Zeno) "
            f"time t_Z = {acc.zeno_time:.10g} +- {acc.zeno_time_error:.2g} s (bar: "
            + ", ".join(f"{n} {v:.1g}" for n, v in acc.error_parts) + "). "
            f"The run ended with status {worst.status} at t={worst.t_final:.6g} s"
            + (f"; it has {len(worst.accumulations)} bursts, the first reached one is "
               f"reported" if len(worst.accumulations) > 1 else "") + ".")
    elif worst is not None and worst.kind == "chatter" and worst.chatter:
        ch = worst.chatter
        parts.append(
            f"{_run_name(worst)}: {ch.jumps} jumps alternating {ch.modes[0]} <-> "
            f"{ch.modes[1]} ({ch.transitions[0]}, {ch.transitions[1]}) within "
            f"[{ch.t_start:.9g}, {ch.t_end:.9g}] s, mean dwell {ch.mean_dwell:.3g} s "
            f"(min {ch.min_dwell:.3g} s), both directions on one switching surface (no "
            f"hysteresis)"
            + (f"; at {ch.sliding_fraction:.0%} of the switching points the flows on "
               f"both sides push toward the surface: sliding (Filippov)"
               if ch.sliding else "")
            + ("; the dwell times shrink" if ch.shrinking else "") + ".")
    elif worst is not None and worst.kind == "undecided":
        if worst.reason:
            parts.append(f"{_run_name(worst)}: {worst.reason}; nothing is claimed about "
                         f"the rest of the horizon. Raise simulation.max_jumps or the "
                         f"horizon, or fix the run's stop, to decide.")
        else:
            parts.append(f"{_run_name(worst)} stopped at max_jumps ({worst.jumps} jumps) "
                         f"with no geometric accumulation or chatter recognised; raise "
                         f"simulation.max_jumps or the horizon to decide.")
    else:
        stopped = sum(1 for r in runs for a in r.accumulations if a.outcome == "stopped")
        parts.append("No accumulation of jump times reached, no chatter (alternating "
                     f"jumps, >= {options.min_jumps}, on one surface, sliding or with "
                     "shrinking dwell) and no instant loop"
                     + (f"; {stopped} contracting burst{'s' if stopped != 1 else ''} "
                        f"stopped before its accumulation point (the jumps stop: not "
                        f"Zeno)" if stopped else "") + ".")
    if edges:
        parts.append("After a reset, transitions that may already hold: "
                     + "; ".join(f"{e.after} then {e.fires} ({e.how}, {e.method}"
                                 + (f", {e.fraction:.0%} of surface points"
                                    if e.method == "sampled" else "") + ")"
                                 for e in edges) + ".")
    if cycles:
        parts.append("Possible instant loops: "
                     + "; ".join(" -> ".join(c) for c in cycles)
                     + (" (proven to fire at once)" if definite else "") + ".")
    if kind != "none":
        parts.append("Regularisations: " + " | ".join(REGULARISATIONS) + ".")
    return " ".join(parts)
