"""Zero-crossing detection and location on the dense output of a step.

A guard function g fires where it goes from ``g > 0`` to ``g <= 0`` (``g < 0`` when
strict).  Within one step g is sampled at fractions ``SAMPLES`` of the step together
with its time derivative; a sub-interval brackets a crossing when g changes sign in
it, and also when g stays positive at both ends but has a local minimum inside
(dg/dt < 0 then > 0): the minimum is then searched, so that a guard crossed twice
inside one step is not missed.

All functions are vectorised over the events being processed: every argument's
last axis has length n (one entry per (trajectory, transition) pair).

Events at *known* times, the rings of switching transitions (``switching: {rate,
dwell}``), are kept by :class:`SwitchingClocks`: the simulator ends a step at the
earliest ring, so such an event is met exactly, with no location needed.
"""
from __future__ import annotations

__all__ = ["SAMPLES", "MIDPOINTS", "PROBES", "fired", "orientation", "first_crossing",
           "under_resolved",
           "locate_crossing", "minimize_on", "locate_change", "SWITCHING_SPAWN_KEY",
           "SWITCHING_BLOCK", "switching_generator", "SwitchingClocks"]

from typing import Callable, Sequence

import numpy as np

#: Fractions of a step where guards and invariants are sampled (0 is the step start).
#: With the guards' time derivatives at the same points, a crossing pair between two
#: samples shows as a dip or a peak and is searched for.
SAMPLES = np.array([0.0, 0.5, 1.0])
#: Midpoints of the sample intervals, where a guard's value checks its interpolant.
MIDPOINTS = 0.5 * (SAMPLES[:-1] + SAMPLES[1:])
#: Samples then midpoints: where guards are evaluated in one call per step.
PROBES = np.concatenate([SAMPLES, MIDPOINTS])
#: A step is too long for a guard when, between two samples on the same side of
#: zero, the cubic Hermite interpolant of the samples misses the guard's value at the
#: midpoint by more than this fraction of the guard's smallest distance to zero there.
GUARD_RESOLUTION = 0.25
#: Iterations of the golden-section search for a dip between two samples.
DIP_ITERATIONS = 40
#: Bound on root-finding iterations (Illinois with bisection safeguard).
MAX_ROOT_ITERATIONS = 200
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0

ThetaFunction = Callable[[np.ndarray], np.ndarray]


def fired(g: np.ndarray, strict: np.ndarray | bool) -> np.ndarray:
    """Whether the condition of a guard holds: g <= 0, or g < 0 when strict."""
    return np.where(strict, g < 0, g <= 0)


def orientation(g0: np.ndarray, rate0: np.ndarray) -> np.ndarray:
    """Sign that turns a guard crossed in either direction into a downward one.

    A guard ``lhs == rhs`` fires where g changes sign; over one step this is the
    downward crossing of ``sign * g``, with ``sign`` the side g starts the step on.
    A step that starts on the surface (g = 0, e.g. after a reset onto it) takes the
    side the flow leaves to, so that leaving the surface is not a crossing.

    Parameters
    ----------
    g0, rate0 : (n,)
        The guard and its time derivative at the start of the step.

    Returns
    -------
    sign : (n,) of +1.0 or -1.0
    """
    side = np.where(g0 != 0, g0, rate0)
    return np.where(side < 0, -1.0, 1.0)


