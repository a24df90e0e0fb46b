"""The numba backend of :func:`hybrid.simulate.simulate`: same arguments, same result.

:func:`decline_reason` says why an automaton cannot run natively (None when it
can); :func:`native_kernel` generates, caches and loads what it needs (the shared
kernel and the automaton's functions, :mod:`hybrid.native.cache`);
:func:`simulate_native` lays out the work arrays, runs the batch and returns the
:class:`~hybrid.trace.BatchResult` the numpy reference would
(:mod:`hybrid.native.results`).
"""
from __future__ import annotations

__all__ = ["decline_reason", "kernel_loaded", "native_kernel", "simulate_native",
           "NativeKernel", "numba_available", "work_budget"]

import dataclasses
import sys
import time
import weakref
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..compile import CompiledAutomaton
from ..model import Guard, Mode, SimulationSettings, Transition
from ..tableaus import METHODS, Tableau
from ..trace import BatchResult
from . import cache, codegen, constants as C, parity
from .results import batch_result

#: Initial record capacity: per run (steps, jumps) and at least (MIN_STEPS,
#: MIN_JUMPS) rows; the arrays double when full.  np.empty only reserves address
#: space, so unused capacity costs no memory.
STEPS_PER_RUN = 256
JUMPS_PER_RUN = 16
MIN_STEPS = 1024
MIN_JUMPS = 256
#: Model fields the kernel implements; a field outside these with a value other than
#: its default is a feature the kernel does not know, and the backend declines.
KNOWN_FIELDS = {
    Guard: {"function", "strict", "text", "either"},
    Transition: {"name", "source", "target", "guard", "provided", "reset", "switching"},
    Mode: {"name", "flow", "invariant", "lyapunov"},
    SimulationSettings: {"horizon", "rtol", "atol", "event_tol", "max_step",
                         "max_jumps", "max_jumps_per_instant", "method", "backend"},
    CompiledAutomaton: {"automaton", "flows", "guards", "guard_rates", "strict",
                        "provided", "resets", "invariants", "lyapunov",
                        "initial_state_fn", "initial_registers_fn", "parameter_fn",
                        "transitions_from", "targets", "sources", "switching_from",
                        "switching_rates", "switching_dwells", "either"},
}

# Per process: kernels (or the error that prevented one) by compiled automaton (id,
# with a weak reference to check that the object is still the same one).
_KERNELS: dict[int, tuple[weakref.ref, "NativeKernel | Exception"]] = {}


def numba_available() -> bool:
    """Whether numba can be imported."""
    try:
        import numba  # noqa: F401
    except Exception:   # ImportError, or a broken install (llvmlite)
        return False
    return True


def _unknown_feature(obj: object) -> str | None:
    """The first field of ``obj`` outside :data:`KNOWN_FIELDS` set to a non-default."""
    known = KNOWN_FIELDS[type(obj)]
    for f in dataclasses.fields(obj):
        if f.name in known:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            return f"{type(obj).__name__}.{f.name}"
        if getattr(obj, f.name) != default:
            return f"{type(obj).__name__}.{f.name}"
    return None


def decline_reason(compiled: CompiledAutomaton,
                   settings: SimulationSettings | None = None) -> str | None:
    """Why the numba backend cannot simulate ``compiled`` (None: it can)."""
    if not numba_available():
        return "numba is not installed"
    a = compiled.automaton
    if compiled.has_switching:
        return ("switching transitions (`switching:`, random clocks) are not "
                "implemented by the numba kernel")
    if not a.state:
        return "an automaton without state variables"
    objects = [compiled, *a.modes, *a.transitions, *(tr.guard for tr in a.transitions),
               settings or a.simulation]
    for obj in objects:
        what = _unknown_feature(obj)
        if what is not None:
            return f"{what} is a feature the numba kernel does not implement"
    try:
        native_kernel(compiled)
    except codegen.UnsupportedExpression as err:
        return f"an expression the numba backend cannot compile: {err}"
    except Exception as err:   # numba's typing or lowering errors: decline, never differ
        first = str(err).strip().splitlines()[0] if str(err).strip() else ""
        return f"numba could not compile the automaton ({type(err).__name__}: {first})"
    return None


