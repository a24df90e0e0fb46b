"""Tuning constants of the Lyapunov analyzer (budgets, limits, precisions)."""
from __future__ import annotations

__all__ = ['DEFAULT_HALF_WIDTH', 'DEFAULT_SECONDS', 'DEFAULT_MAX_BOXES', 'DEFAULT_SAMPLES', 'LOCAL_SEARCHES', 'INVERSE_SAMPLES', 'INVERSE_SIMPLIFY_MAX_OPS', 'LOCAL_ITERATIONS', 'CERTAIN_DPS', 'CERTAIN_RTOL', 'CONFIRM_DPS', 'LASALLE_SECONDS', 'BATCH', 'LOCAL_RADII', 'MAX_PIECES', 'FU_MAX_OPS', 'FU_MAX_TRIG', 'FU_MAX_ARG_OPS', 'NORMAL_FORM_MAX_OPS', 'DISPLAY_MAX_OPS', 'EXPAND_MAX_OPS', 'SUMMARY_VDOT_CHARS', 'EXACT_PARAMETER_MAX_OPS', 'MAX_TREE_NODES', 'MAX_DEGREE', 'WRAP_MARGIN', 'METHODS', 'SYNTHESIZE', 'SWITCHED', 'T']


from hybrid.model import symbol


#: Half width of the default domain box around the equilibrium (per variable).
DEFAULT_HALF_WIDTH = 1.0


#: Time budget per mode (seconds) of the provers: a safety stop.  The work budgets
#: (boxes, samples, iterations) normally end a search first, so that verdicts do not
#: depend on the machine's speed or load.
DEFAULT_SECONDS = 10.0


#: Largest number of boxes one branch-and-bound examines.
DEFAULT_MAX_BOXES = 20_000


#: Sample points of the falsification search.
DEFAULT_SAMPLES = 2000


#: Local optimisations started from the best samples.
LOCAL_SEARCHES = 6


#: States sampled to check an error-coordinate inverse.
INVERSE_SAMPLES = 16


#: Largest psi(phi(x)) - x (nodes) handed to sympy's simplify.
INVERSE_SIMPLIFY_MAX_OPS = 300


#: Steps of the local pattern search from each of those samples.
LOCAL_ITERATIONS = 60


#: Digits of the mpmath precision ladder that makes a value's sign certain.
CERTAIN_DPS = (30, 60, 120, 240, 480, 960, 1920)


#: Relative agreement of two consecutive precisions for a value to be certain.
CERTAIN_RTOL = 1e-12


#: Digits of the mpmath re-evaluation of a counterexample.
CONFIRM_DPS = 50


#: Seconds LaSalle's refinement may take after the provers' budget.
LASALLE_SECONDS = 2.0


#: Boxes evaluated per vectorised branch-and-bound step.
BATCH = 2048


#: Relative sizes tried for the box around the equilibrium closed by the Hessian.
LOCAL_RADII = (0.5, 0.25, 0.1, 0.03, 0.01, 3e-3, 1e-3, 1e-4)


#: Most combinations of zero conditions examined by the sign analysis / LaSalle.
MAX_PIECES = 256


#: Largest expression (sympy count_ops) handed to sympy's trigonometric simplifier.
FU_MAX_OPS = 80


#: Most trigonometric function applications in an expression handed to it.
FU_MAX_TRIG = 8


#: Largest argument (count_ops) of those trigonometric functions.
FU_MAX_ARG_OPS = 3


#: Largest expression put into rational normal form (nodes).
NORMAL_FORM_MAX_OPS = 4000


#: Largest V-dot (nodes) also simplified with parameter names for display.
DISPLAY_MAX_OPS = 400


#: Largest expression expanded as a candidate simplification (nodes).
EXPAND_MAX_OPS = 1500


#: Longest V-dot shown in the one-line summary (the JSON has it whole).
SUMMARY_VDOT_CHARS = 120


#: Largest parameter expression (nodes) kept exact (larger ones: their float's decimal).
EXACT_PARAMETER_MAX_OPS = 40


#: Largest V or flow component (nodes as a tree, lets expanded) the analyzer takes on.
MAX_TREE_NODES = 20_000


#: Largest polynomial degree of V or a flow component the analyzer takes on.
MAX_DEGREE = 400


#: Relative margin (in half-turns) by which a wrap argument must stay off its jumps
#: for wrap to count as smooth on a box.
WRAP_MARGIN = 1e-9


#: The methods, in the order they are tried.
METHODS = ("sign", "quadratic", "falsify", "sos", "interval")


SYNTHESIZE = ("off", "auto", "quadratic", "sos")


SWITCHED = ("none", "common", "multiple")


T = symbol("t")
#: Relative agreement of phi(x) with the error coordinates of a point for the state x
#: rebuilt from it to count as that point's state.
REALIZE_TOL = 1e-9
