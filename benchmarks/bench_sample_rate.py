"""What a 500 Hz controller would buy the lateral model: 1 ms against 2 ms samples.

At 220 km/h the free wheelset spin (the lateral model's fastest mode, |s| <= 6.0e4 / V)
keeps |s h| <= 2 with one RK4 step per 2 ms sample, so the step rule, which plans for
every preset with a margin, is lifted here (``max_step`` None).  Prints (1) the real-time
factors of a 3000 m run at both sample periods in this process, compile time apart, and
(2) the five-track mean improvements of the Tables 3 and 4 comparisons at both, with their
largest difference (about 2 minutes).
"""
from __future__ import annotations

import numpy as np

from _timing import timed

from analysis.evaluate import evaluate_run, improvement
from analysis.simulate import run_on_track, synthesized_track
from models.components import KMH
from models.vehicles.locomotive import locomotive

PERIODS = (1e-3, 2e-3)
SEEDS = range(1, 6)
SPEED = 220 * KMH  # as the study computes it: runs near the critical speed are chaotic to the last bit
#: (contact, candidate (strategy, level), reference (strategy, level))
COMPARISONS = [("worn-0.40", ("tracking", 1.0), ("full-on", 1.0)), ("worn-0.40", ("accelerating", 1.0), ("full-on", 1.0)),
               ("worn-0.40", ("tracking", 3.0), ("full-on", 1.5)), ("worn-0.40", ("tracking", 3.0), ("full-on", 1.0)),
               ("worn-0.40", ("accelerating", 3.0), ("full-on", 1.0)),
               ("s1002-60e1-1:40", ("tracking", 3.0), ("full-on", 1.0)),
               ("s1002-60e1-1:40", ("accelerating", 3.0), ("full-on", 1.0))]


def one_step_per_sample(contact: str, strategy: str):
    model = locomotive(contact=contact, strategy=strategy)
    model.flat.options["max_step"] = None
    return model


def main() -> None:
    model = one_step_per_sample("worn-0.40", "tracking")
    track = synthesized_track("erri-low", 3000.0, 1)
    factors = {}
    for Ts in PERIODS:
        run_on_track(model, track, SPEED, 300.0, Ts=Ts)  # compiles (or loads) the stepper
        elapsed, ds = timed(lambda: run_on_track(model, track, SPEED, 3000.0, Ts=Ts), repeats=3)
        factors[Ts] = float(ds.time[-1]) / elapsed
    print(f"(1) 3000 m at 220 km/h: {factors[1e-3]:.0f} x real time at 1 ms, {factors[2e-3]:.0f} x at 2 ms "
          f"(ratio {factors[2e-3] / factors[1e-3]:.2f})")
    values = {}
    for contact, strategy, level in sorted({(c, *run) for c, cand, ref in COMPARISONS for run in (cand, ref)}):
        model = one_step_per_sample(contact, strategy)
        p = model.params({"yaw_damper.level": level})
        for seed in SEEDS:
            track = synthesized_track("erri-low", 3000.0, seed)
            for Ts in PERIODS:
                result = evaluate_run(run_on_track(model, track, SPEED, 3000.0, p=p, Ts=Ts))
                values[contact, strategy, level, seed, Ts] = (result.max_rms_H_kN, result.max_rms_body_acc)
    print("(2) mean improvement over seeds 1-5, % (H, body acceleration): 1 ms | 2 ms")
    largest = 0.0
    for contact, cand, ref in COMPARISONS:
        means = {Ts: [np.mean([improvement(values[(contact, *ref, s, Ts)][q], values[(contact, *cand, s, Ts)][q])
                               for s in SEEDS]) for q in (0, 1)] for Ts in PERIODS}
        largest = max(largest, *np.abs(np.subtract(means[2e-3], means[1e-3])))
        print(f"    {contact} {cand} vs {ref}: {means[1e-3][0]:6.1f} {means[1e-3][1]:6.1f} | "
              f"{means[2e-3][0]:6.1f} {means[2e-3][1]:6.1f}")
    print(f"    largest change: {largest:.1f} points")


if __name__ == "__main__":
    main()
