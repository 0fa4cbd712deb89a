"""From frequencies and telemetry to fault probabilities and a fused decision.

Takes the analysed windows and the telemetry rows; hands on per-window diagnostics (signal,
telemetry, fused) and a scorecard against the truth.

The names below are loaded on first use, so importing one module of this stage does not
import the others (nor their dependencies)."""

from augerviz.exports import lazy_exports

_EXPORTS = {
    "evaluate": "evaluation",
    "expected_calibration_error": "evaluation",
    "COLUMNS": "database",
    "Database": "database",
    "DatabaseSpec": "database",
    "SENSOR_RANGE_M": "database",
    "bank_targets": "database",
    "build_database": "database",
    "joint_labels": "database",
    "model_constants": "database",
    "nominal_reference_table": "database",
    "observed_frequencies_hz": "database",
    "read_database": "database_file",
    "read_model_constants": "database_file",
    "sample_parameters": "database",
    "sensor_positions_m": "database",
    "split_rows": "database",
    "write_database": "database_file",
    "DECISION_PROBABILITY": "diagnosis",
    "Diagnostic": "diagnosis",
    "decide": "diagnosis",
    "fuse": "diagnosis",
    "HeuristicRules": "heuristics",
    "apply_heuristics": "heuristics",
    "InversionFit": "inversion",
    "InversionResult": "inversion",
    "invert": "inversion",
    "invert_condition": "inversion",
    "TelemetryDiagnosis": "limits",
    "TelemetryLimits": "limits",
    "TelemetryMonitor": "limits",
    "load_limits": "limits",
    "FEATURES": "networks",
    "FeatureMap": "networks",
    "JointClassifier": "networks",
    "JointPrediction": "networks",
    "MANIFEST_FILE": "networks",
    "NetworkBank": "networks",
    "StackedMLP": "networks",
    "WEIGHTS_FILE": "networks",
    "check_manifest": "networks",
    "default_assets_dir": "networks",
    "load_manifest": "networks",
    "load_networks": "networks",
    "save_networks": "networks",
    "softmax": "networks",
    "Chunk": "pipeline",
    "Pipeline": "pipeline",
    "RecordingSource": "pipeline",
    "Source": "pipeline",
    "SyntheticSource": "pipeline",
    "METHODS": "scorecard",
    "MethodScore": "scorecard",
    "score_timeline": "scorecard",
    "TrainedNetworks": "training",
    "TrainingConfig": "training",
    "presets": "training",
    "train_networks": "training",
    "training_manifest": "training",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
