"""The NumPy root scan (the fallback without the C extension) finds the compiled scan's roots."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from augerviz.models import _roots, numpy_scan
from augerviz.models.faults import CONDITIONS, Condition, DrillState, state_batch
from augerviz.models.roots import DEFAULT_SCAN, ROOT_SCAN_ENV, Scan, scan_roots
from helpers.beam_fixtures import HARD_CASES, random_beams


def fallback(batch, n_modes: int = 3, scan: Scan = DEFAULT_SCAN) -> np.ndarray:
    alphas, _, _ = numpy_scan.natural_alphas(
        batch,
        n_modes,
        step=scan.step,
        max_step=scan.max_step,
        band_step=scan.band_step,
        alpha_max=scan.alpha_max,
        xtol=scan.xtol,
    )
    return alphas


def compiled(batch, n_modes: int = 3, scan: Scan = DEFAULT_SCAN) -> np.ndarray:
    out = np.empty((batch.size, n_modes))
    _roots.natural_alphas(
        batch.nondimensional(),
        batch.n_segments,
        n_modes,
        scan.step,
        scan.max_step,
        scan.band_step,
        scan.alpha_max,
        scan.xtol,
        out,
    )
    return out


@pytest.mark.parametrize("condition", CONDITIONS)
def test_a_random_batch_of_every_condition_has_the_compiled_roots(condition: str) -> None:
    batch = random_beams(60, seed=11, conditions=(condition,))
    for n_modes in (3, 5):
        np.testing.assert_allclose(
            fallback(batch, n_modes), compiled(batch, n_modes), rtol=2e-10, atol=2e-10
        )


def test_close_pairs_and_coarse_scans_match() -> None:
    """The cases that defeated earlier scans, at the default grid and at one so coarse that
    the dip search and the count's rescans must find the pairs."""
    for fault, length, depth, severity, location, kd in HARD_CASES:
        batch = state_batch(
            DrillState(length, depth, kd_n_per_m2=kd), Condition(fault, severity, location)
        )
        for scan in (DEFAULT_SCAN, Scan(step=2.0, max_step=2.0, band_step=5.0)):
            np.testing.assert_allclose(fallback(batch, 3, scan), compiled(batch, 3), rtol=2e-9)


def test_the_count_is_the_compiled_count() -> None:
    batch = random_beams(400, seed=3)
    alpha = np.random.default_rng(4).uniform(0.01, 25.0, batch.size)
    ours = numpy_scan.mode_counts(batch, alpha)
    theirs = np.empty(batch.size)
    _roots.mode_counts(batch.nondimensional(), batch.n_segments, alpha, theirs)
    both = np.isfinite(ours) & np.isfinite(theirs)
    assert both.mean() > 0.97
    np.testing.assert_array_equal(ours[both], theirs[both])


def test_rows_the_compiled_scan_refuses_are_nan() -> None:
    batch = random_beams(3, seed=1)
    load = batch.segment_compression_n.copy()
    load[1, 0] = np.nan
    bad = replace(batch, segment_compression_n=load)
    out = fallback(bad)
    assert np.isnan(out[1]).all() and np.isfinite(out[[0, 2]]).all()
    np.testing.assert_allclose(out[[0, 2]], compiled(bad.take([0, 2])), rtol=2e-10)


def test_the_fallback_runs_everything_when_forced_and_says_so() -> None:
    """With the environment variable, the library and the command line use the NumPy scan."""
    code = (
        "import json, numpy as np\n"
        "from augerviz.models import roots\n"
        "from augerviz.models.faults import (\n"
        "    Condition, DrillState, beam_batch, natural_frequencies_hz)\n"
        "b = beam_batch(4.0, 0.0, 'hard_material', 1.0, axial_load_n=np.array([500.0, 5e4]))\n"
        "one = beam_batch(2.0, 0.8, 'jamming', 0.6, 1.5)\n"
        "print(json.dumps({'scan': roots.ROOT_SCAN,"
        " 'unstable': roots.unstable_modes(b).tolist(),"
        " 'count': roots.mode_count(one, [0.5, 30.0]).tolist(),"
        " 'det': roots.compiled_determinant(one, [3.0]).tolist(),"
        " 'f': natural_frequencies_hz(DrillState(2.0, 0.8), Condition('jamming', 0.6, 1.5))"
        ".tolist()}))\n"
    )
    env = {**os.environ, ROOT_SCAN_ENV: "numpy"}
    forced = json.loads(subprocess.check_output([sys.executable, "-c", code], env=env))
    env[ROOT_SCAN_ENV] = "compiled"
    normal = json.loads(subprocess.check_output([sys.executable, "-c", code], env=env))
    assert (forced["scan"], normal["scan"]) == ("numpy", "compiled")
    assert forced["unstable"] == normal["unstable"] == [0, 2]
    assert forced["count"] == normal["count"]
    np.testing.assert_allclose(forced["f"], normal["f"], rtol=1e-9)
    np.testing.assert_allclose(forced["det"], normal["det"], rtol=1e-7, atol=1e-9)
    version = subprocess.run(
        [sys.executable, "-c", "from augerviz.cli import main; main(['--version'])"],
        env={**os.environ, ROOT_SCAN_ENV: "numpy"},
        capture_output=True,
        text=True,
        check=True,
    )
    assert "root scan: numpy" in version.stdout


def test_a_batch_of_models_costs_the_same_roots_on_either_scan() -> None:
    batch = random_beams(50, seed=9)
    result = scan_roots(batch, 3)
    np.testing.assert_allclose(fallback(batch), result.alphas, rtol=2e-10)
