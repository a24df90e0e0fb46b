"""The compiled (numba) simulation backend.

:func:`hybrid.simulate.simulate` runs a batch here when ``backend`` (the argument,
else the file's ``simulation.backend``, else ``$HYBRID_VERIFY_BACKEND``) is
``"numba"``, or ``"auto"`` (the default) and :func:`choose_backend` finds it pays:
numba installed, no feature the kernel lacks (:func:`decline_reason`), and a
campaign-size batch or a kernel this process has loaded.  The results are the numpy
reference's (docs/FORMAT.md, "Simulation semantics"): the same statuses, messages,
jumps and records, bit for bit where the calibration matched numpy's elementary
functions; ``BatchResult.backend`` is ``"numba"``.

Parts: :mod:`~hybrid.native.codegen` (sympy -> the automaton's scalar dispatchers),
:mod:`~hybrid.native.parity` (numpy's elementary functions, calibrated),
:mod:`~hybrid.native.scalar`, :mod:`~hybrid.native.numerics` and
:mod:`~hybrid.native.kernel` (the per-run loop), :mod:`~hybrid.native.ffi`
(pointers and calls by address), :mod:`~hybrid.native.constants` (the reference's
constants, the work arrays' layout), :mod:`~hybrid.native.cache` (generated
modules, cached on disk by content), :mod:`~hybrid.native.backend` (arrays in) and
:mod:`~hybrid.native.results` (:class:`~hybrid.trace.BatchResult` out).
"""
from __future__ import annotations

__all__ = ["BACKENDS", "BACKEND_ENV", "AUTO_MIN_RUNS", "choose_backend", "decline_reason",
           "kernel_loaded", "numba_available", "native_kernel", "simulate_native",
           "warm_up"]

import importlib.util
import os
import time

from ..model import SIMULATION_BACKENDS
from .backend import (decline_reason, kernel_loaded, native_kernel, numba_available,
                      simulate_native)

#: Values of ``simulation.backend`` and of ``simulate(..., backend=...)``.
BACKENDS = SIMULATION_BACKENDS
#: Environment variable choosing the backend where the file says "auto" and the
#: caller nothing (e.g. ``numpy`` on a machine where compiling is unwanted).
BACKEND_ENV = "HYBRID_VERIFY_BACKEND"
#: Under "auto", batches of at least this many runs use numba even when the
#: automaton's kernel must be compiled first (seconds, once per file on a machine:
#: the kernels are cached on disk); smaller ones only when it is loaded already.
AUTO_MIN_RUNS = 100


def choose_backend(compiled, settings, requested: str | None,
                   runs: int | None = None) -> tuple[str, str]:
    """The backend to run and, when it is numpy under "auto", why.

    "auto" runs numba when it is importable, the automaton has no feature the
    kernel lacks (:func:`decline_reason`) and compiling pays: the batch has at
    least :data:`AUTO_MIN_RUNS` runs, or the automaton's kernel is already loaded in
    this process (a small batch of a new automaton is faster in numpy than the
    seconds numba takes to compile it).

    Parameters
    ----------
    compiled : CompiledAutomaton
    settings : SimulationSettings
    requested : {"auto", "numpy", "numba"} or None
        None: ``settings.backend`` (the file's ``simulation.backend``); where that is
        "auto", ``$HYBRID_VERIFY_BACKEND`` when set.
    runs : int, optional
        Runs in the batch (None: as many as pays).

    Returns
    -------
    (backend, note) : ("numba", ""), ("numpy", "") or ("numpy", why)

    Raises
    ------
    ValueError
        For an unknown name, or "numba" when it cannot run (with the reason).
    """
    name = requested if requested is not None else getattr(settings, "backend", "auto")
    if name == "auto" and requested is None:
        name = os.environ.get(BACKEND_ENV) or "auto"
    if name not in BACKENDS:
        raise ValueError(f"backend={name!r}: expected one of {BACKENDS}")
    if name == "numpy":
        return "numpy", ""
    # The choice depends on the batch alone, never on what this process compiled
    # before, so that a report is a function of the file and the command line.
    if name == "auto" and runs is not None and runs < AUTO_MIN_RUNS:
        if importlib.util.find_spec("numba") is None:   # without importing it
            return "numpy", "numba backend declined: numba is not installed"
        return "numpy", (f"numba not used: {runs} run(s) in the batch (auto compiles "
                         f"from {AUTO_MIN_RUNS} runs; backend 'numba' forces it)")
    why = decline_reason(compiled, settings)
    if why is None:
        return "numba", ""
    if name == "numba":
        raise ValueError(f"backend 'numba' cannot simulate {compiled.automaton.name!r}: "
                         f"{why} (use backend 'auto' or 'numpy')")
    return "numpy", f"numba backend declined: {why}"


def warm_up(compiled) -> float:
    """Generate, load and compile the kernel of ``compiled`` now (one tiny run);
    the seconds it took (small when the disk cache is warm)."""
    from ..simulate import simulate

    t0 = time.perf_counter()
    simulate(compiled, n=1, horizon=0.0, record="jumps", backend="numba")
    return time.perf_counter() - t0
