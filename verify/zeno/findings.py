"""What the Zeno check finds: bursts of contracting jumps, chatter, instant loops,
transitions that may fire right after a reset, and the per-run record."""
from __future__ import annotations

import math
from dataclasses import dataclass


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
    terms (name, seconds); resolution : time resolution of the burst's last jumps [s]
    (the larger of the assumed time noise and the time the guard takes to change by a
    few units of floating-point resolution there).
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
    resolution: float = 0.0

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
                "resolution": self.resolution, "error_parts": dict(self.error_parts)}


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
    runs) or the campaign a re-analysed run came from; continuation : when the run
    reached a Zeno point and went on, what the simulator did past it (``t_zeno``,
    ``t_final``, ``jumps`` after the burst, later ``bursts``, ``status``): a numerical
    continuation, not an execution of the automaton.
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
    continuation: dict | None = None
    #: Transitions that jump in the reached burst, most frequent first.
    burst_transitions: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {"seed": self.seed, "status": self.status, "jumps": self.jumps,
                "t_final": self.t_final, "horizon": self.horizon, "kind": self.kind,
                "reason": self.reason, "source": self.source,
                "continuation": self.continuation,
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
