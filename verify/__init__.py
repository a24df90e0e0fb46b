"""Verification of hybrid automata: Lyapunov proofs, multiple Lyapunov functions
(Monte-Carlo with statistical guarantees), Zeno and chatter, convergence times, and
the report of ``verify check``.  Imports :mod:`hybrid`; never the reverse."""
