"""The paper's robot automata (``sims/robot/*.yaml``), loaded and compiled once.

Only public APIs: :func:`hybrid.load`, :func:`hybrid.compile_automaton`.
"""
from __future__ import annotations

__all__ = ["ROBOT_FILES", "robot_file", "load_robot", "compile_robot", "parameter"]

import functools
from pathlib import Path

import hybrid
import sims.robot

#: The three automata of ``sims/robot`` by short name.
ROBOT_FILES = {
    "three_mode": "three_mode.yaml",        # Fig. 3b, the paper's run (Figs. 8, 9)
    "hard_switching": "hard_switching.yaml",  # Fig. 3a (Figs. 6, 7)
    "circular": "circular.yaml",            # Fig. 3b on a circular reference
}


def robot_file(name: str) -> Path:
    """Path of the robot automaton ``name`` (a key of :data:`ROBOT_FILES`)."""
    try:
        return Path(sims.robot.__file__).parent / ROBOT_FILES[name]
    except KeyError:
        raise ValueError(f"name={name!r}: expected one of {sorted(ROBOT_FILES)}") from None


@functools.lru_cache(maxsize=None)
def load_robot(name: str) -> hybrid.HybridAutomaton:
    """The automaton ``name`` as loaded by :func:`hybrid.load` (cached)."""
    return hybrid.load(robot_file(name))


@functools.lru_cache(maxsize=None)
def compile_robot(name: str) -> hybrid.CompiledAutomaton:
    """The compiled automaton ``name`` (cached)."""
    return hybrid.compile_automaton(load_robot(name))


def parameter(name: str, key: str) -> float:
    """Nominal value of parameter ``key`` of automaton ``name``."""
    return float(load_robot(name).parameter_dict[key])
