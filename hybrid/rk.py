"""The batch Dormand-Prince 5(4) step with dense output.

Arrays are component-major: a batch of n states is shape (d, n).  Each trajectory of
the batch has its own time and step size; the step function returns new values and
changes nothing.

References: Hairer, Norsett, Wanner, *Solving ODEs I*, II.4-II.6; coefficients and the
4th-order dense output as in scipy.integrate.RK45.
"""
from __future__ import annotations

__all__ = ["C", "A", "B", "E", "P", "ORDER", "StepResult", "dopri_step", "error_norm",
           "step_factor", "initial_step", "dense_state", "dense_rate"]

from dataclasses import dataclass
from typing import Callable

import numpy as np

ORDER = 4  # order of the embedded error estimate
C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]])
B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0

Rhs = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class StepResult:
    """One attempted step of every trajectory of a batch.

    y_new, f_new, error : (d, n); Q : (d, n, 4) dense-output coefficients, so that
    ``y(t + theta*h) = y + h * Q @ [theta, theta**2, theta**3, theta**4]``.
    """

    y_new: np.ndarray
    f_new: np.ndarray
    error: np.ndarray
    Q: np.ndarray


def dopri_step(rhs: Rhs, t: np.ndarray, y: np.ndarray, f: np.ndarray,
               h: np.ndarray) -> StepResult:
    """Attempt one Dormand-Prince step of size ``h`` (n,) from ``(t, y)``; ``f`` is
    ``rhs(t, y)`` (first same as last)."""
    K = np.empty((7,) + y.shape)
    K[0] = f
    for s in range(1, 6):
        dy = A[s, 0] * K[0]
        for j in range(1, s):
            if A[s, j]:
                dy = dy + A[s, j] * K[j]
        K[s] = rhs(t + C[s] * h, y + h * dy)
    incr = B[0] * K[0]
    for j in range(2, 6):
        incr = incr + B[j] * K[j]
    y_new = y + h * incr
    K[6] = rhs(t + h, y_new)
    err = E[0] * K[0]
    for j in range(2, 7):
        err = err + E[j] * K[j]
    return StepResult(y_new, K[6], h * err, _dense_coefficients(K))


def _dense_coefficients(K: np.ndarray) -> np.ndarray:
    """Q = sum_s K[s] P[s] as elementwise sums: a BLAS product would round
    differently for different batch sizes, and a batch of n runs must give exactly
    the results of n single runs."""
    Q = np.empty(K.shape[1:] + (P.shape[1],))
    for j in range(P.shape[1]):
        acc = K[0] * P[0, j]
        for s in range(2, 7):
            acc = acc + K[s] * P[s, j]
        Q[..., j] = acc
    return Q


def error_norm(error: np.ndarray, y: np.ndarray, y_new: np.ndarray, rtol: float,
               atol: float) -> np.ndarray:
    """RMS norm of the scaled error per trajectory, shape (n,); inf where not finite."""
    scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
    norm = np.sqrt(np.mean((error / scale) ** 2, axis=0)) if error.shape[0] else \
        np.zeros(error.shape[1])
    bad = ~np.isfinite(norm) | ~np.all(np.isfinite(y_new), axis=0)
    return np.where(bad, np.inf, norm)


def step_factor(norm: np.ndarray) -> np.ndarray:
    """Multiplier of the step size from the error norm (n,)."""
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        factor = SAFETY * norm ** (-1 / (ORDER + 1))
    factor = np.where(norm == 0, MAX_FACTOR, factor)
    factor = np.where(np.isfinite(norm), factor, MIN_FACTOR)
    return np.clip(factor, MIN_FACTOR, MAX_FACTOR)


def initial_step(rhs: Rhs, t: np.ndarray, y: np.ndarray, f: np.ndarray,
                 rtol: float, atol: float, limit: np.ndarray) -> np.ndarray:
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
                      (0.01 / dmax) ** (1 / (ORDER + 1)))
    h = np.minimum(np.minimum(100 * h0, h1), limit)
    return np.where(np.isfinite(h) & (h > 0), h, np.minimum(limit, 1e-6))


def dense_state(y: np.ndarray, Q: np.ndarray, h: np.ndarray, theta: np.ndarray
                ) -> np.ndarray:
    """State on the dense output at fractions ``theta`` of the step.

    y : (d, n); Q : (d, n, 4); h : (n,); theta : (n,) -> (d, n), or (s, n) -> (s, d, n).
    """
    if theta.ndim == 1:
        th = theta
        poly = ((Q[..., 3] * th + Q[..., 2]) * th + Q[..., 1]) * th + Q[..., 0]
        return y + h * th * poly
    return np.stack([dense_state(y, Q, h, th) for th in theta])


def dense_rate(Q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Time derivative of the dense output at ``theta`` (n,), shape (d, n)."""
    th = theta
    return ((4 * Q[..., 3] * th + 3 * Q[..., 2]) * th + 2 * Q[..., 1]) * th + Q[..., 0]
