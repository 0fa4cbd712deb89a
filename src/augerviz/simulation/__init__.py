"""Synthetic drilling: scenarios and the LDV + telemetry they produce.

Takes a scenario (auger, rpm and depth schedule, fault episodes); hands on a recording, or a
stream of blocks to the explorer, with the truth beside it.

The names below are loaded on first use, so importing one module of this stage does not
import the others (nor their dependencies)."""

from augerviz.exports import lazy_exports

_EXPORTS = {
    "FaultEpisode": "scenarios",
    "LIBRARY": "scenarios",
    "SYNTHETIC_DRILL": "scenarios",
    "Scenario": "scenarios",
    "load_scenario": "scenarios",
    "PACE_S": "live",
    "simulate_live": "live",
    "simulate": "simulation",
    "LIVE_BLOCKS_KEPT": "synthetic_source",
    "BlockGenerator": "synthetic_source",
    "SyntheticSource": "synthetic_source",
    "IndependentWindow": "spectral_models",
    "random_window": "spectral_models",
    "truth_of": "simulation",
    "BLOCK_S": "synthesis",
    "Block": "synthesis",
    "DRILL_POWER_W": "synthesis",
    "SignalSynthesizer": "synthesis",
    "Steering": "synthesis",
    "TelemetryRow": "synthesis",
    "quantise_float32": "synthesis",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