# ----------------------------------------------------------------- the kernel
@dataclass(frozen=True)
class NativeKernel:
    """What the kernel needs of one automaton.

    ``functions``: the six compiled dispatchers ``(flow, guard, guard_rate,
    provided, reset, invariant)``; ``tables``: per mode its deterministic transitions
    in priority order (CSR: ``ptr`` (q+1,), ``idx``), per transition ``strict``,
    ``provided`` present, ``target``, ``either`` (crossed either way), per mode
    ``invariant`` present; ``widest``: most transitions of one mode.
    """

    kernel: cache.KernelModule
    automaton: cache.KernelModule
    functions: tuple
    tables: dict
    widest: int
    seconds: float


def _model_tables(compiled: CompiledAutomaton) -> dict:
    a = compiled.automaton
    n_trans = len(a.transitions)
    ptr = [0]
    idx: list[int] = []
    for trs in compiled.transitions_from:
        idx.extend(trs)
        ptr.append(len(idx))
    either = tuple(getattr(compiled, "either", ())) or (False,) * n_trans
    return {"ptr": ptr, "idx": idx, "strict": [int(s) for s in compiled.strict],
            "provided": [int(p is not None) for p in compiled.provided],
            "target": list(compiled.targets), "either": [int(e) for e in either],
            "invariant": [int(m.invariant is not None) for m in a.modes]}


def kernel_loaded(compiled: CompiledAutomaton) -> bool:
    """Whether ``compiled``'s kernel is loaded in this process already."""
    hit = _KERNELS.get(id(compiled))
    return hit is not None and hit[0]() is compiled and isinstance(hit[1], NativeKernel)


def native_kernel(compiled: CompiledAutomaton) -> NativeKernel:
    """The kernel and compiled functions of ``compiled`` (cached on disk by content
    and per process by object; compilation itself happens at the first run).

    Raises codegen.UnsupportedExpression when an expression cannot be printed.
    """
    key = id(compiled)
    hit = _KERNELS.get(key)
    if hit is not None and hit[0]() is compiled:
        if isinstance(hit[1], Exception):
            raise hit[1]      # a failure is remembered too: never compiled twice
        return hit[1]
    t0 = time.perf_counter()
    try:
        found = parity.choices(cache.cache_directory())
        kernel = cache.load_module(cache.kernel_source(found))
        source, helpers, elementary = codegen.automaton_source(compiled)
        module = cache.load_module(cache.automaton_module_source(
            source, helpers, elementary, found, compiled.automaton.name))
        functions = tuple(getattr(module.module, name)
                          for name, _, _ in codegen.DISPATCHERS)
        tables = _model_tables(compiled)
        widest = max([b - a for a, b in zip(tables["ptr"][:-1], tables["ptr"][1:])]
                     + [1])
        kern: NativeKernel | Exception = NativeKernel(kernel, module, functions, tables,
                                                      widest, time.perf_counter() - t0)
    except Exception as err:
        kern = err
    _KERNELS[key] = (weakref.ref(compiled, lambda _, key=key: _KERNELS.pop(key, None)),
                     kern)
    if isinstance(kern, Exception):
        raise kern
    return kern


# ----------------------------------------------------------------- work arrays
def work_budget() -> int:
    """``hybrid.simulate.MAX_RUN_STEPS`` now (read at each call, as the reference
    reads it when a batch starts)."""
    return int(sys.modules[__name__.rsplit(".", 2)[0] + ".simulate"].MAX_RUN_STEPS)


def _tableau_rows(tab: Tableau) -> dict:
    """The tableau as the kernel reads it: stage matrix rows as the columns and
    weights of their nonzero entries, in order (as :func:`hybrid.rk._combine` sums
    them); the weights' nonzero columns; the stages with a nonzero error or dense
    weight (as :func:`hybrid.rk._weighted` sums them)."""
    s = tab.stages
    a_idx = np.zeros((s, s), dtype=np.int64)
    a_val = np.zeros((s, s))
    a_len = np.zeros(s, dtype=np.int64)
    for row, entries in enumerate(tab.a):
        items = [(j, w) for j, w in entries.items() if w]
        a_len[row] = len(items)
        for col, (j, w) in enumerate(items):
            a_idx[row, col], a_val[row, col] = j, w
    b_idx = np.flatnonzero(tab.b)
    return {"c": np.asarray(tab.c, float), "a_idx": a_idx, "a_val": a_val,
            "a_len": a_len, "b_idx": b_idx, "b_val": np.asarray(tab.b, float)[b_idx],
            "err_w": np.asarray(tab.error, float),
            "err_idx": np.flatnonzero(np.asarray(tab.error).T.any(axis=1)),
            "dense_w": np.asarray(tab.dense, float),
            "dense_idx": np.flatnonzero(np.asarray(tab.dense).any(axis=1))}


