"""What 1 ms RK4 steps would buy the full model: its default 0.5 ms sub-steps against one
step per 1 ms sample.

The step rule (``models.vehicles.full.max_step``) keeps |s h| <= 2 for the 405 Hz contact
mode of the wheels on the rails (s = -380 +- 2540j 1/s), hence two sub-steps per sample.
One 1 ms step (|s h| = 2.57) is still stable, but RK4 then damps that mode numerically:
its amplification per step is 0.19 against the exact 0.68, so the dynamic wheel loads
above about 100 Hz are not resolved.  Prints the real-time factors of both and the
five-track mean improvements of the Tables 3 and 4 comparisons (about 4 minutes).
"""
from __future__ import annotations

import numpy as np

from _table_means import SPEED, compare

from analysis.stability import system_matrices
from models.vehicles.full import max_step
from models.vehicles.locomotive import locomotive


def rk4_amplification(z: complex) -> complex:
    """RK4's growth factor per step for dx/dt = s x, z = s h."""
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


def with_rule(rule):
    def set_up(model):
        model.max_step = rule  # this model's rule only: the shared structure keeps its own
        return {}
    return set_up


def main() -> None:
    model = locomotive("full", contact="worn-0.40", jit=False)
    values = np.linalg.eigvals(system_matrices(model, u=model.inputs({"motion.V": SPEED}))[0])
    fastest = values[np.argmax(np.abs(values))]
    for h in (0.5e-3, 1e-3):
        print(f"fastest mode s = {fastest.real:.0f} {fastest.imag:+.0f}j 1/s, h = {h * 1e3:g} ms: |s h| = "
              f"{abs(fastest * h):.2f}, RK4 amplification {abs(rk4_amplification(fastest * h)):.2f} per step, "
              f"exact {abs(np.exp(fastest * h)):.2f}")
    compare(lambda contact, strategy: locomotive("full", contact=contact, strategy=strategy),
            {"0.5 ms": with_rule(max_step), "1 ms": with_rule(None)})


if __name__ == "__main__":
    main()
