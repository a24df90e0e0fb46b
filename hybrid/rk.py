"""The batch embedded Runge-Kutta step with dense output, for any :class:`Tableau`.

Arrays are component-major: a batch of n states is shape (d, n).  Each trajectory of
the batch has its own time and step size; the step function returns new values and
changes nothing.  The methods (Dormand-Prince 5(4) and 8(5,3)) are in
:mod:`hybrid.tableaus`.

Every sum over stages is written as elementwise operations in a fixed order, never as
a BLAS product: BLAS rounds differently for different batch sizes, and a batch of n
runs must give exactly the results of n single runs.

References: Hairer, Norsett, Wanner, *Solving ODEs I*, II.4-II.6 and II.10.
"""
from __future__ import annotations

__all__ = ["StepResult", "rk_step", "error_norm", "step_factor", "initial_step",
           "dense_state", "dense_rate", "SAFETY", "MIN_FACTOR", "MAX_FACTOR"]

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .tableaus import Tableau

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
#: Weight of DOP853's 3rd-order estimate in its combined error norm (Hairer's code).
DOP853_LOW_WEIGHT = 0.01

Rhs = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class StepResult:
    """One attempted step of every trajectory of a batch.

    y_new, f_new : (d, n); error : (r, d, n) the tableau's error estimates times h;
    Q : (p, d, n) dense-output coefficients, so that
    ``y(t + theta*h) = y + h * sum_j Q[j] * theta**(j+1)`` (:func:`dense_state`).
    """

    y_new: np.ndarray
    f_new: np.ndarray
    error: np.ndarray
    Q: np.ndarray


def _combine(weights: dict[int, float] | np.ndarray, K: np.ndarray) -> np.ndarray:
    """sum_j weights[j] * K[j] over the nonzero weights, in stage order; (d, n)."""
    items = weights.items() if isinstance(weights, dict) else enumerate(weights)
    acc = None
    for j, w in items:
        if w:
            acc = w * K[j] if acc is None else acc + w * K[j]
    return np.zeros(K.shape[1:]) if acc is None else acc


def _weighted(W: np.ndarray, K: np.ndarray) -> np.ndarray:
    """sum_s W[s, :] K[s] for all columns of W at once: (s, r) x (s, d, n) -> (r, d, n).

    One broadcast operation per stage (instead of one per stage and column), each
    element still summed over s in stage order.
    """
    acc = None
    for s in np.flatnonzero(W.any(axis=1)):
        term = W[s][:, None, None] * K[s]
        acc = term if acc is None else acc + term
    return acc


def rk_step(tableau: Tableau, rhs: Rhs, t: np.ndarray, y: np.ndarray, f: np.ndarray,
            h: np.ndarray) -> StepResult:
    """Attempt one step of size ``h`` (n,) from ``(t, y)`` (d, n); ``f`` = ``rhs(t, y)``.

    Evaluates every stage of the tableau, the dense-output stages included.
    """
    c, a, m = tableau.c, tableau.a, tableau.n_main
    K = np.empty((tableau.stages,) + y.shape)
    K[0] = f
    y_new = None
    for s in range(1, tableau.stages):
        if s == m:
            y_new = y + h * _combine(tableau.b, K)
            K[s] = rhs(t + h, y_new)
        else:
            K[s] = rhs(t + c[s] * h, y + h * _combine(a[s], K))
    error = h * _weighted(tableau.error.T, K[:m + 1])
    return StepResult(y_new, K[m], error, _weighted(tableau.dense, K))


def error_norm(tableau: Tableau, error: np.ndarray, y: np.ndarray, y_new: np.ndarray,
               rtol: float, atol: float) -> np.ndarray:
    """Scaled norm of the error estimates per trajectory, shape (n,); inf where not
    finite.  One estimate: RMS norm; two (DOP853): Hairer's combination
    ||e5||^2 / sqrt((||e5||^2 + 0.01 ||e3||^2) d)."""
    d, n = y.shape
    if d == 0:
        return np.zeros(n)
    scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
    sq = np.sum((error / scale) ** 2, axis=1)                            # (r, n)
    if error.shape[0] == 1:
        norm = np.sqrt(sq[0] / d)
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            norm = sq[0] / np.sqrt((sq[0] + DOP853_LOW_WEIGHT * sq[1]) * d)
        norm = np.where((sq[0] == 0) & (sq[1] == 0), 0.0, norm)
    bad = ~np.isfinite(norm) | ~np.all(np.isfinite(y_new), axis=0)
    return np.where(bad, np.inf, norm)


def step_factor(norm: np.ndarray, error_order: int) -> np.ndarray:
    """Multiplier of the step size from the error norm (n,)."""
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        factor = SAFETY * norm ** (-1 / (error_order + 1))
    factor = np.where(norm == 0, MAX_FACTOR, factor)
    factor = np.where(np.isfinite(norm), factor, MIN_FACTOR)
    return np.clip(factor, MIN_FACTOR, MAX_FACTOR)


def initial_step(rhs: Rhs, t: np.ndarray, y: np.ndarray, f: np.ndarray,
                 rtol: float, atol: float, limit: np.ndarray, error_order: int
                 ) -> np.ndarray:
    """Hairer's starting step size per trajectory (n,), at most ``limit`` (n,)."""
    n = y.shape[1]
    if y.shape[0] == 0:
        return np.minimum(limit, 1.0) if n else limit
    scale = atol + np.abs(y) * rtol
    d0 = np.sqrt(np.mean((y / scale) ** 2, axis=0))
    d1 = np.sqrt(np.mean((f / scale) ** 2, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / d1)
    h0 = np.minimum(h0, limit)
    f1 = rhs(t + h0, y + h0 * f)
    with np.errstate(divide="ignore", invalid="ignore"):
        d2 = np.sqrt(np.mean(((f1 - f) / scale) ** 2, axis=0)) / h0
        dmax = np.maximum(d1, d2)
        h1 = np.where(dmax <= 1e-15, np.maximum(1e-6, h0 * 1e-3),
                      (0.01 / dmax) ** (1 / (error_order + 1)))
    h = np.minimum(np.minimum(100 * h0, h1), limit)
    return np.where(np.isfinite(h) & (h > 0), h, np.minimum(limit, 1e-6))


def dense_state(y: np.ndarray, Q: np.ndarray, h: np.ndarray, theta: np.ndarray
                ) -> np.ndarray:
    """State on the dense output at fractions ``theta`` of the step.

    y : (d, n); Q : (p, d, n); h : (n,); theta : (n,) -> (d, n), or (s, n) -> (s, d, n).
    """
    th = theta if theta.ndim == 1 else theta[:, None, :]
    poly = Q[-1]
    for j in range(Q.shape[0] - 2, -1, -1):
        poly = poly * th + Q[j]
    return y + h * th * poly


def dense_rate(Q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Time derivative of the dense output at ``theta`` (n,), shape (d, n)."""
    p = Q.shape[0]
    poly = p * Q[-1]
    for j in range(p - 2, -1, -1):
        poly = poly * theta + (j + 1) * Q[j]
    return poly
