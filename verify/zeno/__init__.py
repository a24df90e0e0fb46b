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
  periods that fit the same burst, and the errors of the simulated jump times: the
  event-location tolerance at every jump, every jump's time resolution, and the
  integrator's rtol over the run and carried through the burst (rtol (t_Z - t_j) from
  each jump j: a contraction maps a relative error of one cycle onto all later ones).
  A jump's *time resolution* is the larger of the assumed time noise and the time its
  guard takes to change by :data:`~verify.zeno.tuning.STATE_RESOLUTION` units of
  floating-point resolution at the crossing (a wall at 0.3 rad resolves angles to
  eps * 0.3 only).  A burst is

  - *reached* when its jumps went on (fitted or below the time resolution) until the
    remaining time to t_Z is below :data:`REACH_NOISE` time noises, or until the next
    due cycle would last at most :data:`UNRESOLVED_CYCLES` time resolutions of its
    last jumps (unresolvable: the simulator leaks through the surface there) --
    whatever the run did next: a leak, a second burst, a later mode change -- or the
    simulator stopped at t_Z (max_jumps, an instant loop, an error);
  - *stopped* when the run flowed on past the next due jump of the pattern with no
    such jump (the jumps stop: a ball that comes to rest is not Zeno), or when the
    burst ends with a transition taken nowhere else in it and the run flows on (a
    `stop` into a rest mode), even within the time resolution of t_Z;
  - *cut* when the run ended before either could be seen (undecided); a shorter
    (below MIN_DECADES) but steady contraction still going on at the end of the run
    is cut too.

  Every burst of a run counts, wherever it lies: a simulator that leaks through the
  accumulation point and starts a second burst still shows the first one, and the
  earliest reached burst is the finding.  No execution passes its Zeno point: what
  the run did after it is reported as a numerical continuation, not as behaviour.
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

Modules: :mod:`~verify.zeno.options` (``checks.zeno``), :mod:`~verify.zeno.findings`
(what is found), :mod:`~verify.zeno.accumulation` (bursts, t_Z and its error bar),
:mod:`~verify.zeno.guards` (guards at jump states, time resolution of jumps),
:mod:`~verify.zeno.chatter`, :mod:`~verify.zeno.instant` (instant loops),
:mod:`~verify.zeno.runs` (per run, other campaigns' runs),
:mod:`~verify.zeno.structural`, :mod:`~verify.zeno.result` (verdict and explanation)
and :mod:`~verify.zeno.tuning` (the constants).
"""
from __future__ import annotations

from .accumulation import find_accumulations, fit_accumulation
from .chatter import find_chatter
from .findings import Accumulation, Chatter, InstantEdge, InstantLoop, ZenoRun
from .guards import jump_resolution
from .instant import instant_loop
from .options import ZenoOptions
from .result import ZenoResult, regularisations, summarize
from .runs import ZenoConsumer, analyze_run, campaign_evidence
from .structural import structural_check
from .tuning import (BOUNDARY_TOL, CHATTER_JUMPS, END_JUMPS, EPS, EVENT_TOL,
                     EVIDENCE_RUNS, HOLD_TOL, INTEGRATION_FACTOR, MAX_PERIOD,
                     MIN_DECADES, MIN_WINDOW, NEWTON_STEPS, POINTS_PER_RUN, RATIO_BAND,
                     REACH_NOISE, RESOLVED_NOISE, SCENARIO_SAMPLES, SHRINK_DECADES,
                     STATE_RESOLUTION, STOP_FACTOR, SURFACE_SAMPLES, SURFACE_TOL,
                     TIME_NOISE, UNRESOLVED_CYCLES, ZENO_LIKE_STATUSES, ZENO_RATIO_MAX)

__all__ = ["ZenoOptions", "Accumulation", "Chatter", "InstantLoop", "ZenoRun",
           "InstantEdge", "ZenoResult", "ZenoConsumer", "fit_accumulation",
           "find_accumulations", "find_chatter", "instant_loop", "analyze_run",
           "structural_check", "campaign_evidence", "summarize", "jump_resolution",
           "regularisations", "SCENARIO_SAMPLES", "ZENO_LIKE_STATUSES",
           # the tuning constants, as before the split (``verify.zeno.CHATTER_JUMPS``)
           "BOUNDARY_TOL", "CHATTER_JUMPS", "END_JUMPS", "EPS", "EVENT_TOL",
           "EVIDENCE_RUNS", "HOLD_TOL", "INTEGRATION_FACTOR", "MAX_PERIOD", "MIN_DECADES",
           "MIN_WINDOW", "NEWTON_STEPS", "POINTS_PER_RUN", "RATIO_BAND", "REACH_NOISE",
           "RESOLVED_NOISE", "SHRINK_DECADES", "STATE_RESOLUTION", "STOP_FACTOR",
           "SURFACE_SAMPLES", "SURFACE_TOL", "TIME_NOISE", "UNRESOLVED_CYCLES",
           "ZENO_RATIO_MAX"]
