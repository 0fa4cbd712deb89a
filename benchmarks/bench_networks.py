"""Diagnostic networks (paper Sec. III.D.3): inference time, networks vs direct inversion, joint
classifier vs the paper's per-condition networks. Uses the shipped ``assets/networks*``.

Run: ``.venv/bin/python benchmarks/bench_networks.py [--windows 35] [--fit-kd]`` (pins itself
to one core and one thread).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import _pin  # first: one core, OMP_NUM_THREADS=1 before numpy/torch
from _pin import best_of

# isort: split
import numpy as np

from augerviz.diagnostics.database import DatabaseSpec, build_database
from augerviz.diagnostics.evaluation import evaluate
from augerviz.diagnostics.inversion import invert
from augerviz.diagnostics.networks import load_networks
from augerviz.models.faults import CONDITIONS

WINDOW = (82.6, 112.4, 0.5, 1.0)  # nominal 1 m auger at 0.5 m depth


def inference(bank: Any, joint: Any) -> None:
    import torch

    torch.set_num_threads(1)
    print("\n## Inference: all seven networks on one window")
    x = bank.features(*WINDOW)
    w = [torch.as_tensor(a, dtype=torch.float32) for a in bank.mlp.weights]
    b = [torch.as_tensor(a, dtype=torch.float32)[:, None, :] for a in bank.mlp.biases]
    seq = [
        torch.nn.Sequential(
            torch.nn.Linear(w[0].shape[1], w[0].shape[2]),
            torch.nn.Tanh(),
            torch.nn.Linear(w[1].shape[1], w[1].shape[2]),
            torch.nn.Tanh(),
            torch.nn.Linear(w[2].shape[1], 1),
        )
        for _ in CONDITIONS
    ]
    xt = torch.as_tensor(x, dtype=torch.float32)

    def torch_stacked() -> Any:
        with torch.no_grad():
            h = torch.tanh(torch.baddbmm(b[0], xt.expand(7, -1, -1), w[0]))
            h = torch.tanh(torch.baddbmm(b[1], h, w[1]))
            return torch.baddbmm(b[2], h, w[2])

    def torch_seven() -> Any:
        with torch.no_grad():
            return [net(xt) for net in seq]

    rows = [
        (
            "numpy, NetworkBank.probabilities (features + 7 nets)",
            lambda: bank.probabilities(*WINDOW),
        ),
        ("numpy, stacked 7-net MLP only", lambda: bank.mlp(x)),
        ("numpy, JointClassifier.predict", lambda: joint.predict(*WINDOW)),
        ("torch, stacked 7-net MLP (baddbmm)", torch_stacked),
        ("torch, 7 separate nn.Sequential", torch_seven),
    ]
    print("| path | µs per window |\n|---|---:|")
    for name, fn in rows:
        print(f"| {name} | {best_of(fn, number=200) * 1e6:8.1f} |")
    rng = np.random.default_rng(0)
    n = 10_000
    length = rng.uniform(1, 4, n)
    args = (rng.uniform(5, 100, n), rng.uniform(50, 200, n), rng.uniform(0, 1, n) * length, length)
    t = best_of(lambda: bank.probabilities_array(*args), repeat=3, number=3)
    print(f"| numpy, probabilities_array, {n} windows | {t / n * 1e6:8.2f} (per window) |")


def versus_inversion(bank: Any, joint: Any, windows: int, fit_kd: bool) -> float:
    per = max(1, windows // 6)
    rows = []
    for label, kd_range in (("calibrated κD", (1.0, 1.0)), ("κD ±40 %", (0.6, 1.4))):
        spec = DatabaseSpec(
            rows_per_condition=4 * per,
            seed=2024,
            kd_factor_range=kd_range,
            conditions=CONDITIONS[1:],
        )
        db = build_database(spec, progress=False)
        pick = np.flatnonzero(db["severity"] >= 0.3)
        pick = np.concatenate([pick[db.condition[pick] == k][:per] for k in range(1, 7)])
        db = db.take(pick)
        f1, f2, depth, length = db["f1_hz"], db["f2_hz"], db["depth_m"], db["length_m"]
        c, s = db.condition, db["severity"]
        t0 = time.perf_counter()
        fits = [invert(*a, fit_kd=fit_kd) for a in zip(f1, f2, depth, length, strict=True)]
        t_inv = (time.perf_counter() - t0) / len(db)
        p_bank = bank.probabilities_array(f1, f2, depth, length)
        p_joint, s_joint = joint.predict_array(f1, f2, depth, length)
        t_bank = best_of(lambda: bank.probabilities(*WINDOW), number=200)
        t_joint = best_of(lambda: joint.predict(*WINDOW), number=200)
        s_inv = np.array([r.fits[CONDITIONS[k]].severity for r, k in zip(fits, c, strict=True)])
        best = np.array([CONDITIONS.index(r.best().condition) for r in fits])
        i = np.arange(len(db))
        rows.append((label, len(db), "direct inversion", t_inv, np.abs(s_inv - s), best == c))
        rows.append(
            (
                label,
                len(db),
                "per-condition nets",
                t_bank,
                np.abs(p_bank[i, c] - s),
                p_bank[:, 1:].argmax(1) + 1 == c,
            )
        )
        rows.append(
            (
                label,
                len(db),
                "joint classifier",
                t_joint,
                np.abs(s_joint[i, c] - s),
                p_joint.argmax(1) == c,
            )
        )
    print(f"\n## Networks vs direct inversion (fault windows with s ≥ 0.3, fit κD: {fit_kd})")
    print(
        "| test set | windows | method | ms per window | severity MAE | severity max err |"
        " condition accuracy |\n|---|---:|---|---:|---:|---:|---:|"
    )
    for label, n, method, t, err, ok in rows:
        print(
            f"| {label} | {n} | {method} | {t * 1e3:9.3f} | {err.mean():.3f} | "
            f"{err.max():.3f} | {ok.mean():.2f} |"
        )
    ratio = rows[0][3] / rows[1][3]
    print(f"\nspeed ratio on one window, direct inversion / seven networks: {ratio:,.0f}×")
    return ratio


def joint_vs_bank(bank: Any, joint: Any) -> None:
    db = build_database(DatabaseSpec(rows_per_condition=1000, seed=777), progress=False)
    rep = evaluate(bank, joint, db)
    print(f"\n## Per-condition networks (paper) vs joint classifier, fresh rows ({len(db)})")
    cmp = rep["comparison"]
    print("| metric | per-condition | joint |\n|---|---:|---:|")
    for key in cmp["per_condition"]:
        print(f"| {key} | {cmp['per_condition'][key]:.3f} | {cmp['joint'][key]:.3f} |")
    print(
        f"| ECE (uncalibrated → temperature {joint.temperature:.3f}) | – | "
        f"{cmp['joint']['ece_uncalibrated']:.3f} → {cmp['joint']['ece_calibrated']:.3f} |"
    )
    print("\n| network | rows | RMSE | max abs | observable rows | obs. RMSE | obs. max |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, e in rep["per_condition"].items():
        print(
            f"| {name} | {e['rows']} | {e['rmse']:.3f} | {e['max_abs']:.3f} | "
            f"{e['observable_rows']} | {e['observable_rmse']:.3f} | "
            f"{e['observable_max_abs']:.3f} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--windows", type=int, default=36, help="inversion windows per set")
    parser.add_argument("--fit-kd", action="store_true", help="inversion also fits κD (slow)")
    args = parser.parse_args()
    print(f"machine: {_pin.machine()}")
    bank, joint = load_networks()
    inference(bank, joint)
    versus_inversion(bank, joint, args.windows, args.fit_kd)
    joint_vs_bank(bank, joint)


if __name__ == "__main__":
    main()
