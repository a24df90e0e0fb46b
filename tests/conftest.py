"""Suite-wide settings.

The analyzers' tests run on the reference backend (numpy): where a file says
``simulation.backend: auto`` a campaign would otherwise compile a numba kernel per
automaton (seconds each, cold in CI), which would slow the suite and the timing
bounds some tests assert.  tests/test_native.py tests "auto" and that both backends
give the same results.
"""
import os

os.environ.setdefault("HYBRID_VERIFY_BACKEND", "numpy")
