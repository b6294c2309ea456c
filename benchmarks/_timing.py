"""Wall-clock timing shared by the benchmark scripts."""
from __future__ import annotations

import time


def timed(fn, repeats: int = 1):
    """(best wall time in s of ``repeats`` calls of ``fn``, the last result): the best, as
    timeit does, since noise from other processes only ever adds time."""
    best, out = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out
