"""``augerviz calibrate``: calibrate κs, βs and κD from the paper's data and compare with
Table 1.

Only numpy/scipy are imported, inside the handler (never viser or torch): start-up time is
part of the wait.
"""

from __future__ import annotations

import argparse
import json

from augerviz.json_values import json_number

__all__ = ["register"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    c = sub.add_parser(
        "calibrate",
        help="calibrate κs, βs and κD from the paper's data and compare with Table 1",
    )
    c.add_argument("--json", action="store_true", help="print JSON")
    c.set_defaults(handler=_calibrate)


def _calibrate(args: argparse.Namespace) -> int:
    from augerviz.models.calibration import calibrate
    from augerviz.models.tube import PAPER_BS_NM_PER_RAD, PAPER_KD_N_PER_M2, PAPER_KS_N_PER_M

    cal = calibrate()
    table = [
        {
            "length_m": t.row.length_m,
            "depth_m": t.row.depth_m,
            "measured_mode1_hz": t.row.mode1_hz,
            "measured_mode2_hz": t.row.mode2_hz,
            "model_mode1_hz": t.model_mode1_hz,
            "model_mode2_hz": t.model_mode2_hz,
            "kd_fit_n_per_m2": json_number(t.kd_fit_n_per_m2),
        }
        for t in cal.table1
    ]
    if args.json:
        print(
            json.dumps(
                {
                    "ks_n_per_m": cal.ks_n_per_m,
                    "bs_nm_per_rad": cal.bs_nm_per_rad,
                    "kd_n_per_m2": cal.kd_n_per_m2,
                    "paper": {
                        "ks_n_per_m": PAPER_KS_N_PER_M,
                        "bs_nm_per_rad": PAPER_BS_NM_PER_RAD,
                        "kd_n_per_m2": PAPER_KD_N_PER_M2,
                    },
                    "table1": table,
                }
            )
        )
        return 0
    rows = [
        ("κs", cal.ks_n_per_m / 1e3, PAPER_KS_N_PER_M / 1e3, "kN/m"),
        ("βs", cal.bs_nm_per_rad, PAPER_BS_NM_PER_RAD, "N·m/rad"),
        ("κD", cal.kd_n_per_m2 / 1e3, PAPER_KD_N_PER_M2 / 1e3, "kN/m²"),
    ]
    print(f"{'':4}{'calibrated':>12}{'paper':>10}  unit")
    for name, ours, paper, unit in rows:
        print(f"{name:4}{ours:12.1f}{paper:10.1f}  {unit}   ({(ours / paper - 1) * 100:+.1f} %)")
    print()
    print("Table 1 vs nominal model (calibrated constants)")
    print(
        f"{'L m':>5}{'depth m':>9}{'f1 meas':>9}{'f1 model':>10}{'f2 meas':>9}{'f2 model':>10}"
        f"{'κD fit kN/m²':>14}"
    )
    for t in table:
        kd = t["kd_fit_n_per_m2"]
        kd_text = f"{kd / 1e3:14.1f}" if isinstance(kd, float) else f"{'—':>14}"
        print(
            f"{t['length_m']:5.1f}{t['depth_m']:9.2f}{t['measured_mode1_hz']:9.1f}"
            f"{t['model_mode1_hz']:10.1f}{t['measured_mode2_hz']:9.1f}"
            f"{t['model_mode2_hz']:10.1f}{kd_text}"
        )
    return 0
