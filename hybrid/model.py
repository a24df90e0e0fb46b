"""The hybrid automaton as frozen data: what a file *means*, symbolically.

Everything here is sympy; nothing is numeric except parameter values.  The loader
(:mod:`hybrid.loader`) builds these objects from YAML, :mod:`hybrid.compile` turns them
into vectorised numpy functions, and the analyzers of :mod:`verify` read them.

Every name of a file (state variable, register, parameter, let, ``t``) is the sympy
symbol ``symbol(name)``: real, no other assumptions, so the same name always gives the
same symbol.
"""
from __future__ import annotations

__all__ = [
    "symbol", "TIME", "Guard", "NEVER", "Switching", "Mode", "Transition",
    "Distribution", "Scenario",
    "Initial", "Circle", "PlotSpec", "SimulationSettings", "SIMULATION_BACKENDS",
    "HybridAutomaton",
]

from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Mapping

import sympy

from .errors import ModelError, SourceSpan


def symbol(name: str) -> sympy.Symbol:
    """The sympy symbol that stands for ``name`` everywhere in the toolkit."""
    return sympy.Symbol(name, real=True)


TIME = symbol("t")


@dataclass(frozen=True)
class Guard:
    """A ``when`` condition ``lhs OP rhs`` normalised to one function.

    The condition holds iff ``function <= 0`` (``function < 0`` when ``strict``).  A
    transition fires when ``function`` crosses zero from positive to non-positive
    along a flow, or when the condition holds on entry into the mode.  For ``<``/``<=``
    ``function = lhs - rhs`` (a downward crossing of lhs - rhs); for ``>``/``>=``
    ``function = rhs - lhs`` (an upward crossing of lhs - rhs).

    ``either`` (``lhs == rhs``): the surface ``function = 0`` crossed in either
    direction.  Such a guard has no side where it "holds": it fires only when
    ``function`` changes sign along a flow (or reaches zero from either side), never
    on entry into a mode, and ``strict`` is False.
    """

    function: sympy.Expr
    strict: bool
    text: str = ""
    either: bool = False


#: The guard of a switching transition: the function 1, which never crosses zero and
#: never holds, so the guard-crossing machinery (and every analyzer that reads guards)
#: sees such a transition as one that never fires deterministically.
NEVER = Guard(sympy.S.One, False, "")


@dataclass(frozen=True)
class Switching:
    """When a switching (nondeterministic) transition may fire: at random instants.

    ``rate`` [1/s] and ``dwell`` [s] are expressions of numbers and parameters.  Once
    its source mode has been active for ``dwell`` seconds (since the run entered it,
    by any jump or at t = 0), the transition rings at the events of a Poisson process
    of rate ``rate`` (exponential waiting times of mean 1/rate); at a ring it fires
    if its ``provided`` holds, else it waits for the next ring.  Each switching
    transition has its own clock, so among several of one mode the next to fire is
    transition k with probability rate_k / sum of the rates (uniform for equal rates).
    Verification treats the transition as firing at *any* instant after ``dwell``.
    """

    rate: sympy.Expr
    dwell: sympy.Expr = sympy.S.Zero
    text: str = ""


@dataclass(frozen=True)
class Mode:
    """One discrete mode.

    ``flow`` lists dx/dt in the order of ``HybridAutomaton.state``; ``invariant`` is a
    sympy boolean (relationals joined by And/Or/Not) or None; ``lyapunov`` is the
    candidate V_q or None.  Expressions may contain let symbols (see
    :meth:`HybridAutomaton.expand`).
    """

    name: str
    flow: tuple[sympy.Expr, ...]
    invariant: sympy.Basic | None = None
    lyapunov: sympy.Expr | None = None


@dataclass(frozen=True)
class Transition:
    """A discrete jump ``source -> target``.

    ``reset`` maps state variables and registers to expressions of the state, the
    registers, the parameters, the lets and ``t`` *before* the jump (all assigned
    simultaneously); unlisted variables keep their values.

    A deterministic transition fires when its ``guard`` is crossed (``switching`` is
    None).  A switching transition (``switching`` given) fires at random instants
    after a dwell time (:class:`Switching`); its ``guard`` is :data:`NEVER`.
    """

    name: str
    source: str
    target: str
    guard: Guard
    provided: sympy.Basic | None = None
    reset: tuple[tuple[str, sympy.Expr], ...] = ()
    switching: Switching | None = None

    @property
    def nondeterministic(self) -> bool:
        """Whether the transition fires at random instants (``switching:``), not at a
        guard crossing."""
        return self.switching is not None


