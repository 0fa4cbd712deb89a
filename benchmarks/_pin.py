"""Pin a benchmark to one core and one BLAS thread (import before numpy)."""

from __future__ import annotations

import os
import platform
import sys
import time
from collections.abc import Callable
from datetime import date

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def machine() -> str:
    """One line naming the machine and the date, for the benchmark pages of the documentation."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, 1 core pinned, Python {sys.version.split()[0]}, {date.today().isoformat()}"


def best_of(fn: Callable[[], object], repeat: int = 7, number: int = 20) -> float:
    """Seconds per call of ``fn``: the best of ``repeat`` runs of ``number`` calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)
