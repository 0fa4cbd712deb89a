"""``augerviz info`` and ``augerviz import``: inspect and create recordings from the shell.

``info FILE.h5`` validates a recording (every sample) and prints its summary; ``import FORMAT
INPUT -o OUT.h5`` converts a CSV or UFF dataset-58 export. h5py and the recording modules are
imported inside the handlers, so other sub-commands start without them.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from augerviz.json_values import finite_or_none

__all__ = ["register"]

#: Telemetry columns summarised as ranges by ``info`` (column, label, unit).
_RANGES = (
    ("depth_m", "depth", "m"),
    ("auger_length_m", "auger length", "m"),
    ("rotation_speed_rpm", "rotation speed", "rpm"),
    ("auger_torque_Nm", "auger torque", "N·m"),
    ("bit_torque_Nm", "bit torque", "N·m"),
    ("downhole_force_N", "down-hole force", "N (+ = compression)"),
    ("rate_of_penetration_mm_s", "rate of penetration", "mm/s"),
)
_LISTED_RUNS = 5
#: ``import`` flags setting one drill-profile key (flag, key, unit).
_PROFILE_FLAGS = (
    ("--rated-auger-torque", "rated_auger_torque_nm", "N·m"),
    ("--rated-bit-torque", "rated_bit_torque_nm", "N·m"),
    ("--max-downhole-force", "max_downhole_force_n", "N"),
    ("--power-budget", "power_budget_w", "W"),
    ("--top-speed", "top_speed_rpm", "rpm"),
    ("--min-speed", "min_speed_rpm", "rpm"),
    ("--bit-diameter", "bit_diameter_m", "m"),
)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _teeth(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"gear teeth must be ≥ 1, got {value}")
    return value


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "info",
        help="validate a recording (.h5) and summarise it",
        description="Validate an augerviz recording, every LDV sample included, and print its "
        "summary: channels, rate, duration, telemetry ranges, NaN gaps and truth episodes. "
        "An invalid file gives one error line and exit code 2.",
    )
    p.add_argument("file", metavar="FILE.h5", help="recording to inspect")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument(
        "--repair",
        action="store_true",
        help="first make a live recording whose writer died a normal complete file",
    )
    p.set_defaults(handler=_info)

    q = sub.add_parser(
        "import",
        help="convert a CSV or UFF dataset-58 LDV export to a recording",
        description="Convert LDV data exported by modal-test equipment into an augerviz "
        "recording. csv: a time_s column plus one velocity column (m/s) per channel; uff58: "
        "universal-file dataset 58 time responses, one per channel. Telemetry comes from "
        "--telemetry (CSV with time_s and depth_m, auger_length_m, rotation_speed_rpm, "
        "auger_torque_Nm, bit_torque_Nm, downhole_force_N, rate_of_penetration_mm_s) or, "
        "without it, from the constants --depth, --length and --rpm.",
    )
    q.add_argument("format", choices=("csv", "uff58"), help="input format")
    q.add_argument("input", metavar="INPUT", help="exported file")
    q.add_argument("-o", "--output", metavar="OUT.h5", required=True, help="recording to write")
    q.add_argument(
        "--sensor-position",
        type=_finite,
        required=True,
        metavar="M",
        help="distance of the laser spot from the drill head, m",
    )
    q.add_argument("--telemetry", metavar="CSV", help="telemetry CSV on the LDV clock")
    q.add_argument("--depth", type=_finite, metavar="M", help="drill depth, m (constant)")
    q.add_argument("--length", type=_finite, metavar="M", help="auger length, m (constant)")
    q.add_argument("--rpm", type=_finite, help="rotation speed, rpm (constant)")
    q.add_argument("--title", help="recording title (default: the input file's name)")
    q.add_argument("--site", default="", help="where it was measured")
    q.add_argument("--gear-teeth", type=_teeth, default=90, metavar="Q", help="default 90")
    q.add_argument(
        "--velocity-scale",
        type=_finite,
        default=1.0,
        metavar="K",
        help="multiply the velocities by K to get m/s (e.g. 0.001 for mm/s)",
    )
    q.add_argument(
        "--channels",
        metavar="NAMES",
        help="uff58: comma-separated channel names replacing the direction-based ones",
    )
    q.add_argument(
        "--drill",
        metavar="PROFILE.json",
        help="drill profile (JSON: name, rated_auger_torque_nm, rated_bit_torque_nm, "
        "max_downhole_force_n, power_budget_w, top_speed_rpm, min_speed_rpm, bit_diameter_m); "
        "the flags below override its keys",
    )
    q.add_argument("--drill-name", metavar="NAME", help="drill profile: the drill's name")
    for flag, key, unit in _PROFILE_FLAGS:
        q.add_argument(flag, type=_finite, metavar=unit, dest=key, help=f"drill profile: {unit}")
    q.add_argument("--float64", action="store_true", help="store LDV as float64 (default f32)")
    q.add_argument("--json", action="store_true", help="print the written file's summary as JSON")
    q.set_defaults(handler=_import)


def _summary(recording: Any) -> dict[str, Any]:
    import numpy as np

    info, telemetry = recording.info, recording.telemetry
    ranges: dict[str, Any] = {}
    for name, _, _ in _RANGES:
        column = getattr(telemetry, name)
        valid = column[~np.isnan(column)]
        ranges[name] = [float(valid.min()), float(valid.max())] if valid.size else None

    def gaps(g: Any) -> dict[str, Any]:
        return {
            "nan_values": g.nan_values,
            "runs": g.run_count,
            "runs_s": [list(r) for r in g.runs_s],
        }

    episodes = None
    if recording.truth is not None:
        episodes = [
            {
                "start_s": start,
                "stop_s": stop,
                "condition": state.condition,
                "severity": state.severity,
                "location_m": finite_or_none(state.location_m),
            }
            for start, stop, state in recording.truth.episodes(info.end_time_s)
        ]
    return {
        "path": info.path,
        "title": info.title,
        "site": info.site,
        "gear_teeth": info.gear_teeth,
        "sample_rate_hz": info.sample_rate_hz,
        "channel_names": list(info.channel_names),
        "ldv_dtype": info.ldv_dtype,
        "sensor_position_m": info.sensor_position_m,
        "start_time_s": info.start_time_s,
        "n_samples": info.n_samples,
        "duration_s": info.duration_s,
        "telemetry_rows": info.telemetry_rows,
        "telemetry_span_s": [float(telemetry.time_s[0]), float(telemetry.time_s[-1])],
        "telemetry_ranges": ranges,
        "ldv_dropouts": gaps(info.ldv_dropouts),
        "telemetry_gaps": {k: gaps(g) for k, g in info.telemetry_gaps.items() if g.any},
        "truth_episodes": episodes,
        "complete": info.complete,
        "drill_profile": None if info.drill_profile is None else info.drill_profile.to_dict(),
    }


def _runs_text(runs_s: list[list[float]], total: int) -> str:
    shown = ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in runs_s[:_LISTED_RUNS])
    return shown + (f", … ({total - _LISTED_RUNS} more)" if total > _LISTED_RUNS else "")


def _print_summary(s: dict[str, Any]) -> None:
    print(f"{s['path']}: augerviz recording")
    print(f"  title            {s['title']}")
    print(f"  site             {s['site']}")
    print(
        f"  LDV              {len(s['channel_names'])} channel(s) {', '.join(s['channel_names'])}"
        f" ({s['ldv_dtype']}), {s['sample_rate_hz']:g} Hz"
    )
    print(
        f"  duration         {s['duration_s']:.3f} s ({s['n_samples']} samples) from "
        f"{s['start_time_s']:g} s"
    )
    print(f"  sensor position  {s['sensor_position_m']:g} m from the drill head")
    print(f"  gear teeth       {s['gear_teeth']}")
    _print_profile(s["drill_profile"])
    if not s["complete"]:
        print("  status           incomplete: being written live, or its writer stopped")
    t0, t1 = s["telemetry_span_s"]
    print(f"  telemetry        {s['telemetry_rows']} rows, {t0:g}–{t1:g} s")
    for name, label, unit in _RANGES:
        r = s["telemetry_ranges"][name]
        print(f"    {label:<20} {'missing' if r is None else f'{r[0]:g} – {r[1]:g} {unit}'}")
    d = s["ldv_dropouts"]
    if d["nan_values"]:
        print(
            f"  LDV dropouts     {d['nan_values']} NaN values in {d['runs']} run(s): "
            + _runs_text(d["runs_s"], d["runs"])
        )
    else:
        print("  LDV dropouts     none")
    if not s["telemetry_gaps"]:
        print("  telemetry gaps   none")
    for name, g in s["telemetry_gaps"].items():
        print(
            f"  telemetry gaps   {name}: {g['nan_values']} NaN row(s) in {g['runs']} run(s): "
            + _runs_text(g["runs_s"], g["runs"])
        )
    episodes = s["truth_episodes"]
    if episodes is None:
        print("  truth            none")
        return
    print(f"  truth            {len(episodes)} episode(s)")
    for e in episodes:
        where = "" if e["location_m"] is None else f" at {e['location_m']:g} m"
        print(
            f"    {e['start_s']:.3f}–{e['stop_s']:.3f} s  {e['condition']}"
            f" (severity {e['severity']:.2f}){where}"
        )


def _print_profile(profile: dict[str, Any] | None) -> None:
    if profile is None:
        print("  drill profile    none (no absolute telemetry limit is known)")
        return
    from augerviz.recording.drill_profile import PROFILE_UNITS

    print(f"  drill profile    {profile['name']}")
    for key, unit in PROFILE_UNITS.items():
        value = profile.get(key)
        label = key.rsplit("_", 1)[0].replace("_", " ")
        print(f"    {label:<20} {'unknown' if value is None else f'{value:g} {unit}'}")


def _profile_of(args: argparse.Namespace) -> Any:
    """The drill profile of ``import``: ``--drill`` then the flags, or None without either."""
    from augerviz.errors import InputError
    from augerviz.recording.drill_profile import DrillProfile, load_profile

    flags = {key: getattr(args, key) for _, key, _ in _PROFILE_FLAGS}
    given = {k: v for k, v in flags.items() if v is not None}
    if args.drill is not None:
        profile = load_profile(args.drill)
        if args.drill_name is not None:
            given["name"] = args.drill_name
        try:
            return profile.with_values(**given)
        except InputError as exc:
            raise InputError(f"{args.drill}: {exc}") from None
    if args.drill_name is None:
        if given:
            raise InputError(
                f"{sorted(given)}: a drill profile needs a name (--drill-name or --drill)"
            )
        return None
    return DrillProfile(name=args.drill_name, **given)


def _info(args: argparse.Namespace) -> int:
    from augerviz.recording.reader import Recording

    if args.repair:
        from augerviz.cli.live import repair

        repair(args.file)
    with Recording.open(args.file) as recording:
        summary = _summary(recording)
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        _print_summary(summary)
    return 0


def _import(args: argparse.Namespace) -> int:
    from dataclasses import replace

    import numpy as np

    from augerviz.cli.interrupts import checkpoint, deferred, staged
    from augerviz.errors import InputError
    from augerviz.recording.importers import ImportOptions, import_csv
    from augerviz.recording.uff58 import import_uff58

    options = ImportOptions(
        sensor_position_m=args.sensor_position,
        telemetry_csv=args.telemetry,
        depth_m=args.depth,
        auger_length_m=args.length,
        rotation_speed_rpm=args.rpm,
        title=args.title,
        site=args.site,
        gear_teeth=args.gear_teeth,
        ldv_dtype=np.float64 if args.float64 else np.float32,
        drill_profile=_profile_of(args),
    )
    if Path(args.input).resolve() == Path(args.output).resolve():
        raise InputError(f"{args.output}: the output would overwrite the input")
    if args.format == "csv" and args.channels is not None:
        raise InputError("--channels is for uff58; a CSV names its channels in its header")
    names = None if args.channels is None else [n.strip() for n in args.channels.split(",")]
    # A signal stops at the next chunk; the output is published only when complete.
    with deferred(), staged(Path(args.output)) as stage:
        if args.format == "csv":
            info = import_csv(
                args.input,
                stage,
                options,
                velocity_scale=args.velocity_scale,
                progress=lambda done, total: checkpoint(),
            )
        else:
            info = import_uff58(
                args.input, stage, options, channel_names=names, velocity_scale=args.velocity_scale
            )
    info = replace(info, path=str(args.output))
    if args.json:
        record = {
            "path": info.path,
            "sample_rate_hz": info.sample_rate_hz,
            "channel_names": list(info.channel_names),
            "n_samples": info.n_samples,
            "duration_s": info.duration_s,
            "start_time_s": info.start_time_s,
            "telemetry_rows": info.telemetry_rows,
            "ldv_dropout_values": info.ldv_dropouts.nan_values,
            "drill_profile": None if info.drill_profile is None else info.drill_profile.to_dict(),
        }
        print(json.dumps(record))
    else:
        print(
            f"wrote {info.path}: {info.n_channels} channel(s) {', '.join(info.channel_names)}, "
            f"{info.n_samples} samples at {info.sample_rate_hz:g} Hz ({info.duration_s:.3f} s), "
            f"{info.telemetry_rows} telemetry rows"
        )
    return 0
