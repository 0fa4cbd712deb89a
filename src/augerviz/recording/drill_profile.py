"""The drill profile: which drill a recording came from, and what that drill is rated for.

Optional metadata of the v1 format: the group ``/drill_profile`` and its attributes (``name``
and one number per rating, its unit in its name). A file
without the group is valid and says nothing about its drill; the telemetry system then takes
no absolute limit from any drill (:mod:`augerviz.diagnostics.limits`).

======================  ======  =====================================================
attribute               unit    rule
======================  ======  =====================================================
name                    —       required; non-empty UTF-8, ≤ 200 characters
rated_auger_torque_nm   N·m     optional; finite, > 0
rated_bit_torque_nm     N·m     optional; finite, > 0
max_downhole_force_n    N       optional; finite, > 0 (compression on the bit)
power_budget_w          W       optional; finite, > 0 (rotary power)
top_speed_rpm           rpm     optional; finite, > 0
min_speed_rpm           rpm     optional; finite, ≥ 0, < top_speed_rpm
bit_diameter_m          m       optional; finite, > 0, ≤ 1
======================  ======  =====================================================

A JSON profile file (``augerviz import --drill PROFILE.json``) is one object with the same
keys. Every problem is one :class:`~augerviz.errors.InputError` line naming the key.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from augerviz.errors import InputError
from augerviz.recording.storage import check_attribute_size

__all__ = [
    "DRILL_PROFILE_GROUP",
    "PROFILE_UNITS",
    "DrillProfile",
    "load_profile",
    "read_profile",
    "write_profile",
]

#: The HDF5 group that holds the profile's attributes.
DRILL_PROFILE_GROUP = "drill_profile"
#: Each numeric attribute's unit (its name ends in it).
PROFILE_UNITS: dict[str, str] = {
    "rated_auger_torque_nm": "N·m",
    "rated_bit_torque_nm": "N·m",
    "max_downhole_force_n": "N",
    "power_budget_w": "W",
    "top_speed_rpm": "rpm",
    "min_speed_rpm": "rpm",
    "bit_diameter_m": "m",
}
_MAX_NAME = 200
_MAX_BIT_DIAMETER_M = 1.0


@dataclass(frozen=True)
class DrillProfile:
    """A drill's name and ratings (None: not known). Checked on construction."""

    name: str
    rated_auger_torque_nm: float | None = None
    rated_bit_torque_nm: float | None = None
    max_downhole_force_n: float | None = None
    power_budget_w: float | None = None
    top_speed_rpm: float | None = None
    min_speed_rpm: float | None = None
    bit_diameter_m: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or "\x00" in self.name:
            raise InputError(f"drill profile name {self.name!r}: must be non-empty text")
        if len(self.name) > _MAX_NAME:
            raise InputError(f"drill profile name: longer than {_MAX_NAME} characters")
        for key, unit in PROFILE_UNITS.items():
            value = getattr(self, key)
            if value is None:
                continue
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            ok = ok and math.isfinite(value)
            low_ok = ok and (value >= 0 if key == "min_speed_rpm" else value > 0)
            if not low_ok:
                rule = "≥ 0" if key == "min_speed_rpm" else "> 0"
                raise InputError(
                    f"drill profile {key} = {value!r}: must be a finite number {rule} ({unit})"
                )
            object.__setattr__(self, key, float(value))
        if self.bit_diameter_m is not None and self.bit_diameter_m > _MAX_BIT_DIAMETER_M:
            raise InputError(
                f"drill profile bit_diameter_m = {self.bit_diameter_m:g}: must be ≤ "
                f"{_MAX_BIT_DIAMETER_M:g} m"
            )
        lo, hi = self.min_speed_rpm, self.top_speed_rpm
        if lo is not None and hi is not None and lo >= hi:
            raise InputError(
                f"drill profile min_speed_rpm = {lo:g}: must be below top_speed_rpm = {hi:g}"
            )

    @classmethod
    def from_mapping(cls, data: Any, where: str = "drill profile") -> DrillProfile:
        """A profile from a JSON-like mapping (unknown keys refused, naming ``where``)."""
        if not isinstance(data, dict):
            raise InputError(f"{where}: must be a JSON object of profile keys")
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise InputError(f"{where}: unknown key(s) {unknown}; known: {known}")
        if "name" not in data:
            raise InputError(f"{where}: missing key 'name'")
        try:
            return cls(**data)
        except (InputError, TypeError) as exc:
            raise InputError(f"{where}: {exc}") from None

    def with_values(self, **values: Any) -> DrillProfile:
        """This profile with the given keys replaced (None values are ignored)."""
        return replace(self, **{k: v for k, v in values.items() if v is not None})

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def known(self) -> dict[str, float]:
        """The ratings this profile states."""
        return {k: v for k, v in asdict(self).items() if k != "name" and v is not None}


def load_profile(path: str | Path) -> DrillProfile:
    """Read a JSON profile file (one line naming the file and the key on any problem)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise InputError(f"{path}: cannot read the drill profile ({exc})") from None
    return DrillProfile.from_mapping(data, str(path))


def write_profile(f: h5py.File, profile: DrillProfile) -> None:
    """Store ``profile`` as the ``/drill_profile`` group of an open file."""
    group = f.require_group(DRILL_PROFILE_GROUP)
    group.attrs["name"] = profile.name
    for key, value in profile.known().items():
        group.attrs[key] = np.float64(value)


def _scalar(value: Any) -> Any:
    if isinstance(value, np.ndarray) and value.shape in ((), (1,)):
        return value.reshape(()).item()
    return value.item() if isinstance(value, np.generic) else value


def read_profile(f: h5py.File) -> DrillProfile | None:
    """The ``/drill_profile`` group of an open file (None without it), validated."""
    if DRILL_PROFILE_GROUP not in f:
        return None
    group = f[DRILL_PROFILE_GROUP]
    where = f"/{DRILL_PROFILE_GROUP}"
    if not isinstance(group, h5py.Group):
        raise InputError(f"{where} must be a group")
    values: dict[str, Any] = {}
    for key in ("name", *PROFILE_UNITS):
        if key not in group.attrs:
            continue
        check_attribute_size(group, key, where)
        value = _scalar(group.attrs[key])
        if isinstance(value, bytes):
            try:
                value = value.decode("utf-8")
            except UnicodeDecodeError:
                raise InputError(f"{where} attribute '{key}' is not UTF-8 text") from None
        if key != "name" and not isinstance(value, int | float):
            raise InputError(f"{where} attribute '{key}' must be a number, got {value!r}")
        values[key] = value
    if "name" not in values:
        raise InputError(f"{where}: missing attribute 'name'")
    try:
        return DrillProfile(**values)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
