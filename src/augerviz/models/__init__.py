"""The structural dynamic models of the auger tube (Sec. III of the paper).

Takes a drill state (length, depth, κD, supports, a condition and its severity and location);
hands on natural frequencies, mode shapes and what the LDV at the head can see of them.

The names below are loaded on first use, so importing one module of this stage does not
import the others (nor their dependencies)."""

from augerviz.exports import lazy_exports

_EXPORTS = {
    "BeamBatch": "beam",
    "omega_scale_rad_per_s": "beam",
    "Calibration": "calibration",
    "Table1Fit": "calibration",
    "calibrate": "calibration",
    "calibrate_foundation": "calibration",
    "calibrate_supports": "calibration",
    "fit_foundation_to_mode1": "calibration",
    "CharacteristicSystem": "characteristic",
    "characteristic_determinant": "characteristic",
    "characteristic_matrix": "characteristic",
    "base_frequencies_hz": "closedform",
    "eq5_residual": "closedform",
    "support_numbers": "closedform",
    "DEPTH_NODE_MAX_STEP_M": "depth_nodes",
    "depth_bracket": "depth_nodes",
    "depth_nodes_mm": "depth_nodes",
    "CHOKING_MASS_GAIN": "faults",
    "CHOKING_STIFFENING": "faults",
    "CONDITIONS": "faults",
    "condition_name": "faults",
    "CORKSCREW_MAX_TENSION_N": "faults",
    "Condition": "faults",
    "DrillState": "faults",
    "HARD_MATERIAL_MAX_LOAD_N": "faults",
    "LOCATED_CONDITIONS": "faults",
    "batch_frequencies_hz": "faults",
    "beam_batch": "faults",
    "frequencies_from_alphas": "faults",
    "natural_frequencies_hz": "faults",
    "severity_from_spring": "faults",
    "spring_from_severity": "faults",
    "state_batch": "faults",
    "STATIONARY_MODES_HZ": "measurements",
    "TABLE1": "measurements",
    "Table1Row": "measurements",
    "ModeSet": "modes",
    "OBSERVED_THRESHOLD": "modes",
    "ObservedModes": "modes",
    "mode_set": "modes",
    "mode_values": "modes",
    "null_vectors": "modes",
    "observability": "modes",
    "observed_modes": "modes",
    "seen_frequencies": "modes",
    "DEFAULT_SCAN": "roots",
    "Scan": "roots",
    "ROOT_SCAN": "roots",
    "ROOT_SCAN_ENV": "roots",
    "ScanResult": "roots",
    "compiled_determinant": "roots",
    "mode_count": "roots",
    "natural_alphas": "roots",
    "scan_roots": "roots",
    "unstable_modes": "roots",
    "fundamental_matrix": "transfer",
    "impulse_functions": "transfer",
    "AugerTube": "tube",
    "DEFAULT_TUBE": "tube",
    "PAPER_BS_NM_PER_RAD": "tube",
    "PAPER_KD_N_PER_M2": "tube",
    "PAPER_KS_N_PER_M": "tube",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