def _layout(kern: NativeKernel, settings: SimulationSettings, horizon: float,
            level: int, tab: Tableau, d: int, m: int, k: int
            ) -> tuple[np.ndarray, np.ndarray]:
    """The work arrays W (floats) and I (integers) of a batch: fixed slots filled,
    regions placed (their offsets in I's ``I_O*`` slots, constants.py)."""
    rows = _tableau_rows(tab)
    s, p, e = tab.stages, tab.dense.shape[1], tab.error.shape[0]
    w_parts: list[tuple[int, np.ndarray | int]] = [
        (C.I_OX, d), (C.I_OR, m), (C.I_OP, k), (C.I_OF, d), (C.I_OY0, d),
        (C.I_OYEND, d), (C.I_OYNEW, d), (C.I_OYSTAGE, d), (C.I_OXS, d),
        (C.I_OZ, d + m), (C.I_OTP, C.N_PROBES), (C.I_OG, C.N_PROBES),
        (C.I_ORATE, C.N_SAMPLES), (C.I_OSLOPE, C.N_SAMPLES), (C.I_OCAND, kern.widest),
        (C.I_OK, s * d), (C.I_OQ, p * d), (C.I_OERR, e * d), (C.I_OXP, C.N_PROBES * d),
        (C.I_OC, rows["c"]), (C.I_OAVAL, rows["a_val"]), (C.I_OBVAL, rows["b_val"]),
        (C.I_OERRW, rows["err_w"]), (C.I_ODENSEW, rows["dense_w"])]
    t = kern.tables
    i_parts: list[tuple[int, object]] = [
        (C.I_OPTR, t["ptr"]), (C.I_OIDX, t["idx"]), (C.I_OSTRICT, t["strict"]),
        (C.I_OPROV, t["provided"]), (C.I_OTARGET, t["target"]),
        (C.I_OEITHER, t["either"]), (C.I_OHASINV, t["invariant"]),
        (C.I_OAIDX, rows["a_idx"]), (C.I_OALEN, rows["a_len"]),
        (C.I_OBIDX, rows["b_idx"]), (C.I_OERRIDX, rows["err_idx"]),
        (C.I_ODENSEIDX, rows["dense_idx"])]
    w_size = C.F_FIXED + sum(v if isinstance(v, int) else np.size(v) for _, v in w_parts)
    i_size = C.I_FIXED + sum(np.size(v) for _, v in i_parts)
    W = np.zeros(w_size)
    I = np.zeros(i_size, dtype=np.int64)
    at = C.F_FIXED
    for slot, v in w_parts:
        I[slot] = at
        size = v if isinstance(v, int) else np.size(v)
        if not isinstance(v, int):
            W[at:at + size] = np.ravel(v)
        at += size
    at = C.I_FIXED
    for slot, v in i_parts:
        I[slot] = at
        size = np.size(v)
        I[at:at + size] = np.ravel(np.asarray(v, dtype=np.int64))
        at += size
    W[C.F_HORIZON], W[C.F_RTOL], W[C.F_ATOL] = horizon, settings.rtol, settings.atol
    W[C.F_EVENT_TOL], W[C.F_MAX_STEP] = settings.event_tol, settings.max_step
    I[C.I_MAX_JUMPS], I[C.I_PER_INSTANT] = settings.max_jumps, \
        settings.max_jumps_per_instant
    I[C.I_RECORD], I[C.I_ERROR_ORDER] = level, tab.error_order
    I[C.I_BUDGET] = work_budget()
    I[C.I_D], I[C.I_M], I[C.I_K] = d, m, k
    I[C.I_STAGES], I[C.I_DENSE_ORDER], I[C.I_N_ERR] = s, p, e
    I[C.I_N_MAIN] = tab.n_main
    I[C.I_NB], I[C.I_NERRIDX] = rows["b_idx"].size, rows["err_idx"].size
    I[C.I_NDENSEIDX] = rows["dense_idx"].size
    for slot, fn in zip((C.I_FN_FLOW, C.I_FN_GUARD, C.I_FN_RATE, C.I_FN_PROVIDED,
                         C.I_FN_RESET, C.I_FN_INVARIANT), kern.functions):
        I[slot] = fn.address
    return W, I


