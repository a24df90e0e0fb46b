"""What the strategies draw: :class:`NamedValues`, :class:`ScenarioValues` and the
simulated :class:`Run`.
"""
from __future__ import annotations

__all__ = ["NamedValues", "ScenarioValues", "Run"]

from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from hybrid import CompiledAutomaton, HybridAutomaton, Trace, simulate


class NamedValues(Mapping[str, float]):
    """A read-only mapping name -> value, in a fixed order.

    numpy sees it as the row ``[[v1, v2, ...]]`` (shape (1, n)), so a
    :class:`ScenarioValues`' ``state`` can be passed as ``initial_state`` of
    :func:`hybrid.simulate` directly.
    """

    __slots__ = ("_items",)

    def __init__(self, items: Mapping[str, float] | Sequence[tuple[str, float]] = ()):
        pairs = items.items() if isinstance(items, Mapping) else items
        object.__setattr__(self, "_items", tuple((str(k), float(v)) for k, v in pairs))

    def __setattr__(self, name, value):  # pragma: no cover - read-only
        raise AttributeError("NamedValues is read-only")

    def __getitem__(self, key: str) -> float:
        for k, v in self._items:
            if k == key:
                return v
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return (k for k, _ in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(self._items)

    def __eq__(self, other) -> bool:
        if isinstance(other, Mapping):
            return dict(self._items) == dict(other)
        return NotImplemented

    def __array__(self, dtype=None, copy=None):
        return np.array([[v for _, v in self._items]], dtype=dtype or float)

    def __repr__(self) -> str:
        return "{" + ", ".join(f"{k!r}: {_num(v)}" for k, v in self._items) + "}"

    def __reduce__(self):
        return (NamedValues, (self._items,))


def _num(v: float) -> str:
    """A float as short as it round-trips (1.0 -> 1.0, 0.1 -> 0.1)."""
    return repr(float(v))


@dataclass(frozen=True)
class ScenarioValues:
    """One drawn scenario: the initial state and the drawn parameters.

    state : every state variable (state order), the file's initial state with the
        scenario's draws; as an array it is the (1, d) row ``simulate`` expects.
    parameters : the parameters drawn from the scenario (others keep the file's
        values, derived ones follow).
    seed : the run seed the values were drawn with (:func:`seeded_scenarios`), or
        None for values drawn by hypothesis (:func:`scenarios`).

    ``hybrid.simulate(c, initial_state=s.state, parameters=s.parameters)`` simulates
    it; so does :meth:`simulate`.
    """

    state: NamedValues
    parameters: NamedValues
    seed: int | None = None

    def simulate_kwargs(self) -> dict:
        """Keyword arguments of :func:`hybrid.simulate` for this one run."""
        kw: dict[str, Any] = {"initial_state": np.asarray(self.state),
                              "parameters": {k: np.array([v])
                                             for k, v in self.parameters.items()}}
        if self.seed is not None:
            kw["seeds"] = [self.seed]
        return kw

    def simulate(self, automaton, **options):
        """Simulate this scenario (``options`` as :func:`hybrid.simulate`);
        returns the :class:`hybrid.BatchResult` of one run."""
        from .cache import _context   # not at the top: .cache imports Run from here
        ctx = _context(automaton)
        return simulate(ctx.compiled, **self.simulate_kwargs(), **options)

    def __repr__(self) -> str:
        seed = f", seed={self.seed}" if self.seed is not None else ""
        return f"ScenarioValues(state={self.state!r}, parameters={self.parameters!r}{seed})"

    def _repr_pretty_(self, p, cycle) -> None:   # hypothesis' falsifying examples
        p.text(repr(self))


@dataclass(frozen=True)
class Run:
    """A simulated run drawn by :func:`runs`: the trace, what produced it, and where
    it comes from (for replay commands).  Attributes of the trace (``segments``,
    ``jumps``, ``status``, ``t_final``, ``mode_final``, ``x_final`` ...) are
    available on the run itself.
    """

    trace: Trace
    scenario: ScenarioValues
    horizon: float
    compiled: CompiledAutomaton = field(repr=False, compare=False)
    source: str | None = None

    @property
    def automaton(self) -> HybridAutomaton:
        return self.compiled.automaton

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("trace", "scenario", "compiled"):
            raise AttributeError(name)
        return getattr(self.trace, name)

    def replay(self) -> list[str]:
        """Commands (or a Python call) that replay this run."""
        from .replay import replay_commands   # not at the top: .replay imports Run
        return replay_commands(self)

    def __repr__(self) -> str:
        return (f"Run({self.scenario!r}, horizon={_num(self.horizon)}, "
                f"status={self.trace.status.value}, t_final={self.trace.t_final:.6g}, "
                f"jumps={self.trace.n_jumps})")

    def _repr_pretty_(self, p, cycle) -> None:   # hypothesis' falsifying examples
        p.text(repr(self))
