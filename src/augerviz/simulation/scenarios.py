"""Drilling scenarios: what the synthetic generator turns into a recording.

A scenario is an auger (length steps as strings are added), a rotation-speed profile, a
nominal rate of penetration from a starting depth, the LDV sensor position, and fault
episodes (onset, ramp, duration, severity, location). It is plain data: a frozen dataclass,
loadable from JSON (same field names), validated with one clear error per problem.

The shipped library (:data:`LIBRARY`) reproduces the paper's field tests (Sec. IV):
``devon2006_jam``, ``jpl2007_blind``, ``devon2008_campaign`` and ``fault_tour`` (all six
faults), and ``independent_tour`` (all six faults written by the second spectral model,
:mod:`augerviz.simulation.spectral_models`, so that tests and benchmarks do not all come from
the generator the methods were tuned on). Sample rate and durations keep ``recordings/``
under 25 MB: 1 kHz, 3 channels, float32 with the mantissa rounded to 16 bits (far below the
noise), 4–10 minutes each.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from itertools import pairwise
from pathlib import Path
from typing import Any

from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS
from augerviz.models.tube import DEFAULT_TUBE, PAPER_KD_N_PER_M2
from augerviz.recording.bounds import check_sample_rate
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.storage import MAX_CHANNELS

__all__ = [
    "LIBRARY",
    "MAX_DURATION_S",
    "MAX_SEED",
    "MAX_SYNTHESIS_RATE_HZ",
    "SYNTHETIC_DRILL",
    "FaultEpisode",
    "Scenario",
    "check_seed",
    "load_scenario",
]

#: Longest scenario: one day (3 channels at 1 kHz: 1 GB of float32).
MAX_DURATION_S = 86_400.0
#: Fastest synthetic sample rate: a 2 s block of 3 channels at 100 kHz is ~5 MB per array.
MAX_SYNTHESIS_RATE_HZ = 100_000.0
#: Largest seed (numpy's generators take any integer in 0 … 2⁶⁴ − 1).
MAX_SEED = 2**64 - 1


def check_seed(seed: object, what: str = "seed") -> int:
    """``seed`` as an int in ``0 … MAX_SEED`` (else :class:`InputError`)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"{what} = {seed!r} must be an integer between 0 and 2**64 - 1")
    return seed


@dataclass(frozen=True)
class FaultEpisode:
    """One fault: it ramps linearly from 0 at ``onset_s`` to ``severity`` over ``ramp_s``,
    holds, and clears at ``onset_s + duration_s``. ``location_m`` (from the drill head)
    applies to binding and jamming (``None``: just below the ground surface)."""

    condition: str
    onset_s: float
    duration_s: float
    severity: float
    ramp_s: float = 0.0
    location_m: float | None = None

    def severity_at(self, time_s: float) -> float:
        """Severity at ``time_s`` (0 outside the episode)."""
        if not self.onset_s <= time_s < self.onset_s + self.duration_s:
            return 0.0
        if self.ramp_s <= 0:
            return self.severity
        return self.severity * min(1.0, (time_s - self.onset_s) / self.ramp_s)


#: The drill our generator (:mod:`augerviz.simulation.synthesis`) simulates, as a profile: the
#: DAME drill's 100 W power budget (Sec. II) and 45 rpm top test speed (Fig. 4), the rated
#: auger torque that power gives at that speed (21 N·m), the generator's nominal bit torque
#: and down-hole force doubled and +120 N (10 N·m, 300 N), a quarter of the slowest field-test
#: speed (5 rpm) and the bore the flutes sweep (Table 2). Written into every synthetic
#: recording; a real drill's recordings bring their own.
SYNTHETIC_DRILL = DrillProfile(
    name="augerviz synthetic DAME drill",
    rated_auger_torque_nm=21.0,
    rated_bit_torque_nm=10.0,
    max_downhole_force_n=300.0,
    power_budget_w=100.0,
    top_speed_rpm=45.0,
    min_speed_rpm=5.0,
    bit_diameter_m=round(DEFAULT_TUBE.bore_diameter_m, 5),
)