class Records:
    """The growable record arrays of one batch (steps and jumps, flat; columns in
    :mod:`hybrid.native.constants`)."""

    def __init__(self, n: int, d: int, m: int, p: int, level: int):
        self.d, self.m, self.p, self.level = d, m, p, level
        self.step_width = C.SF_Y0 + 2 * d + (d * p if level >= 2 else 0)
        self.jump_width = C.JF_XB + 2 * (d + m)
        self.steps = self._steps(max(MIN_STEPS, n * STEPS_PER_RUN) if level >= 1 else 0)
        self.jumps = self._jumps(max(MIN_JUMPS, n * JUMPS_PER_RUN))

    def _steps(self, cap: int) -> tuple[np.ndarray, np.ndarray]:
        return np.empty((cap, C.SI_SIZE), np.int64), np.empty((cap, self.step_width))

    def _jumps(self, cap: int) -> tuple[np.ndarray, np.ndarray]:
        return np.empty((cap, C.JI_SIZE), np.int64), np.empty((cap, self.jump_width))

    @staticmethod
    def _copy(old, new, used: int):
        for a, b in zip(old, new):
            b[:used] = a[:used]
        return new

    def describe(self, I: np.ndarray) -> None:
        """Write the arrays' capacities and row widths into the kernel's I."""
        I[C.I_STEP_CAP], I[C.I_JUMP_CAP] = len(self.steps[0]), len(self.jumps[0])
        I[C.I_STEP_WIDTH], I[C.I_JUMP_WIDTH] = self.step_width, self.jump_width

    def grow(self, used_steps: int, used_jumps: int) -> None:
        """Double both kinds (the kernel does not say which one was full)."""
        if self.level >= 1:
            self.steps = self._copy(self.steps, self._steps(2 * len(self.steps[0])),
                                    used_steps)
        self.jumps = self._copy(self.jumps, self._jumps(2 * len(self.jumps[0])),
                                used_jumps)


def simulate_native(compiled: CompiledAutomaton, settings: SimulationSettings,
                    horizon: float, record: str, X: np.ndarray, R: np.ndarray,
                    P: np.ndarray, mode0: np.ndarray,
                    seeds: Sequence[int] | None) -> BatchResult:
    """Run a batch with the numba kernel; the result of :func:`hybrid.simulate`.

    Parameters
    ----------
    X (d, n), R (m, n), P (k, n) : arrays
        Initial states, registers and parameters, component-major as in the
        reference.
    mode0 : (n,) int
    seeds : sequence of int or None
        Kept in the result for replay.
    """
    kern = native_kernel(compiled)
    tab = METHODS[settings.method]
    d, n = X.shape
    m, k = R.shape[0], P.shape[0]
    level = C.RECORD_CODES[record]
    W, I = _layout(kern, settings, horizon, level, tab, d, m, k)
    inputs = np.ascontiguousarray(np.concatenate([X, R.reshape(m, n), P.reshape(k, n)]).T)
    modes = np.ascontiguousarray(mode0, dtype=np.int64)
    out_i = np.zeros((n, C.OI_SIZE), np.int64)
    out_f = np.zeros((n, C.OF_X + d + m))
    recs = Records(n, d, m, tab.dense.shape[1], level)
    run_batch = kern.kernel.module.run_batch
    start = 0
    while start < n:
        recs.describe(I)
        start = run_batch(inputs, modes, start, W, I, *recs.steps, *recs.jumps, out_i,
                          out_f)
        if start < n:
            recs.grow(int(I[C.I_N_STEPS]), int(I[C.I_N_JUMPS]))
    return batch_result(compiled, settings, horizon, record, inputs, modes, out_i, out_f,
                        recs, int(I[C.I_N_STEPS]), int(I[C.I_N_JUMPS]), seeds,
                        int(I[C.I_BUDGET]))
