"""The globals the native kernel reads: the reference's constants and slot numbers.

The tuning constants are *imported* from the numpy reference (:mod:`hybrid.simulate`,
:mod:`hybrid.events`, :mod:`hybrid.rk`), never restated, so the two backends cannot
drift apart.  :func:`kernel_constants` gives them by name; the generated kernel
module writes each as a literal (numba freezes globals at compile time, and the
cache key, the hash of that source, then changes with any of them).  The work
budget (``hybrid.simulate.MAX_RUN_STEPS``) is read at each call instead.

The kernel keeps a batch's state in two flat arrays, ``W`` (floats) and ``I``
(integers): fixed slots first (``F_*``, ``I_*``), then regions at the offsets in
``I``'s ``I_O*`` slots.  ``SI_``/``SF_``/``JI_``/``JF_`` name the columns of the step
and jump records, ``OI_``/``OF_`` those of the per-run outputs.
"""
from __future__ import annotations

__all__ = ["kernel_constants", "MESSAGE_KINDS", "RECORD_CODES", "OVERFLOWED"]

import sys

from .. import events, rk
from ..trace import STATUS_CODES, Status

# ``hybrid.simulate`` the module (the package re-exports the function of that name).
_sim = sys.modules[__name__.rsplit(".", 2)[0] + ".simulate"]

# ----------------------------------------------------------------- from the reference
RUNNING = int(_sim.RUNNING)
GUARD_BAND = float(_sim.GUARD_BAND)
STEP_FLOOR = float(_sim.STEP_FLOOR)
RESOLUTION_FLOOR = float(_sim.RESOLUTION_FLOOR)
GUARD_STEP_FACTOR = float(_sim.GUARD_STEP_FACTOR)
SMALL_STEP = float(_sim.SMALL_STEP)
SMALL_STEP_OF_HORIZON = float(_sim.SMALL_STEP_OF_HORIZON)
MAX_SMALL_STEPS = int(_sim.MAX_SMALL_STEPS)
MAX_RUN_STEPS = int(_sim.MAX_RUN_STEPS)
SAMPLES = tuple(float(v) for v in events.SAMPLES)
PROBES = tuple(float(v) for v in events.PROBES)
N_SAMPLES = len(SAMPLES)
N_PROBES = len(PROBES)
GUARD_RESOLUTION = float(events.GUARD_RESOLUTION)
DIP_ITERATIONS = int(events.DIP_ITERATIONS)
MAX_ROOT_ITERATIONS = int(events.MAX_ROOT_ITERATIONS)
GOLDEN = float(events._GOLDEN)
SAFETY = float(rk.SAFETY)
MIN_FACTOR = float(rk.MIN_FACTOR)
MAX_FACTOR = float(rk.MAX_FACTOR)
DOP853_LOW_WEIGHT = float(rk.DOP853_LOW_WEIGHT)

_CODES = {s: k for k, s in enumerate(STATUS_CODES)}
STATUS_HORIZON = _CODES[Status.HORIZON]
STATUS_MAX_JUMPS = _CODES[Status.MAX_JUMPS]
STATUS_ZENO_INSTANT = _CODES[Status.ZENO_INSTANT]
STATUS_INVARIANT_VIOLATED = _CODES[Status.INVARIANT_VIOLATED]
STATUS_NON_FINITE = _CODES[Status.NON_FINITE]
STATUS_STEP_UNDERFLOW = _CODES[Status.STEP_UNDERFLOW]
STATUS_MAX_STEPS = _CODES[Status.MAX_STEPS]

# ----------------------------------------------------------------- the kernel's own
#: Status of a run abandoned because a record buffer is full (it is simulated again
#: with larger buffers; never returned).
OVERFLOWED = -2
#: Message kinds; the texts are formatted by hybrid.native.backend.
MESSAGE_KINDS = ("none", "flow", "step", "small_max_step", "small_flow",
                 "left_invariant", "zeno", "max_jumps", "reset", "entry_invariant",
                 "budget")
(MSG_NONE, MSG_FLOW, MSG_STEP, MSG_SMALL_MAX_STEP, MSG_SMALL_FLOW, MSG_LEFT_INVARIANT,
 MSG_ZENO, MSG_MAX_JUMPS, MSG_RESET, MSG_ENTRY_INVARIANT, MSG_BUDGET) = range(11)
#: Record levels as codes: 0 jumps only, 1 step ends, 2 step ends with dense output.
RECORD_CODES = {"jumps": 0, "steps": 1, "dense": 2}

# The kernel keeps everything of a batch in two flat arrays (few arguments per
# function keep numba's compile time short): W (floats) and I (integers).  Their
# first slots are fixed and named here; the regions after them depend on the
# dimensions and start at the offsets stored in I's ``I_O*`` slots
# (hybrid.native.backend lays them out).

#: Fixed float slots of W: the run's time, proposed step, time of the current
#: instant (event iteration), |dg/dt| of the guard just taken (its band); the stop
#: message's time and step; the settings.
(F_T, F_H, F_INSTANT_T, F_BAND_RATE, F_MSG_T, F_MSG_H, F_HORIZON, F_RTOL, F_ATOL,
 F_EVENT_TOL, F_MAX_STEP, F_FIXED) = range(12)
