"""The demodulation pass of the mesh-phase refinement: its angle bridged across the dips a
mode's beat makes in a demodulated harmonic."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from augerviz.signals.demodulation import _bridged_phase, _median, demodulation_pass
from augerviz.signals.mesh_harmonics import mesh_carriers
from augerviz.simulation.spectral_models import random_window
from helpers.windows import analyse_independent, picks_hit


def test_the_angle_is_bridged_across_a_dip() -> None:
    """A demodulated harmonic whose phase drifts slowly, and for half a second (8 hops) a dip
    to 1 % of its amplitude where the angle is noise: unwrapping through the dip leaves the
    rest of the window a turn off; bridged, it follows the drift throughout."""
    rng = np.random.default_rng(3)
    hops = np.arange(160)
    drift = 0.02 * hops + 0.5 * np.sin(hops / 20.0)
    amplitude = np.ones(hops.size)
    amplitude[70:78] = 0.01
    angle = drift.copy()
    angle[70:78] = rng.uniform(-np.pi, np.pi, 8)
    z = (amplitude * np.exp(1j * angle))[:, None]
    plain = np.unwrap(np.angle(z[:, 0]))
    assert np.abs(plain[78:] - drift[78:]).max() > 3.0  # the slip the bridge prevents
    bridged = _bridged_phase(z)[:, 0]
    kept = amplitude > 0.5
    assert np.abs(bridged[kept] - drift[kept]).max() < 1e-9
    assert np.abs(bridged - drift).max() < 0.1


def test_a_mode_beside_a_harmonic_leaves_no_residues() -> None:
    """Nominal drilling on the independent model, seed 1188: 13.4 rpm wandering ±0.27 rpm, one
    channel at 1 kHz, modes 62.4 / 146.8 Hz, the first 2 Hz from the third mesh harmonic.
    Unwrapped through the dips its beat makes, the refined phase slipped, and the 2nd to 7th
    harmonics stayed in the spectrum as its strongest peaks (SNR 130–610; f2 was taken at the
    6th, 118.7 Hz)."""
    w = random_window(np.random.default_rng(1188))
    a = analyse_independent(w)
    assert a.modal is not None and a.modal.track is not None
    mesh_hz = a.modal.track.mesh_frequency_hz
    for r in a.modal.candidates:
        order = round(r.frequency_hz / mesh_hz)
        on_harmonic = order >= 1 and abs(r.frequency_hz - order * mesh_hz) < 1.0
        assert not (on_harmonic and r.snr > 100.0), (r.frequency_hz, r.snr)
    assert picks_hit(a, w.f_true_hz), (a.f1_hz, a.f2_hz, w.f_true_hz)


@given(
    st.lists(st.floats(min_value=0.0, max_value=1e6) | st.just(math.nan), min_size=1, max_size=40)
)
def test_the_median_is_numpys(values: list[float]) -> None:
    """The pass's median of the hop amplitudes is ``np.median``'s value, bit for bit, odd and
    even counts, NaN included."""
    a = np.asarray(values)
    expected = float(np.median(a))
    got = _median(a)
    assert got == expected or (math.isnan(got) and math.isnan(expected))


def test_a_pass_given_the_phasor_is_the_pass_that_builds_it() -> None:
    """A phase whose carriers are built hands the pass its first row, ``e^{−iφ}``: the pass
    is the same, bit for bit, as one that builds it (the refinement relies on that)."""
    rng = np.random.default_rng(5)
    rate, n = 1000.0, 20000
    phase = np.cumsum(np.full(n, 2 * np.pi * 37.5 / rate)) + 0.3 * np.sin(np.arange(n) / 900.0)
    x = (np.cos(phase) + 0.3 * np.cos(3 * phase) + 0.1 * rng.standard_normal(n))[:, None]
    base = mesh_carriers(phase, 12)[0]
    for orders, width in ((np.arange(1, 9), 1000), (np.array([3]), 133)):
        assert np.array_equal(
            demodulation_pass(x, phase, orders, width, base),
            demodulation_pass(x, phase, orders, width),
        )