@dataclass(frozen=True)
class Distribution:
    """A scenario distribution: ``uniform(a, b)``, ``normal(mu, sigma)``,
    ``choice(a, b, ...)``, or ``fixed(a)`` for a plain expression.

    ``args`` are sympy expressions of the parameters (nominal values).
    """

    kind: str
    args: tuple[sympy.Expr, ...]
    text: str = ""


@dataclass(frozen=True)
class Scenario:
    """What is random in a run: distributions of initial states and parameters, and
    whether the automaton has switching transitions (``switching``: each run then
    also draws its switching signal from its seed, see :mod:`hybrid.simulate`)."""

    state: tuple[tuple[str, Distribution], ...] = ()
    parameters: tuple[tuple[str, Distribution], ...] = ()
    switching: bool = False

    @property
    def empty(self) -> bool:
        """Whether every run of a campaign would be the same run (nothing random)."""
        return not (self.state or self.parameters or self.switching)


@dataclass(frozen=True)
class Initial:
    """The initial mode, state (in state order) and registers (in register order)."""

    mode: str
    state: tuple[sympy.Expr, ...]
    registers: tuple[sympy.Expr, ...] = ()


@dataclass(frozen=True)
class Circle:
    """A circle to draw on the x-y plot (obstacles, influence circles)."""

    x: sympy.Expr
    y: sympy.Expr
    r: sympy.Expr
    label: str = ""


@dataclass(frozen=True)
class PlotSpec:
    """Optional ``plot:`` section: which state variables are the x-y position, and
    circles and parametric curves to draw."""

    xy: tuple[str, str] | None = None
    circles: tuple[Circle, ...] = ()
    #: Panels: ((y label or None, names), ...); None: one panel per state variable.
    groups: tuple[tuple[str | None, tuple[str, ...]], ...] | None = None
    #: Names (or "lyapunov") drawn on a log scale; None: chosen from the data.
    log: tuple[str, ...] | None = None


#: Values of ``simulation.backend``: the compiled kernel when it can run, the numpy
#: reference, the compiled kernel or an error (:mod:`hybrid.native`).
SIMULATION_BACKENDS = ("auto", "numpy", "numba")


@dataclass(frozen=True)
class SimulationSettings:
    """Optional ``simulation:`` section (all have defaults; see docs/FORMAT.md).

    Times in seconds of the automaton's clock.
    """

    horizon: float = 10.0
    rtol: float = 1e-8
    atol: float = 1e-10
    event_tol: float = 1e-10
    max_step: float = float("inf")
    max_jumps: int = 10_000
    max_jumps_per_instant: int = 100
    #: Runge-Kutta pair, a name of :data:`hybrid.tableaus.METHODS`: "dopri5"
    #: (Dormand-Prince 5(4)) or "dop853" (Dormand-Prince 8(5,3), fewer steps at tight
    #: tolerances).
    method: str = "dopri5"
    #: Simulation backend, a name of :data:`SIMULATION_BACKENDS`: "auto" (the
    #: compiled numba kernel when installed and the automaton is supported, else
    #: numpy), "numpy" (the reference) or "numba" (an error when it cannot run).
    backend: str = "auto"


