"""Placeholder: simulates the initial run and reports its status (replaced by the
analyzers' report)."""
from __future__ import annotations

import sys

from hybrid import load, simulate


def main(args) -> int:
    automaton = load(args.file)
    trace = simulate(automaton).trace(0)
    print(f"{automaton.name}: {trace.status.value}, {trace.n_jumps} jumps")
    return 0 if trace.status.value == "horizon" else 1
