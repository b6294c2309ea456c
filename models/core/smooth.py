"""Non-smooth functions and their smooth variants, in one place.

The exact forms are used in time simulation; the smooth ones (with a small width
``eps``) where derivatives must exist, e.g. for linearisation.  All accept CasADi
expressions and floats.
"""
from __future__ import annotations

import casadi as ca


def deadzone(x, clearance):
    """x reduced by a symmetric clearance: 0 for |x| <= c, x - c sign(x) beyond."""
    return ca.if_else(x > clearance, x - clearance, ca.if_else(x < -clearance, x + clearance, 0.0))


def smooth_deadzone(x, clearance, eps):
    """C-infinity dead zone: softplus ramps of width eps on both sides."""
    return eps * (ca.log1p(ca.exp((x - clearance) / eps)) - ca.log1p(ca.exp((-x - clearance) / eps)))


def step(x):
    """Heaviside step, 1 for x >= 0."""
    return ca.if_else(x >= 0, 1.0, 0.0)


def smooth_step(x, eps):
    """Logistic step of width eps."""
    return 0.5 * (1 + ca.tanh(x / eps))


def saturate(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def smooth_positive(x, eps):
    """(x + sqrt(x^2 + eps^2)) / 2: a smooth max(x, 0), exact to O(eps^2 / x)."""
    return 0.5 * (x + ca.sqrt(x * x + eps * eps))


def smooth_abs(x, eps):
    """sqrt(x^2 + eps^2) - eps: differentiable |x|, exact to O(eps)."""
    return ca.sqrt(x * x + eps * eps) - eps