def first_crossing(g: np.ndarray, rate: np.ndarray, strict: np.ndarray,
                   fun_for: Callable[[np.ndarray], ThetaFunction], tol: np.ndarray
                   ) -> np.ndarray:
    """Step fraction of the first crossing of a guard inside a step.

    Sub-intervals between samples are examined in time order.  A sub-interval holds
    a crossing when g goes from > 0 to holding across it; when g is positive at both
    ends but dips (dg/dt < 0 then > 0), or holds at both ends but peaks above zero
    (dg/dt > 0 then < 0), the extremum is searched first, so that two crossings
    inside one sub-interval are not missed.

    Parameters
    ----------
    g, rate : (s, n)
        Guard values and their time derivatives at ``SAMPLES``.
    strict : (n,) bool
    fun_for : callable
        ``fun_for(sel)`` returns theta (len(sel),) -> g (len(sel),) for the events
        ``sel`` (indices into n), evaluated on the dense output.
    tol : (n,)
        Location tolerance in step fractions.

    Returns
    -------
    theta : (n,) fraction of the step just after the first crossing; inf where none.
    """
    n = g.shape[1]
    theta = np.full(n, np.inf)
    positive = g > 0
    hold = fired(g, strict)
    falling, rising = rate[:-1] < 0, rate[1:] > 0
    cross_all = positive[:-1] & hold[1:]
    dip_all = positive[:-1] & positive[1:] & falling & rising
    peak_all = ~positive[:-1] & hold[1:] & (rate[:-1] > 0) & (rate[1:] < 0)
    if not (cross_all.any() or dip_all.any() or peak_all.any()):
        return theta          # the common case: nothing happens in this step
    open_ = np.ones(n, dtype=bool)
    for k in range(g.shape[0] - 1):
        cross, dip, peak = cross_all[k] & open_, dip_all[k] & open_, peak_all[k] & open_
        if not (cross.any() or dip.any() or peak.any()):
            continue
        lo = np.full(n, SAMPLES[k])
        hi = np.full(n, SAMPLES[k + 1])
        g_lo, g_hi = g[k].copy(), g[k + 1].copy()
        found = cross.copy()
        if dip.any():
            sel = np.nonzero(dip)[0]
            t_min, g_min = minimize_on(fun_for(sel), lo[sel], hi[sel])
            real = fired(g_min, strict[sel])
            hi[sel[real]], g_hi[sel[real]] = t_min[real], g_min[real]
            found[sel[real]] = True
        if peak.any():
            sel = np.nonzero(peak)[0]
            f = fun_for(sel)
            t_max, neg = minimize_on(lambda th: -f(th), lo[sel], hi[sel])
            real = -neg > 0
            lo[sel[real]], g_lo[sel[real]] = t_max[real], -neg[real]
            found[sel[real]] = True
        if found.any():
            sel = np.nonzero(found)[0]
            # Located strictly past the surface (g < 0) even for a non-strict guard,
            # where it can be: a state exactly on the surface would satisfy the
            # opposite guard of the next mode too, and loop at one instant.
            theta[sel] = locate_crossing(fun_for(sel), lo[sel], hi[sel], g_lo[sel],
                                         g_hi[sel], np.ones(sel.size, bool), tol[sel])
            open_[sel] = False
    return theta


def under_resolved(g: np.ndarray, slope: np.ndarray, g_mid: np.ndarray) -> np.ndarray:
    """Whether the samples of a guard are too sparse to rule out a hidden crossing.

    Parameters
    ----------
    g, slope : (s, n)
        Guard values at ``SAMPLES`` and their derivatives per unit step fraction
        (dg/dt times the step).
    g_mid : (s - 1, n)
        Guard values at ``MIDPOINTS``.

    Returns
    -------
    (n,) bool: some sub-interval without a sign change is not resolved (see
    ``GUARD_RESOLUTION``); the step should be shortened.
    """
    width = np.diff(SAMPLES)[:, None]
    ga, gb = g[:-1], g[1:]
    hermite = 0.5 * (ga + gb) + width * (slope[:-1] - slope[1:]) / 8.0
    miss = np.abs(g_mid - hermite)
    same_side = (ga > 0) == (gb > 0)
    near = np.minimum(np.minimum(np.abs(ga), np.abs(gb)), np.abs(g_mid))
    return np.any(same_side & ~(miss <= GUARD_RESOLUTION * near), axis=0)


def minimize_on(fun: ThetaFunction, lo: np.ndarray, hi: np.ndarray,
                iterations: int = DIP_ITERATIONS) -> tuple[np.ndarray, np.ndarray]:
    """Golden-section search for the minimum of ``fun`` on [lo, hi] (each (n,)).

    Returns (theta, value) of the best point seen, each (n,).
    """
    a, b = lo.copy(), hi.copy()
    c = b - _GOLDEN * (b - a)
    d = a + _GOLDEN * (b - a)
    fc, fd = fun(c), fun(d)
    best_t = np.where(fc < fd, c, d)
    best_f = np.minimum(fc, fd)
    for _ in range(iterations):
        left = fc < fd  # the minimum lies in [a, d]
        a_new = np.where(left, a, c)
        b_new = np.where(left, d, b)
        # Golden section reuses one interior point per iteration.
        keep_t = np.where(left, c, d)
        keep_f = np.where(left, fc, fd)
        probe = np.where(left, b_new - _GOLDEN * (b_new - a_new),
                         a_new + _GOLDEN * (b_new - a_new))
        fp = fun(probe)
        c, fc = np.where(left, probe, keep_t), np.where(left, fp, keep_f)
        d, fd = np.where(left, keep_t, probe), np.where(left, keep_f, fp)
        a, b = a_new, b_new
        better = fp < best_f
        best_t = np.where(better, probe, best_t)
        best_f = np.where(better, fp, best_f)
    return best_t, best_f


