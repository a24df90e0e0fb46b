"""Geometry of the paper's robot scenario, as pure numpy functions.

For plotting and for checking simulated runs of ``sims/robot/*.yaml`` against the
construction of the paper (Fig. 5): the goal point ``P_t`` of the go-to-goal controller,
the tangent point ``P_e`` where obstacle avoidance ends, the avoidance direction of the
limit-cycle method (Kim & Kim) and the Frenet errors of the two reference trajectories.
The YAML files compute the same quantities with their own expressions; these functions
are an independent implementation, not used by the files.

Sign conventions (see README.md): angles in radians, counter-clockwise positive;
``direction`` is +1 for counter-clockwise avoidance and -1 for clockwise; the lateral
error ``e`` is positive to the left of the reference's direction of travel.
"""
from __future__ import annotations

__all__ = [
    "wrap", "avoidance_direction", "target_point_line", "target_point_circle",
    "tangent_point", "limit_cycle_field", "frenet_line", "frenet_circle",
]

import numpy as np


def wrap(a):
    """Angle ``a`` mapped into (-pi, pi] (elementwise)."""
    a = np.asarray(a, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def avoidance_direction(x, y, theta, ox, oy):
    """+1 (counter-clockwise) when the obstacle centre ``(ox, oy)`` is on the robot's
    left or straight ahead, -1 (clockwise) when it is on its right.

    The robot passes the obstacle on the side opposite to its centre: an obstacle on
    the left is gone round with the obstacle on the left, i.e. counter-clockwise.
    """
    cross = np.cos(theta) * (oy - y) - np.sin(theta) * (ox - x)
    return np.where(cross >= 0.0, 1.0, -1.0)


def target_point_line(ox, oy, radius):
    """``P_t`` for the reference y = 0 travelled in +x: the point of the x-axis ahead of
    the obstacle at distance ``radius`` (= R_i + eps) from its centre ``(ox, oy)``.

    Returns ``(xt, yt)``; NaN when the circle does not reach the axis (|oy| > radius).
    """
    ox, oy, radius = (np.asarray(v, dtype=float) for v in (ox, oy, radius))
    with np.errstate(invalid="ignore"):
        xt = ox + np.sqrt(radius**2 - oy**2)
    return xt, np.zeros_like(xt)


def target_point_circle(rc, ox, oy, radius):
    """``P_t`` for the reference circle of radius ``rc`` about the origin travelled
    counter-clockwise: the intersection with the circle of radius ``radius`` about
    ``(ox, oy)`` that lies ahead (at the larger polar angle).

    Returns ``(xt, yt)``; NaN when the circles do not intersect.
    """
    rc, ox, oy, radius = (np.asarray(v, dtype=float) for v in (rc, ox, oy, radius))
    dist = np.hypot(ox, oy)
    with np.errstate(invalid="ignore"):
        b = np.arccos((rc**2 + dist**2 - radius**2) / (2.0 * rc * dist))
    a = np.arctan2(oy, ox) + b
    return rc * np.cos(a), rc * np.sin(a)


def tangent_point(ox, oy, r_influence, xt, yt, direction):
    """``P_e``: the point of the influence circle (centre ``(ox, oy)``, radius
    ``r_influence``) whose tangent passes through ``P_t = (xt, yt)``, on the side of the
    avoidance ``direction`` (+1 ccw, -1 cw): travelling round the circle in that
    direction, ``P_e`` is where the direction of travel points at ``P_t``.

    Returns ``(xe, ye)``; NaN when ``P_t`` is inside the circle.
    """
    ox, oy, r, xt, yt, s = (np.asarray(v, dtype=float)
                            for v in (ox, oy, r_influence, xt, yt, direction))
    dist = np.hypot(xt - ox, yt - oy)
    beta = np.arctan2(yt - oy, xt - ox)
    with np.errstate(invalid="ignore"):
        gamma = np.arccos(r / dist)
    psi = beta - s * gamma
    return ox + r * np.cos(psi), oy + r * np.sin(psi)


def limit_cycle_field(x, y, ox, oy, r_influence, direction, mu=1.0):
    """Kim & Kim's limit-cycle vector field around ``(ox, oy)``:
    ``(dx, dy) = s*(-yr, xr) + mu*(R^2 - xr^2 - yr^2)*(xr, yr)`` with
    ``(xr, yr) = (x - ox, y - oy)`` and ``s = direction``; the circle of radius R is
    its limit cycle, travelled counter-clockwise for s = +1."""
    xr = np.asarray(x, dtype=float) - ox
    yr = np.asarray(y, dtype=float) - oy
    g = mu * (r_influence**2 - xr**2 - yr**2)
    return -direction * yr + xr * g, direction * xr + yr * g


def frenet_line(x, y, theta):
    """Errors ``(s, e, theta_tilde)`` with respect to the x-axis travelled in +x."""
    return np.asarray(x, dtype=float), np.asarray(y, dtype=float), wrap(theta)


def frenet_circle(x, y, theta, rc):
    """Errors ``(s, e, theta_tilde)`` with respect to the circle of radius ``rc`` about
    the origin travelled counter-clockwise (curvature c = 1/rc > 0).

    ``s = rc * polar angle`` (in (-pi rc, pi rc]), ``e = rc - |p|`` (positive inside, the
    left of the direction of travel), ``theta_tilde = wrap(theta - polar angle - pi/2)``.
    The singular set e = 1/c is the centre.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    psi = np.arctan2(y, x)
    return rc * psi, rc - np.hypot(x, y), wrap(np.asarray(theta, dtype=float) - psi - np.pi / 2)
