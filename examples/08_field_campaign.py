"""A field campaign end to end: an NI TDMS export imported, then every recording diagnosed.

Run: ``.venv/bin/python examples/08_field_campaign.py``. Writes the bundled Devon Island jam
recording's LDV and telemetry as a data logger would (a TDMS file: group ``ldv`` with the NI
waveform properties, group ``telemetry``), imports it with ``augerviz.recording.tdms`` (what
``augerviz import tdms`` runs) and summarises it beside the original with the campaign's
per-recording row (what ``augerviz campaign`` writes, one row per file).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from nptdms import ChannelObject, TdmsWriter

from augerviz.diagnostics.campaign import CampaignSettings, campaign_row
from augerviz.recording.importers import ImportOptions
from augerviz.recording.reader import TELEMETRY_FIELDS, Recording
from augerviz.recording.tdms import import_tdms

BUNDLED = Path(__file__).resolve().parents[1] / "recordings" / "devon2006_jam.h5"


def export_tdms(recording: Path, path: Path) -> float:
    """The recording as a TDMS file; returns its sensor position (TDMS does not carry it)."""
    with Recording.open(recording) as rec, TdmsWriter(path) as writer:
        info, ldv = rec.info, rec.read_ldv()
        waveform = {"wf_increment": 1.0 / info.sample_rate_hz, "wf_start_offset": 0.0}
        writer.write_segment(
            [
                ChannelObject("ldv", name, ldv[:, j].astype(float), waveform)
                for j, name in enumerate(info.channel_names)
            ]
            + [
                ChannelObject("telemetry", name, getattr(rec.telemetry, name))
                for name in ("time_s", *TELEMETRY_FIELDS)
            ]
        )
        return info.sensor_position_m


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tdms = Path(tmp) / "devon_logger.tdms"
        sensor_m = export_tdms(BUNDLED, tdms)
        info = import_tdms(tdms, Path(tmp) / "devon_logger.h5", ImportOptions(sensor_m))
        print(f"imported {tdms.name}: {info.n_samples} samples at {info.sample_rate_hz:g} Hz")
        for path in (BUNDLED, Path(tmp) / "devon_logger.h5"):
            row = campaign_row(str(path), CampaignSettings())
            found = ", ".join(f"{c.condition} from {c.first_s:.0f} s" for c in row.conditions)
            print(f"{path.name}: {row.windows} windows, {found or 'nominal throughout'}")


if __name__ == "__main__":
    main()
