"""Processing of measured signals: gear-mesh harmonics, spectra, natural-frequency picks.

Takes an LDV window with the telemetry rpm and depth; hands on the first two natural
frequencies the laser sees, with the rule that chose them.

The names below are loaded on first use, so importing one module of this stage does not
import the others (nor their dependencies)."""

from augerviz.exports import lazy_exports

_EXPORTS = {
    "DEFAULT_WINDOW_S": "analysis",
    "DrillReading": "drill_reading",
    "WindowAnalysis": "analysis",
    "analyse_window": "analysis",
    "drill_reading": "drill_reading",
    "search_ranges_hz": "search_ranges",
    "CrossSpectrum": "crossspectrum",
    "cross_spectrum": "crossspectrum",
    "DEFAULT_GEAR_TEETH": "harmonics",
    "DEFAULT_HALF_WIDTH_HZ": "harmonics",
    "DEFAULT_MAX_FREQUENCY_HZ": "harmonics",
    "DEFAULT_RIPPLE_DB": "harmonics",
    "FILTER_ORDER": "harmonics",
    "FilteredWindow": "harmonics",
    "HarmonicFilter": "harmonics",
    "MAX_HARMONICS": "harmonics",
    "NotchPlan": "harmonics",
    "filter_window": "harmonics",
    "gear_mesh_signal": "harmonics",
    "mesh_frequency_hz": "harmonics",
    "mesh_harmonics_hz": "harmonics",
    "notch_sos": "harmonics",
    "remove_harmonics": "harmonics",
    "DEFAULT_METHOD": "identification",
    "METHODS": "identification",
    "ModalIdentification": "identification",
    "ModeEstimate": "identification",
    "identify_modes": "identification",
    "ModePrior": "mode_prior",
    "mode_prior": "mode_prior",
    "OrderTrack": "order_tracking",
    "mesh_phase_rad": "order_tracking",
    "subtract_orders": "order_tracking",
    "DEFAULT_THRESHOLD_FRACTION": "peaks",
    "ModePick": "peaks",
    "PeakPick": "peaks",
    "pick_natural_frequencies": "peaks",
    "Resonance": "resonance",
    "fit_resonance": "resonance",
    "MIN_RUN_S": "rotation",
    "RotationRun": "rotation",
    "rotation_runs": "rotation",
    "rpm_per_sample": "rotation",
    "DEFAULT_OVERLAP": "spectrum",
    "DEFAULT_RESOLUTION_HZ": "spectrum",
    "Spectrum": "spectrum",
    "averaged_spectrum": "spectrum",
    "combine_amplitudes": "spectrum",
    "decimate_for_band": "spectrum",
    "design_grid_hz": "spectrum",
    "fill_dropouts": "spectrum",
    "select_channels": "spectrum",
    "zero_phase_filter": "spectrum",
    "DEFAULT_MAX_BINS": "spectrogram",
    "DEFAULT_MAX_COLUMNS": "spectrogram",
    "DEFAULT_SPECTROGRAM_RESOLUTION_HZ": "spectrogram",
    "MAX_HARMONIC_ORDERS": "spectrogram",
    "CampbellMap": "spectrogram",
    "Spectrogram": "spectrogram",
    "SpectrogramBuilder": "spectrogram",
    "campbell_map": "spectrogram",
    "harmonic_tracks_hz": "spectrogram",
    "segment_length": "spectrogram",
    "spectrogram_of_blocks": "spectrogram",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