def locate_crossing(fun: ThetaFunction, lo: np.ndarray, hi: np.ndarray,
                    g_lo: np.ndarray, g_hi: np.ndarray, strict: np.ndarray,
                    tol: np.ndarray) -> np.ndarray:
    """Locate where g goes from > 0 (at ``lo``) to firing (at ``hi``).

    Illinois regula falsi with a bisection safeguard, vectorised.

    Parameters
    ----------
    fun : callable theta (n,) -> g (n,)
    lo, hi, g_lo, g_hi : (n,)
        A bracket: g_lo > 0 and ``fired(g_hi, strict)``.
    tol : (n,)
        Width in theta at which to stop (event tolerance divided by the step).

    Returns
    -------
    theta : (n,) the right end of the final bracket, where the guard holds, so the
        state there is the one just after the crossing.
    """
    lo, hi, g_lo, g_hi = lo.copy(), hi.copy(), g_lo.copy(), g_hi.copy()
    side = np.zeros(lo.shape, dtype=int)
    width0 = hi - lo
    for it in range(MAX_ROOT_ITERATIONS):
        open_ = (hi - lo) > tol
        if not open_.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        # Bisect when the secant point is unusable or the bracket shrinks too slowly.
        slow = (hi - lo) > width0 * 0.5 ** (it // 3 + 1) * 4
        bad = ~np.isfinite(x) | slow
        x = np.where(bad, 0.5 * (lo + hi), x)
        # Stay at least tol/2 inside the bracket, so it shrinks by that much at least
        # and the final bracket closes from both sides.
        x = np.clip(x, lo + 0.5 * tol, hi - 0.5 * tol)
        x = np.where(open_, x, hi)
        gx = fun(x)
        hold = fired(gx, strict)
        move_hi = open_ & hold
        move_lo = open_ & ~hold
        # Illinois: halve the stale end's value when the same end moves twice.
        g_lo = np.where(move_hi & (side == 1), 0.5 * g_lo, g_lo)
        g_hi = np.where(move_lo & (side == -1), 0.5 * g_hi, g_hi)
        hi = np.where(move_hi, x, hi)
        g_hi = np.where(move_hi, gx, g_hi)
        lo = np.where(move_lo, x, lo)
        g_lo = np.where(move_lo, gx, g_lo)
        side = np.where(move_hi, 1, np.where(move_lo, -1, side))
    return hi


def locate_change(fun: Callable[[np.ndarray], np.ndarray], lo: np.ndarray,
                  hi: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Bisection for where a boolean goes from True (at lo) to False (at hi).

    Returns the right end of the final bracket (first point seen False), (n,).
    """
    lo, hi = lo.copy(), hi.copy()
    for _ in range(MAX_ROOT_ITERATIONS):
        open_ = (hi - lo) > tol
        if not open_.any():
            break
        mid = np.where(open_, 0.5 * (lo + hi), hi)
        ok = fun(mid)
        lo = np.where(open_ & ok, mid, lo)
        hi = np.where(open_ & ~ok, mid, hi)
    return hi


# --------------------------------------------------------------------------- known times

#: Run seed s draws its switching signal from ``SeedSequence(s, spawn_key=(0,))``, the
#: first child of the scenario's ``SeedSequence(s)``: independent of the scenario
#: draws (which are unchanged by it), and a function of s alone.
SWITCHING_SPAWN_KEY = (0,)
#: Standard exponentials drawn from a run's stream at a time (a buffer; the sequence
#: of values a run uses does not depend on it).
SWITCHING_BLOCK = 32


def switching_generator(seed: int) -> np.random.Generator:
    """The random stream of run ``seed``'s switching signal.

    ``default_rng(SeedSequence(seed, spawn_key=SWITCHING_SPAWN_KEY))``: the first child
    of ``SeedSequence(seed)`` (whose own stream, ``default_rng(seed)``, draws the run's
    scenario).  The run uses its standard exponentials in order: on each entry into a
    mode one per switching transition of the mode (in listing order), and one more
    each time a ring is discarded because ``provided`` does not hold.
    """
    return np.random.default_rng(np.random.SeedSequence(int(seed),
                                                        spawn_key=SWITCHING_SPAWN_KEY))


class SwitchingClocks:
    """The clocks of the switching transitions of a batch of n runs.

    On entry into a mode (:meth:`schedule`) each switching transition k of the mode
    rings at ``t + dwell_k + E / rate_k``, E the run's next standard exponential;
    ``next_ring`` (n,) [s] is the earliest ring of each run (inf: none).  At a ring
    (:meth:`ring`) the transition fires if its ``provided`` holds, else it rings
    again ``E' / rate_k`` later.

    Parameters
    ----------
    compiled : hybrid.compile.CompiledAutomaton
    X, R, P : (d, n), (m, n), (k, n) arrays
        Initial states, registers and parameters (rates and dwell times are
        expressions of parameters, evaluated once).
    seeds : sequence of int, length n, or None
        Run i's stream is :func:`switching_generator` of ``seeds[i]`` (of i if None).
    """

    def __init__(self, compiled, X: np.ndarray, R: np.ndarray, P: np.ndarray,
                 seeds: Sequence[int] | None):
        self.c = compiled
        n = X.shape[1]
        if seeds is not None and len(seeds) != n:
            raise ValueError(f"seeds: expected one seed per run ({n}), got {len(seeds)}")
        self.index = np.array(compiled.automaton.switching_transitions, dtype=int)
        self.row = {int(k): r for r, k in enumerate(self.index)}
        shape = (self.index.size, n)
        self.rate, self.dwell = np.empty(shape), np.empty(shape)
        t0 = np.zeros(n)
        for r, k in enumerate(self.index):
            self.rate[r] = compiled.switching_rates[k](t0, X, R, P)
            self.dwell[r] = compiled.switching_dwells[k](t0, X, R, P)
        #: (s, n) next ring time of each switching transition (row r is transition
        #: ``index[r]``), inf while its source mode is not active.
        self.rings = np.full(shape, np.inf)
        self.next_ring = np.full(n, np.inf)
        self.seeds = list(range(n)) if seeds is None else [int(x) for x in seeds]
        self.generators: list[np.random.Generator | None] = [None] * n
        self.buffer = np.empty((n, SWITCHING_BLOCK))
        self.position = np.full(n, SWITCHING_BLOCK)

    def invalid(self) -> list[tuple[int, str]]:
        """(run, message) of the runs whose parameters (scenario draws) give a rate
        <= 0 or a dwell < 0, which the loader could not see."""
        names = [tr.name for tr in self.c.automaton.transitions]
        bad_rate = ~(np.isfinite(self.rate) & (self.rate > 0))
        bad_dwell = ~(np.isfinite(self.dwell) & (self.dwell >= 0))
        out = []
        for r, i in zip(*np.nonzero(bad_rate | bad_dwell)):
            what, value, need = (("rate", self.rate[r, i], "> 0") if bad_rate[r, i]
                                 else ("dwell", self.dwell[r, i], ">= 0"))
            out.append((int(i), f"switching.{what} of {names[self.index[r]]} is "
                                f"{value:g} with this run's parameters (expected a "
                                f"finite number {need})"))
        return out

    def _exponentials(self, idx: np.ndarray) -> np.ndarray:
        """The next standard exponential of each run of ``idx`` (distinct runs)."""
        for i in idx[self.position[idx] >= SWITCHING_BLOCK]:
            gen = self.generators[i]
            if gen is None:
                gen = self.generators[i] = switching_generator(self.seeds[i])
            self.buffer[i] = gen.standard_exponential(SWITCHING_BLOCK)
            self.position[i] = 0
        out = self.buffer[idx, self.position[idx]]
        self.position[idx] += 1
        return out

    @staticmethod
    def _after(t: np.ndarray, ring: np.ndarray) -> np.ndarray:
        # A ring is strictly after the current time (an exponential may round to 0),
        # so every ring ends a step of positive length.
        return np.maximum(ring, np.nextafter(t, np.inf))

    def schedule(self, idx: np.ndarray, t: np.ndarray, modes: np.ndarray) -> None:
        """Runs ``idx`` have just entered ``modes`` at times ``t``: start the clocks of
        those modes (the clocks of the modes they left are dropped)."""
        if idx.size == 0:
            return
        self.rings[:, idx] = np.inf
        for q in np.unique(modes):
            sel = np.nonzero(modes == q)[0]
            i = idx[sel]
            for k in self.c.switching_from[q]:
                r = self.row[k]
                wait = self._exponentials(i) / self.rate[r, i]
                self.rings[r, i] = self._after(t[sel], t[sel] + self.dwell[r, i] + wait)
        self.next_ring[idx] = self.rings[:, idx].min(axis=0)

    def ring(self, idx: np.ndarray, t: np.ndarray, X: np.ndarray, R: np.ndarray,
             P: np.ndarray) -> np.ndarray:
        """Runs ``idx`` stand at their earliest ring (state ``t``, ``X``, ``R``,
        ``P`` of those runs): the switching transition that fires, or -1 where its
        ``provided`` does not hold (it is rescheduled)."""
        rows = np.argmin(self.rings[:, idx], axis=0)     # ties: the first listed
        winner = np.full(idx.size, -1)
        for r in np.unique(rows):
            loc = np.nonzero(rows == r)[0]
            k = int(self.index[r])
            prov = self.c.provided[k]
            ok = np.ones(loc.size, dtype=bool) if prov is None else np.asarray(
                prov(t[loc], X[:, loc], R[:, loc], P[:, loc]), dtype=bool)
            winner[loc[ok]] = k
            again = idx[loc[~ok]]
            if again.size:
                wait = self._exponentials(again) / self.rate[r, again]
                self.rings[r, again] = self._after(t[loc[~ok]],
                                                   self.rings[r, again] + wait)
                self.next_ring[again] = self.rings[:, again].min(axis=0)
        return winner