@dataclass(frozen=True)
class Scenario:
    """A drilling run to synthesise (SI units; times from the start of the recording)."""

    name: str
    title: str
    site: str
    duration_s: float
    #: ``(time_s, auger_length_m)`` steps: the length from each time on.
    auger_length_m: tuple[tuple[float, float], ...]
    depth_start_m: float
    rate_of_penetration_mm_s: float
    #: ``(time_s, rpm)`` points of a piecewise-linear commanded rotation speed.
    rotation_speed_rpm: tuple[tuple[float, float], ...]
    episodes: tuple[FaultEpisode, ...] = ()
    sensor_position_m: float = 0.25
    sample_rate_hz: float = 1000.0
    kd_n_per_m2: float = PAPER_KD_N_PER_M2
    gear_teeth: int = 90
    seed: int = 0
    modal_velocity_m_per_s: float = 2e-4
    gear_velocity_m_per_s: float = 3e-4
    noise_velocity_m_per_s: float = 2e-5
    damping_ratio: float = 0.015
    channel_names: tuple[str, ...] = ("lateral_x", "lateral_y", "axial")
    #: Telemetry dropouts ``(start_s, stop_s)``: rows inside are NaN (tests, degraded mode).
    telemetry_gaps_s: tuple[tuple[float, float], ...] = field(default=())
    #: LDV dropouts ``(start_s, stop_s)``: samples inside are NaN.
    ldv_dropouts_s: tuple[tuple[float, float], ...] = field(default=())
    #: ``"generator"`` (our frequency-domain synthesis) or ``"independent"`` (the second
    #: spectral model, :mod:`augerviz.simulation.spectral_models`).
    spectral_model: str = "generator"
    #: The drill written into the recording's ``/drill_profile`` (None: none written).
    drill_profile: DrillProfile | None = SYNTHETIC_DRILL

    def __post_init__(self) -> None:
        def bad(problem: str) -> InputError:
            return InputError(f"scenario {self.name!r}: {problem}")

        positive = (
            ("duration_s", self.duration_s),
            ("sample_rate_hz", self.sample_rate_hz),
            ("modal_velocity_m_per_s", self.modal_velocity_m_per_s),
            ("damping_ratio", self.damping_ratio),
        )
        for name, value in positive:
            if not (math.isfinite(value) and value > 0):
                raise bad(f"{name} = {value!r} must be a finite number > 0")
        if self.spectral_model not in ("generator", "independent"):
            raise bad(
                f"spectral_model = {self.spectral_model!r} must be 'generator' or 'independent'"
            )
        if self.duration_s > MAX_DURATION_S:
            raise bad(
                f"duration_s = {self.duration_s:g} s is longer than one day ({MAX_DURATION_S:g} s)"
            )
        if self.sample_rate_hz > MAX_SYNTHESIS_RATE_HZ:
            raise bad(
                f"sample_rate_hz = {self.sample_rate_hz:g} Hz is above the synthesiser's "
                f"{MAX_SYNTHESIS_RATE_HZ:g} Hz"
            )
        try:
            check_sample_rate(self.sample_rate_hz, "sample_rate_hz")
            check_seed(self.seed)
        except InputError as exc:
            raise bad(str(exc)) from None
        if not 1 <= len(self.channel_names) <= MAX_CHANNELS:
            raise bad(f"channel_names must list 1 to {MAX_CHANNELS} channels")
        if not self.auger_length_m or any(length <= 0 for _, length in self.auger_length_m):
            raise bad("auger_length_m needs (time_s, length_m) steps with length > 0")
        if not self.rotation_speed_rpm or any(r < 0 for _, r in self.rotation_speed_rpm):
            raise bad("rotation_speed_rpm needs (time_s, rpm) points with rpm ≥ 0")
        if self.depth_start_m < 0 or self.depth_start_m > self.length_at(0.0):
            raise bad(f"depth_start_m = {self.depth_start_m} must lie within the auger")
        if self.rate_of_penetration_mm_s < 0:
            raise bad("rate_of_penetration_mm_s must be ≥ 0")
        if not 0 <= self.sensor_position_m <= min(length for _, length in self.auger_length_m):
            raise bad(f"sensor_position_m = {self.sensor_position_m} must lie on the auger")
        for e in self.episodes:
            if e.condition not in CONDITIONS[1:]:
                raise bad(f"episode condition {e.condition!r} is not one of {CONDITIONS[1:]}")
            if not 0 <= e.severity <= 1:
                raise bad(f"episode {e.condition} severity {e.severity} is outside 0–1")
            if e.duration_s <= 0 or e.onset_s < 0 or e.ramp_s < 0:
                raise bad(f"episode {e.condition}: onset ≥ 0, duration > 0, ramp ≥ 0 required")
            if e.location_m is not None and e.condition not in LOCATED_CONDITIONS:
                raise bad(f"episode {e.condition}: location applies to binding or jamming")
        ends = sorted((e.onset_s, e.onset_s + e.duration_s) for e in self.episodes)
        for (_, end), (start, _) in pairwise(ends):
            if start < end:
                raise bad("fault episodes overlap; one fault at a time")

    def length_at(self, time_s: float) -> float:
        """Auger length in force at ``time_s``."""
        length = self.auger_length_m[0][1]
        for t, value in self.auger_length_m:
            if time_s >= t:
                length = value
        return length

    def commanded_rpm_at(self, time_s: float) -> float:
        """Piecewise-linear commanded rotation speed."""
        points = sorted(self.rotation_speed_rpm)
        if time_s <= points[0][0]:
            return points[0][1]
        for (t0, r0), (t1, r1) in pairwise(points):
            if t0 <= time_s <= t1:
                return r0 + (r1 - r0) * (time_s - t0) / max(t1 - t0, 1e-12)
        return points[-1][1]

    def episode_at(self, time_s: float) -> FaultEpisode | None:
        for e in self.episodes:
            if e.onset_s <= time_s < e.onset_s + e.duration_s:
                return e
        return None

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2)


