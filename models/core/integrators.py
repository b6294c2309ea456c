"""Fixed-step integration of the flat model's ODE, built as CasADi Functions.

Classical Runge-Kutta (RK4), global error O(h^4) (Hairer, Norsett & Wanner,
Solving ODEs I, sec. II.1).  One call of :func:`sampled_step` advances one
controller sample period ``Ts`` in ``n`` RK4 sub-steps; the discrete states are
updated first, at the sample instant, and held (zero-order hold) with the inputs:

    z_k+  = g(x_k, z_k, u_k, p)
    x_k+1 = RK4^n(x_k; z_k+, u_k, p, h = Ts / n)

and, in the same Function (its expressions shared with the first RK4 stage), the
outputs y_k = h(x_k, z_k+, u_k, p): computed at every sample, stored by the stepping
loop at the recorded ones.
"""
from __future__ import annotations

import casadi as ca


def rk4(f: ca.Function, x, args: list, h) -> ca.SX:
    """One RK4 step of dx/dt = f(x, *args)."""
    k1 = f(x, *args)
    k2 = f(x + h / 2 * k1, *args)
    k3 = f(x + h / 2 * k2, *args)
    k4 = f(x + h * k3, *args)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def sampled_step(f: ca.Function, g: ca.Function, nx: int, nz: int, nu: int, np_: int,
                 Ts: float, n: int, name: str = "sample_step", outputs: ca.Function | None = None) -> ca.Function:
    """The step over one sample period as a Function (xz, u, p) -> (xz_next, y).

    ``xz`` stacks continuous and discrete states so that ``mapaccum`` can carry both; the
    discrete part of ``xz_next`` is the one in force during the sample just taken.  ``y``:
    ``outputs(x, z+, u, p)`` at the sample instant (empty without ``outputs``); computed
    with the step, they cost only what the step does not already evaluate.
    """
    if Ts <= 0 or n < 1:
        raise ValueError(f"sample period must be > 0 and sub-steps >= 1, got Ts={Ts}, n={n}")
    xz = ca.SX.sym("xz", nx + nz)
    u = ca.SX.sym("u", nu)
    p = ca.SX.sym("p", np_)
    x, z = xz[:nx], xz[nx:]
    z_next = g(x, z, u, p)
    h = Ts / n
    x_next = x
    for _ in range(n):
        x_next = rk4(f, x_next, [z_next, u, p], h)
    y = outputs(x, z_next, u, p) if outputs is not None else ca.SX(0, 1)
    return ca.Function(name, [xz, u, p], [ca.vertcat(x_next, z_next), y],
                       ["xz", "u", "p"], ["xz_next", "y"], {"cse": True})
