"""What a 500 Hz controller would buy the lateral model: 1 ms against 2 ms samples.

At 220 km/h the free wheelset spin (the lateral model's fastest mode, |s| <= 6.0e4 / V)
keeps |s h| <= 2 with one RK4 step per 2 ms sample, so the step rule, which plans for
every preset with a margin, is lifted for this benchmark's models (``max_step`` None).
Prints (1) the real-time factors of a 3000 m run at both sample periods in this process,
compile time apart, and (2) the five-track mean improvements of the Tables 3 and 4
comparisons at both, with their largest difference (about a minute).
"""
from __future__ import annotations

from _table_means import SPEED, compare
from _timing import timed

from analysis.simulate import run_on_track, synthesized_track
from models.vehicles.locomotive import locomotive


def one_step_per_sample(contact: str, strategy: str):
    model = locomotive(contact=contact, strategy=strategy)
    model.max_step = None  # this model's rule only: the shared structure keeps its own
    return model


def main() -> None:
    model = one_step_per_sample("worn-0.40", "tracking")
    track = synthesized_track("erri-low", 3000.0, 1)
    factors = {}
    for Ts in (1e-3, 2e-3):
        run_on_track(model, track, SPEED, 300.0, Ts=Ts)  # compiles (or loads) the stepper
        elapsed, ds = timed(lambda: run_on_track(model, track, SPEED, 3000.0, Ts=Ts), repeats=3)
        factors[Ts] = float(ds.time[-1]) / elapsed
    print(f"(1) 3000 m at 220 km/h: {factors[1e-3]:.0f} x real time at 1 ms, {factors[2e-3]:.0f} x at 2 ms "
          f"(ratio {factors[2e-3] / factors[1e-3]:.2f})")
    print("(2)", end=" ")
    compare(one_step_per_sample, {"1 ms": lambda model: {"Ts": 1e-3}, "2 ms": lambda model: {"Ts": 2e-3}})


if __name__ == "__main__":
    main()