def _tuples(value: Any) -> tuple[tuple[float, float], ...]:
    return tuple((float(a), float(b)) for a, b in value)


def scenario_from_mapping(data: Mapping[str, Any], origin: str) -> Scenario:
    """A :class:`Scenario` from a JSON-like mapping; unknown keys are an error."""
    known = {f.name for f in fields(Scenario)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(f"{origin}: unknown scenario field(s) {', '.join(unknown)}")
    try:
        values = dict(data)
        for key in ("auger_length_m", "rotation_speed_rpm", "telemetry_gaps_s", "ldv_dropouts_s"):
            if key in values:
                values[key] = _tuples(values[key])
        if "channel_names" in values:
            values["channel_names"] = tuple(values["channel_names"])
        values["episodes"] = tuple(FaultEpisode(**e) for e in values.get("episodes", ()))
        if values.get("drill_profile") is not None:
            values["drill_profile"] = DrillProfile.from_mapping(
                values["drill_profile"], f"{origin}: drill_profile"
            )
        return Scenario(**values)
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError(f"{origin}: not a valid scenario ({exc})") from None


def load_scenario(name_or_path: str) -> Scenario:
    """A library scenario by name, or a ``scenario.json`` file."""
    if name_or_path in LIBRARY:
        return LIBRARY[name_or_path]
    path = Path(name_or_path)
    if not path.exists():
        raise InputError(
            f"{name_or_path}: neither a scenario name ({', '.join(LIBRARY)}) nor a file"
        )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: cannot read scenario JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: scenario JSON must be an object")
    data.setdefault("name", path.stem)
    return scenario_from_mapping(data, str(path))


def _library() -> dict[str, Scenario]:
    jam = Scenario(
        name="devon2006_jam",
        title="Devon Island 2006: a jam at L′ = 1.05 m from the head, drilling 2.72–2.82 m deep",
        site="Haughton Crater Research Station, Devon Island",
        duration_s=240.0,
        auger_length_m=((0.0, 3.75),),
        depth_start_m=2.72,
        rate_of_penetration_mm_s=0.4,
        rotation_speed_rpm=((0.0, 20.0),),
        episodes=(
            FaultEpisode("jamming", onset_s=150.0, duration_s=70.0, severity=0.8, location_m=1.05),
        ),
        sensor_position_m=0.3,
        seed=2006,
    )
    jpl = Scenario(
        name="jpl2007_blind",
        title="JPL 2007 blind test: nominal, hard material, bit inclusion",
        site="Jet Propulsion Laboratory, Pasadena",
        duration_s=360.0,
        auger_length_m=((0.0, 2.0),),
        depth_start_m=0.45,
        rate_of_penetration_mm_s=0.5,
        # Speed steps between 22 and 25 rpm (the paper: 20–25 rpm); within a window the
        # speed is steady, so the notches sit on the harmonics.
        rotation_speed_rpm=(
            (0.0, 22.0),
            (120.0, 22.0),
            (122.0, 25.0),
            (240.0, 25.0),
            (242.0, 24.0),
        ),
        episodes=(
            FaultEpisode(
                "hard_material", onset_s=100.0, duration_s=110.0, severity=0.75, ramp_s=20.0
            ),
            FaultEpisode("bit_inclusion", onset_s=240.0, duration_s=100.0, severity=0.95),
        ),
        sensor_position_m=0.3,
        seed=2007,
    )
    campaign = Scenario(
        name="devon2008_campaign",
        title="Devon Island 2008: a run to 2 m with several faults",
        site="Haughton Crater Research Station, Devon Island",
        duration_s=600.0,
        auger_length_m=((0.0, 2.5),),
        depth_start_m=1.7,
        rate_of_penetration_mm_s=0.55,
        rotation_speed_rpm=((0.0, 20.0), (300.0, 20.0), (302.0, 19.0)),
        episodes=(
            FaultEpisode("choking", onset_s=80.0, duration_s=130.0, severity=0.8, ramp_s=40.0),
            FaultEpisode("binding", onset_s=290.0, duration_s=90.0, severity=0.8, location_m=0.95),
            FaultEpisode(
                "corkscrewing", onset_s=450.0, duration_s=100.0, severity=0.9, ramp_s=10.0
            ),
        ),
        sensor_position_m=0.25,
        seed=2008,
    )
    tour = Scenario(
        name="fault_tour",
        title="All six faults, one after another (training)",
        site="synthetic",
        duration_s=600.0,
        auger_length_m=((0.0, 1.5),),
        depth_start_m=0.5,
        rate_of_penetration_mm_s=0.3,
        rotation_speed_rpm=((0.0, 20.0),),
        episodes=(
            FaultEpisode("binding", onset_s=40.0, duration_s=60.0, severity=0.8, location_m=1.2),
            FaultEpisode("choking", onset_s=130.0, duration_s=70.0, severity=0.8, ramp_s=20.0),
            FaultEpisode("bit_inclusion", onset_s=230.0, duration_s=60.0, severity=0.9),
            FaultEpisode("jamming", onset_s=320.0, duration_s=60.0, severity=0.8, location_m=1.1),
            FaultEpisode(
                "hard_material", onset_s=410.0, duration_s=70.0, severity=0.8, ramp_s=15.0
            ),
            FaultEpisode("corkscrewing", onset_s=510.0, duration_s=60.0, severity=0.9),
        ),
        sensor_position_m=0.25,
        seed=42,
    )
    independent = Scenario(
        name="independent_tour",
        title="All six faults by the independent spectral model (tests, benchmarks)",
        site="synthetic (second spectral model)",
        duration_s=600.0,
        auger_length_m=((0.0, 2.0),),
        depth_start_m=0.6,
        rate_of_penetration_mm_s=0.3,
        rotation_speed_rpm=((0.0, 24.0), (300.0, 24.0), (330.0, 30.0)),
        episodes=(
            FaultEpisode("binding", onset_s=40.0, duration_s=60.0, severity=0.8, location_m=1.6),
            FaultEpisode("choking", onset_s=130.0, duration_s=70.0, severity=0.8, ramp_s=20.0),
            FaultEpisode("bit_inclusion", onset_s=230.0, duration_s=60.0, severity=0.9),
            FaultEpisode("jamming", onset_s=320.0, duration_s=60.0, severity=0.8, location_m=1.5),
            FaultEpisode(
                "hard_material", onset_s=410.0, duration_s=70.0, severity=0.8, ramp_s=15.0
            ),
            FaultEpisode("corkscrewing", onset_s=510.0, duration_s=60.0, severity=0.9),
        ),
        sensor_position_m=0.3,
        seed=909,
        spectral_model="independent",
    )
    return {s.name: s for s in (jam, jpl, campaign, tour, independent)}


#: The shipped scenario library, rebuilt into ``recordings/`` by ``augerviz simulate --all``.
LIBRARY: dict[str, Scenario] = _library()