#: Fixed integer slots of I: the run's mode, status, jumps, steps tried (budget),
#: consecutive small steps, jumps at the current instant; the stop message's kind,
#: mode, transition and counts; the settings; the record counters, capacities and
#: row widths; the work budget (hybrid.simulate.MAX_RUN_STEPS when called); the
#: dimensions.
(I_MODE, I_STATUS, I_JUMPS, I_WORK, I_SMALL, I_INSTANT,
 I_MSG_KIND, I_MSG_MODE, I_MSG_K, I_MSG_COUNT, I_MSG_COUNT2,
 I_MAX_JUMPS, I_PER_INSTANT, I_RECORD, I_ERROR_ORDER,
 I_N_STEPS, I_N_JUMPS, I_STEP_CAP, I_JUMP_CAP, I_STEP_WIDTH, I_JUMP_WIDTH, I_BUDGET,
 I_D, I_M, I_K, I_STAGES, I_DENSE_ORDER, I_N_ERR, I_N_MAIN,
 # addresses of the automaton's compiled functions (hybrid.native.ffi)
 I_FN_FLOW, I_FN_GUARD, I_FN_RATE, I_FN_PROVIDED, I_FN_RESET, I_FN_INVARIANT,
 # offsets of W's regions: state, registers, parameters, derivative, step start,
 # step end, y_new, a stage's state, a dense state, a reset's output (d + m),
 # probe times, a guard at the probes, its rate and slope at the samples, crossing
 # fraction per transition of the mode, stages K (s, d), dense coefficients Q
 # (p, d), error estimates (e, d), probe states (probes, d), and the tableau: nodes
 # c (s,), stage matrix values (s, s), weights, error weights (e, n_main + 1), dense
 # weights (s, p)
 I_OX, I_OR, I_OP, I_OF, I_OY0, I_OYEND, I_OYNEW, I_OYSTAGE, I_OXS, I_OZ,
 I_OTP, I_OG, I_ORATE, I_OSLOPE, I_OCAND, I_OK, I_OQ, I_OERR, I_OXP,
 I_OC, I_OAVAL, I_OBVAL, I_OERRW, I_ODENSEW,
 # offsets of I's regions: per mode the first of its deterministic transitions in
 # the list (n_modes + 1,), the list, per transition strict / has provided / target
 # / crossed either way, per mode has an invariant; the tableau's stage matrix
 # columns (s, s) and row lengths (s,), the weights' columns, the error and dense
 # rows with a nonzero, with their counts
 I_OPTR, I_OIDX, I_OSTRICT, I_OPROV, I_OTARGET, I_OEITHER, I_OHASINV,
 I_OAIDX, I_OALEN, I_OBIDX, I_NB, I_OERRIDX, I_NERRIDX, I_ODENSEIDX, I_NDENSEIDX,
 I_FIXED) = range(75)
#: Columns of the record arrays: steps_i (run, segment), steps_f (t0, h, theta, then
#: y0 (d), y_end (d), Q (d, p) in the layout of BatchTables), jumps_i (run, j,
#: transition), jumps_f (t, then state before (d), registers before (m), state
#: after (d), registers after (m)).
SI_RUN, SI_SEGMENT, SI_SIZE = range(3)
SF_T0, SF_H, SF_THETA, SF_Y0 = range(4)
JI_RUN, JI_J, JI_K, JI_SIZE = range(4)
JF_T, JF_XB = range(2)
#: Columns of the per-run outputs: out_i (status, mode, jumps, message kind, mode,
#: transition, count, count2), out_f (t, message t, message h, then x (d), r (m)).
(OI_STATUS, OI_MODE, OI_JUMPS, OI_MSG_KIND, OI_MSG_MODE, OI_MSG_K, OI_MSG_COUNT,
 OI_MSG_COUNT2, OI_SIZE) = range(9)
OF_T, OF_MSG_T, OF_MSG_H, OF_X = range(4)

_PREFIXES = ("F_", "I_", "SI_", "SF_", "JI_", "JF_", "OI_", "OF_", "MSG_", "STATUS_")
_EXPORTED = tuple(
    ["RUNNING", "OVERFLOWED", "GUARD_BAND", "STEP_FLOOR", "RESOLUTION_FLOOR",
     "GUARD_STEP_FACTOR", "SMALL_STEP", "SMALL_STEP_OF_HORIZON", "MAX_SMALL_STEPS",
     "MAX_RUN_STEPS", "SAMPLES", "PROBES", "N_SAMPLES", "N_PROBES", "GUARD_RESOLUTION",
     "DIP_ITERATIONS", "MAX_ROOT_ITERATIONS", "GOLDEN", "SAFETY", "MIN_FACTOR",
     "MAX_FACTOR", "DOP853_LOW_WEIGHT"]
    + sorted(n for n, v in dict(globals()).items()
             if n.startswith(_PREFIXES) and isinstance(v, int)))


def kernel_constants() -> dict[str, object]:
    """Every global the kernel reads, by name (floats, ints, tuples of floats)."""
    g = globals()
    return {name: g[name] for name in _EXPORTED}
