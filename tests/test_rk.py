"""The Runge-Kutta pairs against scipy's own steps, and their orders of accuracy."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import DOP853 as SciPyDOP853
from scipy.integrate import RK45 as SciPyRK45

from hybrid import rk
from hybrid.tableaus import DOP853, DOPRI5, METHODS

SCIPY = {"dopri5": SciPyRK45, "dop853": SciPyDOP853}


def pendulum(t, y):
    """Damped forced pendulum, component-major: y (2, n) -> (2, n)."""
    return np.stack([y[1], -np.sin(y[0]) - 0.1 * y[1] + 0.3 * np.cos(t)])


@pytest.mark.parametrize("tab", [DOPRI5, DOP853], ids=lambda t: t.name)
def test_tableau_satisfies_the_consistency_conditions(tab):
    # sum_j a[s, j] = c[s] for every stage; the weights sum to 1; every error
    # estimate is a difference of consistent formulas (weights sum to 0); the dense
    # output starts with slope f and ends at y_new with slope f_new.
    for s, row in enumerate(tab.a):
        assert sum(row.values()) == pytest.approx(tab.c[s], abs=1e-14), s
    assert tab.b.sum() == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(tab.error.sum(axis=1), 0.0, atol=1e-14)
    p = tab.dense.shape[1]
    unit = np.eye(tab.stages)
    np.testing.assert_allclose(tab.dense[:, 0], unit[0], atol=1e-14)
    np.testing.assert_allclose(tab.dense.sum(axis=1)[:tab.n_main], tab.b, atol=1e-12)
    np.testing.assert_allclose(tab.dense @ np.arange(1, p + 1), unit[tab.n_main],
                               atol=1e-11)


@pytest.mark.parametrize("name", sorted(METHODS))
def test_one_step_and_its_dense_output_match_scipy(name):
    tab = METHODS[name]
    y0 = np.array([2.5, -0.4])
    solver = SCIPY[name](lambda t, y: pendulum(t, y[:, None])[:, 0], 0.3, y0, 10.0,
                         rtol=1e-7, atol=1e-10)
    solver.step()
    h = solver.t - solver.t_old
    t = np.array([0.3])
    step = rk.rk_step(tab, pendulum, t, y0[:, None], pendulum(t, y0[:, None]),
                      np.array([h]))
    np.testing.assert_allclose(step.y_new[:, 0], solver.y, rtol=1e-14, atol=1e-15)
    dense = solver.dense_output()
    for theta in (0.1, 0.37, 0.5, 0.83, 1.0):
        ours = rk.dense_state(y0[:, None], step.Q, np.array([h]), np.array([theta]))
        np.testing.assert_allclose(ours[:, 0], dense(0.3 + theta * h), rtol=0,
                                   atol=1e-14)
    # The same error norm as scipy's controller, on the same stages.
    scale = 1e-10 + np.maximum(np.abs(y0), np.abs(solver.y)) * 1e-7
    if name == "dop853":
        expected = solver._estimate_error_norm(solver.K, h, scale)
    else:
        expected = np.sqrt(np.mean((solver._estimate_error(solver.K, h) / scale) ** 2))
    ours = rk.error_norm(tab, step.error, y0[:, None], step.y_new, 1e-7, 1e-10)
    assert ours[0] == pytest.approx(expected, rel=1e-10)


def _fixed_step_error(tab, steps):
    """Error at t = 1 of y' = y cos t, y(0) = 1 (exact exp(sin t)), with fixed steps."""
    def rhs(t, y):
        return y * np.cos(t)
    y, t = np.ones((1, 1)), np.zeros(1)
    h = np.full(1, 1.0 / steps)
    for _ in range(steps):
        y = rk.rk_step(tab, rhs, t, y, rhs(t, y), h).y_new
        t = t + h
    return abs(y[0, 0] - np.exp(np.sin(1.0)))


@pytest.mark.parametrize("tab, order", [(DOPRI5, 5), (DOP853, 8)], ids=["dopri5", "dop853"])
def test_global_error_falls_with_the_order_of_the_method(tab, order):
    e1, e2 = _fixed_step_error(tab, 4), _fixed_step_error(tab, 8)
    observed = np.log2(e1 / e2)
    assert order - 0.7 < observed < order + 1.2, observed


@pytest.mark.parametrize("tab, order", [(DOPRI5, 4), (DOP853, 7)], ids=["dopri5", "dop853"])
def test_dense_output_error_falls_with_its_order(tab, order):
    # Midpoint error of one step from (0, 1) against exp(sin t): O(h^(order+1)).
    def err(h):
        def rhs(t, y):
            return y * np.cos(t)
        y, t = np.ones((1, 1)), np.zeros(1)
        step = rk.rk_step(tab, rhs, t, y, rhs(t, y), np.array([h]))
        mid = rk.dense_state(y, step.Q, np.array([h]), np.array([0.5]))
        return abs(mid[0, 0] - np.exp(np.sin(0.5 * h)))
    observed = np.log2(err(0.4) / err(0.2))
    assert order + 1 - 0.7 < observed < order + 1 + 1.2, observed


def test_dense_rate_is_the_derivative_of_dense_state():
    y0 = np.array([[2.5, 0.1], [-0.4, 1.0]])
    t, h = np.zeros(2), np.array([0.3, 0.05])
    step = rk.rk_step(DOP853, pendulum, t, y0, pendulum(t, y0), h)
    theta, d = np.array([0.4, 0.7]), 1e-6
    numeric = (rk.dense_state(y0, step.Q, h, theta + d)
               - rk.dense_state(y0, step.Q, h, theta - d)) / (2 * d * h)
    np.testing.assert_allclose(rk.dense_rate(step.Q, theta), numeric, rtol=1e-7)
    np.testing.assert_allclose(rk.dense_rate(step.Q, np.ones(2)), step.f_new,
                               rtol=1e-10)
