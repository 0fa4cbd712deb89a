"""The HDF5 v1 recording format and the ways into it.

Takes LDV samples, telemetry rows and (for synthetic runs) the truth; hands on validated
windows of LDV and telemetry to the signal path, whether written here, imported from CSV or
Universal File Format 58.

The names below are loaded on first use, so importing one module of this stage does not
import the others (nor their dependencies)."""

from augerviz.exports import lazy_exports

_EXPORTS = {
    "DEFAULT_TIME_TOLERANCE": "importers",
    "ImportOptions": "importers",
    "LdvSignals": "importers",
    "import_csv": "importers",
    "import_uff58": "uff58",
    "read_ldv_csv": "importers",
    "read_telemetry_csv": "importers",
    "read_uff58": "uff58",
    "RECORDINGS_ENV": "library",
    "SESSIONS_ENV": "library",
    "default_recordings_dir": "library",
    "default_sessions_dir": "library",
    "LiveRecordingWriter": "live",
    "DEFAULT_IDLE_TIMEOUT_S": "follower",
    "DEFAULT_POLL_S": "follower",
    "FollowSource": "follower",
    "Chunk": "source",
    "RecordingSource": "source",
    "Source": "source",
    "RecordingHeader": "header",
    "repair_recording": "repair",
    "Recording": "reader",
    "validate_recording": "reader",
    "DEFAULT_GEAR_TEETH": "types",
    "FORMAT_NAME": "types",
    "FORMAT_VERSION": "types",
    "LdvWindow": "types",
    "MAX_REPORTED_RUNS": "types",
    "NanGaps": "types",
    "RecordingInfo": "types",
    "TELEMETRY_FIELDS": "columns",
    "TRUTH_CONDITIONS": "columns",
    "Telemetry": "telemetry",
    "TelemetrySample": "telemetry",
    "Truth": "truth",
    "TruthState": "truth",
    "MAX_LDV_VALUES": "storage",
    "ValidationCancelled": "storage",
    "MIN_SAMPLE_RATE_HZ": "bounds",
    "MAX_SAMPLE_RATE_HZ": "bounds",
    "NanRunCounter": "validation",
    "load_header": "validation",
    "scan_block_rows": "validation",
    "DRILL_PROFILE_GROUP": "drill_profile",
    "PROFILE_UNITS": "drill_profile",
    "DrillProfile": "drill_profile",
    "load_profile": "drill_profile",
    "read_profile": "drill_profile",
    "write_profile": "drill_profile",
    "LDV_CHUNK_ROWS": "layout",
    "RecordingWriter": "writer",
    "write_recording": "writer",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
