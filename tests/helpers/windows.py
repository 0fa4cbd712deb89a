"""Windows of the independent spectral model analysed as a recording would be, and the hit
rule the identification tests share (both picks within a tolerance of the truth)."""

from __future__ import annotations

import numpy as np

from augerviz.signals.analysis import WindowAnalysis, analyse_window
from augerviz.simulation.spectral_models import IndependentWindow


def analyse_independent(w: IndependentWindow, method: str = "oma") -> WindowAnalysis:
    """A window of the independent spectral model, analysed as a recording would be."""
    return analyse_window(
        w.samples,
        w.sample_rate_hz,
        0.0,
        w.telemetry,
        channel_names=w.channel_names,
        sensor_position_m=w.sensor_position_m,
        gear_teeth=w.gear_teeth,
        method=method,
    )


def picks_hit(a: WindowAnalysis, truth: tuple[float, float], tol_hz: float = 1.5) -> bool:
    """Both picks (f1, f2) within ``tol_hz`` of the true frequencies."""
    return bool(np.all(np.abs(np.array([a.f1_hz, a.f2_hz]) - np.array(truth)) <= tol_hz))
