"""The automata behind the helpers' arguments: each path loaded and compiled once, each
automaton object compiled once (:func:`load_automaton`, :func:`compile_cached`).
"""
from __future__ import annotations

__all__ = ["load_automaton", "compile_cached"]

import collections
import functools
import hashlib
import os
from typing import Any, Mapping

from hybrid import CompiledAutomaton, HybridAutomaton, Trace, compile_automaton, load

from .tuning import CACHE_SIZE
from .values import Run


class _Context:
    """An automaton, its compiled form (lazily) and the file it comes from."""

    def __init__(self, automaton: HybridAutomaton, path: str | None,
                 compiled: CompiledAutomaton | None = None):
        self.automaton = automaton
        self.path = path
        self._compiled = compiled
        self.cache: dict = {}

    @property
    def compiled(self) -> CompiledAutomaton:
        if self._compiled is None:
            self._compiled = compile_automaton(self.automaton)
            _remember(self._compiled, self)     # the same context from the compiled
        return self._compiled


@functools.lru_cache(maxsize=CACHE_SIZE)
def _file_context(real: str, digest: str, overrides: tuple, shown: str) -> _Context:
    a = load(shown, overrides=dict(overrides) or None)
    return _Context(a, shown)


_OBJECTS: "collections.OrderedDict[int, tuple[Any, _Context]]" = collections.OrderedDict()


def _remember(obj, ctx: _Context) -> None:
    _OBJECTS[id(obj)] = (obj, ctx)
    while len(_OBJECTS) > CACHE_SIZE:
        _OBJECTS.popitem(last=False)


def _digest(path: str) -> str:
    try:
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    except OSError:
        return ""          # load() raises the ModelError naming the file


def _source_path(a: HybridAutomaton) -> str | None:
    return a.source if a.source and os.path.isfile(a.source) else None


def _context(x, overrides: Mapping[str, float] | None = None) -> _Context:
    """The cached context of a path, a HybridAutomaton or a CompiledAutomaton."""
    if isinstance(x, _Context):
        return x
    if isinstance(x, (Run,)):
        return _context(x.compiled)
    if isinstance(x, (str, os.PathLike)):
        shown = os.fspath(x)
        key = tuple(sorted((str(k), float(v)) for k, v in (overrides or {}).items()))
        return _file_context(os.path.realpath(shown), _digest(shown), key, shown)
    if overrides:
        raise TypeError("overrides are only accepted with a path; use "
                        "automaton.with_parameters(...) for an automaton object")
    if isinstance(x, (HybridAutomaton, CompiledAutomaton)):
        hit = _OBJECTS.get(id(x))
        if hit is not None and hit[0] is x:
            _OBJECTS.move_to_end(id(x))
            return hit[1]
        if isinstance(x, CompiledAutomaton):
            ctx = _Context(x.automaton, _source_path(x.automaton), x)
        else:
            ctx = _Context(x, _source_path(x))
        _remember(x, ctx)
        return ctx
    raise TypeError(f"expected a path, a HybridAutomaton or a CompiledAutomaton, got "
                    f"{type(x).__name__}")


def load_automaton(automaton, overrides: Mapping[str, float] | None = None
                   ) -> HybridAutomaton:
    """The :class:`hybrid.HybridAutomaton` of a path (loaded once per file content and
    overrides), of a compiled automaton, or the automaton itself."""
    return _context(automaton, overrides).automaton


def compile_cached(automaton, overrides: Mapping[str, float] | None = None
                   ) -> CompiledAutomaton:
    """The :class:`hybrid.CompiledAutomaton` of a path or automaton, compiled once."""
    return _context(automaton, overrides).compiled


def _run_parts(run, automaton=None):
    """(trace, context, horizon) of a Run or of a Trace with its automaton."""
    if isinstance(run, Run):
        ctx = _context(run.compiled)
        if ctx.path is None and run.source:
            ctx.path = run.source
        return run.trace, ctx, run.horizon
    if isinstance(run, Trace):
        if automaton is None:
            raise TypeError("a Trace needs its automaton: pass automaton=PATH (or a "
                            "HybridAutomaton / CompiledAutomaton), or use a Run from "
                            "verify.testing.runs")
        ctx = _context(automaton)
        a = ctx.automaton
        horizon = a.simulation.horizon
        if run.status.value == "horizon" or run.t_final > horizon:
            horizon = run.t_final
        return run, ctx, float(horizon)
    raise TypeError(f"expected a verify.testing.Run or a hybrid.Trace, got "
                    f"{type(run).__name__}")
