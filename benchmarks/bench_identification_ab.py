# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""CPU of the default identification, two source trees timed window by window in alternation.

Run: ``.venv/bin/python benchmarks/bench_identification_ab.py OLD_SRC NEW_SRC [--windows N]
[--repeat K] [--seed S]``. ``OLD_SRC``/``NEW_SRC`` are ``src`` directories with their compiled
root scan built in place (an editable install builds it), e.g. a release's and the working
tree's (``git worktree add ../augerviz-old <commit>`` and ``python setup.py build_ext
--inplace`` there). Both trees are timed in one run, each in its own worker
process pinned to the same core: window ``i`` by A, then by B (the order swapped every other
window), ``K`` times, the least of each kept. On a shared VM whose speed drifts by tens of per
cent within minutes, this is the comparison that is not noise: two benchmark runs an hour
apart differ by more than most changes do.

The windows: ``N`` (default 60) 3-channel windows of ``bench_identification``'s two spectral
models (alternately, seed ``S``, default 7, not ``bench_identification``'s 2026), identified
with :func:`~augerviz.signals.analysis.analyse_window` as that benchmark does (prior warmed).
Prints the mean CPU per window of each tree, their ratio, and how many windows the two trees
answer differently (f1 or f2 more than 0.05 Hz apart).
"""

from __future__ import annotations

import _pin

import argparse
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def draw_windows(n: int, seed: int) -> list[object]:
    """``n`` 3-channel cases of the two models, alternately (bench_identification's draws)."""
    import bench_identification as bench

    rng = np.random.default_rng(seed)
    makers = (bench.generator_case, bench.independent_case)
    out: list[object] = []
    k = 0
    while len(out) < n:
        case = makers[k % 2](rng)
        if case.samples.shape[1] == 3:
            out.append(case)
            k += 1
    return out


def worker(path: str) -> None:
    """Serve ``i`` on stdin: identify case ``i``, print ``CPU seconds f1 f2``."""
    import bench_identification as bench

    with open(path, "rb") as fh:
        cases = pickle.load(fh)
    starts = [2.0 if c.model == "generator" else 0.0 for c in cases]
    for c, s in zip(cases, starts, strict=True):  # warm: priors, filter designs
        tel = c.telemetry
        bench.mode_prior(
            float(np.nanmean(tel.auger_length_m)), float(np.nanmean(tel.depth_m)), c.sensor
        )
        bench.identify(c, s, "oma")
    print("ready", flush=True)
    for line in sys.stdin:
        i = int(line)
        t0 = time.process_time()
        f = bench.identify(cases[i], starts[i], "oma")
        print(time.process_time() - t0, f[0], f[1], flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description="default identification, two trees A/B")
    parser.add_argument("old_src", type=Path, help="src directory A (the reference)")
    parser.add_argument("new_src", type=Path, help="src directory B")
    parser.add_argument("--windows", type=int, default=60, help="3-channel windows")
    parser.add_argument("--repeat", type=int, default=5, help="timings per window, least kept")
    parser.add_argument("--seed", type=int, default=7, help="draw of the windows")
    args = parser.parse_args()
    for src in (args.old_src, args.new_src):
        if not (src / "augerviz" / "__init__.py").is_file():
            parser.error(f"{src} is not a src directory holding augerviz/")
    if args.windows < 1 or args.repeat < 1:
        parser.error("--windows and --repeat must be at least 1")
    print(f"machine: {_pin.machine()}, seed {args.seed}, {args.windows} windows")
    print("drawing windows (the synthesis takes a while)...", flush=True)
    cases = draw_windows(args.windows, args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cases.pkl"
        with open(path, "wb") as fh:
            pickle.dump(cases, fh)
        workers = []
        for src in (args.old_src, args.new_src):
            env = dict(os.environ, PYTHONPATH=f"{src.resolve()}{os.pathsep}{HERE}")
            # The workers inherit this process's pin (one core) and pin themselves the same.
            cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(path)]
            pipes = {"stdin": subprocess.PIPE, "stdout": subprocess.PIPE}
            workers.append(subprocess.Popen(cmd, text=True, env=env, **pipes))
        for w in workers:
            if w.stdout is None or w.stdout.readline().strip() != "ready":
                sys.exit("a worker failed to start (is the src directory built?)")
        best = np.full((2, args.windows), np.inf)
        answers = np.full((2, args.windows, 2), np.nan)
        for r in range(args.repeat):
            for i in range(args.windows):
                order = (0, 1) if (i + r) % 2 == 0 else (1, 0)
                for k in order:
                    w = workers[k]
                    assert w.stdin is not None and w.stdout is not None
                    w.stdin.write(f"{i}\n")
                    w.stdin.flush()
                    dt, f1, f2 = (float(v) for v in w.stdout.readline().split())
                    best[k, i] = min(best[k, i], dt)
                    answers[k, i] = (f1, f2)
            print(f"  round {r + 1}/{args.repeat}", flush=True)
        for w in workers:
            assert w.stdin is not None
            w.stdin.close()
            w.wait()
    a, b = best.mean(axis=1) * 1e3
    diff = np.abs(answers[0] - answers[1])
    changed = int(np.sum(~np.all((diff <= 0.05) | np.isnan(diff), axis=1)))
    print(f"\nA {args.old_src}: {a:.1f} ms per 3-channel window (least of {args.repeat})")
    print(f"B {args.new_src}: {b:.1f} ms   B/A {b / a:.3f}")
    print(f"windows answered differently (f1 or f2 > 0.05 Hz apart): {changed} of {args.windows}")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--worker":
        worker(sys.argv[2])
    else:
        main()
