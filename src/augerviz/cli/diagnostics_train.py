"""``augerviz train``: rebuild the off-line database and the networks (paper Sec. III.D.3).

Seeded and reproducible (one torch thread). ``--quick`` is the CI-sized run (< 1 min) and, so
that it never replaces the shipped weights by accident, writes to ``build/networks-quick``
unless ``--out`` is given. torch, h5py and tqdm are imported inside the handler only.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from augerviz.errors import InputError

__all__ = ["register"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "train",
        help="rebuild the frequency database and train the diagnostic networks",
        description="Sample the seven drilling-condition models (auger length 1–4 m, depth "
        "0..L, κD ±40 % log-uniform around 1333 kN/m², fault severity 0..1 and location), "
        "store the first two natural frequencies in HDF5, train one feed-forward network per "
        "condition and a calibrated joint classifier, and write networks.npz + "
        "networks_manifest.json.",
    )
    p.add_argument("--quick", action="store_true", help="small database, few steps (< 1 min)")
    p.add_argument(
        "--out",
        type=Path,
        help="directory for networks.npz and networks_manifest.json "
        "(default: the repository's assets/; with --quick: build/networks-quick)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--database",
        type=Path,
        help="HDF5 database file to write (default build/database.h5, "
        "build/database-quick.h5 with --quick)",
    )
    p.add_argument(
        "--reuse-database",
        action="store_true",
        help="read --database instead of rebuilding it when its sampling spec matches",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print the held-out report as JSON")
    p.set_defaults(handler=_train)


def _cached(path: Path, spec: Any) -> Any:
    """The database at ``path`` if it was sampled with ``spec`` for the current model."""
    from augerviz.diagnostics.database import model_constants
    from augerviz.diagnostics.database_file import read_database, read_model_constants

    if not path.is_file():
        return None
    try:
        if read_model_constants(path) != model_constants():
            return None
        db = read_database(path)
    except (InputError, OSError, KeyError, ValueError):
        return None
    return db if db.spec == spec else None


def _train(args: argparse.Namespace) -> int:
    from augerviz.diagnostics.database import build_database
    from augerviz.diagnostics.database_file import write_database
    from augerviz.diagnostics.networks import default_assets_dir, save_networks
    from augerviz.diagnostics.training import presets, train_networks, training_manifest

    if args.seed < 0:
        raise InputError(f"seed = {args.seed}: must be ≥ 0")
    preset = "quick" if args.quick else "full"
    spec, config = presets(args.seed)[preset]
    out = args.out or (Path("build/networks-quick") if args.quick else default_assets_dir())
    database = args.database or Path(f"build/database{'-quick' if args.quick else ''}.h5")
    progress = not args.no_progress

    t0 = time.perf_counter()
    db = _cached(database, spec) if args.reuse_database else None
    if db is None:
        db = build_database(spec, progress=progress)
        write_database(db, database)
    t1 = time.perf_counter()
    trained = train_networks(db, config, progress=progress)
    t2 = time.perf_counter()
    manifest = training_manifest(db, config, trained.report)
    manifest["preset"] = preset
    manifest["build_seconds"] = {"database": round(t1 - t0, 1), "training": round(t2 - t1, 1)}
    weights, manifest_path = save_networks(trained.bank, trained.joint, manifest, out)

    report = trained.report
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"database  {database}  ({len(db)} rows, {t1 - t0:.1f} s)")
    print(f"networks  {weights}, {manifest_path}  (training {t2 - t1:.1f} s)")
    print(f"\nheld-out test split ({report['rows']} rows): per-condition network error")
    head = ("network", "rows", "RMSE", "max", "observable RMSE", "max")
    print("{:14s} {:>6s} {:>6s} {:>6s}   {:>15s} {:>6s}".format(*head))
    for name, e in report["per_condition"].items():
        print(
            f"{name:14s} {e['rows']:6d} {e['rmse']:6.3f} {e['max_abs']:6.3f}   "
            f"{e['observable_rmse']:15.3f} {e['observable_max_abs']:6.3f}"
        )
    print("\nper-condition networks vs joint classifier")
    rows = report["comparison"]
    for key in rows["per_condition"]:
        print(f"  {key:32s} {rows['per_condition'][key]:7.3f} {rows['joint'][key]:7.3f}")
    print(
        f"  joint ECE {rows['joint']['ece_uncalibrated']:.3f} → "
        f"{rows['joint']['ece_calibrated']:.3f} (temperature {report['temperature']:.3f})"
    )
    return 0
