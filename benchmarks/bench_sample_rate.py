"""What the lateral model's step could give up for speed: RK4 at 1 ms samples (its
default) against Kutta's RK3 at 1 ms (three rhs evaluations per step instead of four) and
RK4 at 2 ms samples (a 500 Hz controller).

At 220 km/h the free wheelset spin (the lateral model's fastest mode, real, |s| <= 6.0e4 / V)
keeps |s h| <= 2 with one step per sample in all three (RK4 is stable to 2.79 on the
real axis, RK3 to 2.51), so the step rule, which plans for every preset with a margin, is
lifted for this benchmark's models (``max_step`` None).  Prints (1) the real-time factors
of a 3000 m run in the three ways in this process, compile time apart, and (2) the
five-track mean improvements of the Tables 3 and 4 comparisons in each, with the largest
differences from the default (about two minutes).
"""
from __future__ import annotations

from _table_means import SPEED, compare
from _timing import timed

from analysis.simulate import run_on_track, synthesized_track
from models.core.integrators import RK3, RK4
from models.vehicles.locomotive import locomotive

#: name -> (method, sample period in s)
WAYS = {"RK4 1 ms": (RK4, 1e-3), "RK3 1 ms": (RK3, 1e-3), "RK4 2 ms": (RK4, 2e-3)}


def one_step_per_sample(contact: str, strategy: str):
    model = locomotive(contact=contact, strategy=strategy)
    model.max_step = None  # this model's rule only: the shared structure keeps its own
    return model


def stepping(method, Ts: float):
    """Set a model up to take one ``method`` step per sample of ``Ts``."""
    def set_up(model):
        model.method = method
        return {"Ts": Ts}
    return set_up


def main() -> None:
    model = one_step_per_sample("worn-0.40", "tracking")
    track = synthesized_track("erri-low", 3000.0, 1)
    factors = {}
    for name, (method, Ts) in WAYS.items():
        model.method = method
        run_on_track(model, track, SPEED, 300.0, Ts=Ts)  # compiles (or loads) the stepper
        elapsed, ds = timed(lambda: run_on_track(model, track, SPEED, 3000.0, Ts=Ts), repeats=3)
        factors[name] = float(ds.time[-1]) / elapsed
    first = next(iter(factors))
    print("(1) 3000 m at 220 km/h: " + ", ".join(f"{name} {f:.0f} x real time (ratio {f / factors[first]:.2f})"
                                                 for name, f in factors.items()))
    print("(2)", end=" ")
    compare(one_step_per_sample, {name: stepping(*way) for name, way in WAYS.items()})


if __name__ == "__main__":
    main()