@dataclass(frozen=True)
class HybridAutomaton:
    """A hybrid automaton as loaded from a file.

    ``parameters`` keeps each parameter's expression (numbers or expressions of earlier
    parameters, in file order) and ``parameter_values`` their resolved values, so that
    overriding a parameter (``--set``) also changes the ones derived from it.
    """

    name: str
    state: tuple[str, ...]
    modes: tuple[Mode, ...]
    transitions: tuple[Transition, ...]
    initial: Initial
    description: str = ""
    parameters: tuple[tuple[str, sympy.Expr], ...] = ()
    parameter_values: tuple[float, ...] = ()
    registers: tuple[str, ...] = ()
    register_defaults: tuple[float, ...] = ()
    lets: tuple[tuple[str, sympy.Expr], ...] = ()
    scenario: Scenario = Scenario()
    checks: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    plot: PlotSpec = PlotSpec()
    simulation: SimulationSettings = SimulationSettings()
    source: str = "<string>"
    spans: Mapping[str, SourceSpan] = field(default_factory=lambda: MappingProxyType({}))

    # ----------------------------------------------------------------- look-ups
    @property
    def mode_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modes)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.parameters)

    def mode_index(self, name: str) -> int:
        """Index of mode ``name`` in ``modes``; ModelError if there is none."""
        for k, m in enumerate(self.modes):
            if m.name == name:
                return k
        raise ModelError(f"no mode named {name!r}; modes are {list(self.mode_names)}",
                         self.span("modes"), "mode")

    def mode(self, name: str) -> Mode:
        return self.modes[self.mode_index(name)]

    def transitions_from(self, mode: str) -> tuple[int, ...]:
        """Indices (in listing order, which is priority order) of the transitions
        leaving ``mode`` (deterministic and switching ones)."""
        return tuple(k for k, tr in enumerate(self.transitions) if tr.source == mode)

    @property
    def switching_transitions(self) -> tuple[int, ...]:
        """Indices of the switching (nondeterministic) transitions, in listing order."""
        return tuple(k for k, tr in enumerate(self.transitions) if tr.nondeterministic)

    def span(self, path: str) -> SourceSpan:
        """Where field ``path`` (e.g. ``"checks.mlf.samples"``) is in the file; the
        nearest enclosing field's place when that one was not recorded."""
        while path:
            if path in self.spans:
                return self.spans[path]
            path = path.rpartition(".")[0]
        return SourceSpan(self.source)

    @property
    def parameter_dict(self) -> dict[str, float]:
        return dict(zip(self.parameter_names, self.parameter_values))

    @property
    def symbols(self) -> dict[str, sympy.Symbol]:
        """Every name usable in an expression of this automaton, to its symbol."""
        names = (*self.state, *self.registers, *self.parameter_names,
                 *(n for n, _ in self.lets), "t")
        return {n: symbol(n) for n in names}

    # ----------------------------------------------------------------- algebra
    def expand(self, expr: sympy.Basic) -> sympy.Basic:
        """``expr`` with every let replaced by its definition (recursively)."""
        return expr.xreplace(self.expanded_lets())

    def expanded_lets(self) -> dict[sympy.Symbol, sympy.Basic]:
        """Each let symbol to its definition with earlier lets expanded."""
        # Lets are acyclic and ordered: expanding each in file order with the ones
        # before it leaves no let symbol behind.  xreplace is structural (and much
        # faster than subs), which is all a definition needs.
        done: dict[sympy.Symbol, sympy.Basic] = {}
        for name, definition in self.lets:
            done[symbol(name)] = definition.xreplace(done)
        return done

    def substitute_parameters(self, expr: sympy.Basic) -> sympy.Basic:
        """``expr`` with every parameter replaced by its numeric value."""
        return expr.subs({symbol(n): sympy.Float(v) if not float(v).is_integer()
                          else sympy.Integer(int(v))
                          for n, v in zip(self.parameter_names, self.parameter_values)})

    def with_parameters(self, overrides: Mapping[str, float]) -> "HybridAutomaton":
        """A copy with some parameters set to numbers; derived parameters follow.

        Raises ModelError naming an unknown parameter (with a suggestion).
        """
        known = set(self.parameter_names)
        for name in overrides:
            if name not in known:
                from difflib import get_close_matches
                hint = get_close_matches(name, known, n=1)
                tip = f"; did you mean {hint[0]!r}?" if hint else ""
                raise ModelError(f"no parameter named {name!r}{tip} "
                                 f"(parameters: {sorted(known)})", SourceSpan(self.source),
                                 "--set")
        exprs = tuple((n, sympy.Float(float(overrides[n])) if n in overrides else e)
                      for n, e in self.parameters)
        return replace(self, parameters=exprs,
                       parameter_values=resolve_parameters(exprs))


def resolve_parameters(parameters: tuple[tuple[str, sympy.Expr], ...]) -> tuple[float, ...]:
    """Numeric values of parameters given in order, each an expression of earlier ones.

    Parameters
    ----------
    parameters : tuple of (name, sympy.Expr)

    Returns
    -------
    tuple of float, same order.
    """
    values: dict[sympy.Symbol, sympy.Float] = {}
    out = []
    for name, expr in parameters:
        value = float(sympy.N(expr.subs(values)))
        values[symbol(name)] = sympy.Float(value)
        out.append(value)
    return tuple(out)
