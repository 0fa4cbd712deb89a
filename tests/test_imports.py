"""The physics, signals and diagnostics core imports no GUI and no torch where not needed."""

from __future__ import annotations

import subprocess
import sys

import pytest

PHYSICS = [
    "tube",
    "beam",
    "transfer",
    "characteristic",
    "roots",
    "faults",
    "modes",
    "closedform",
    "calibration",
    "measurements",
]
SIGNALS = [
    "recording",
    "importers",
    "scenarios",
    "synthesis",
    "simulation",
    "rotation",
    "harmonics",
    "spectrum",
    "peaks",
    "analysis",
]
DIAGNOSTICS = [
    "database",
    "networks",
    "inversion",
    "limits",
    "heuristics",
    "diagnosis",
    "pipeline",
    "scorecard",
    "colours",
    "json_values",
]


@pytest.mark.parametrize("module", PHYSICS + SIGNALS + DIAGNOSTICS)
def test_core_module_imports_neither_viser_nor_torch(module: str) -> None:
    code = (
        "import importlib, sys\n"
        f"importlib.import_module('augerviz.{module}')\n"
        "bad = [m for m in ('viser', 'torch', 'trimesh') if m in sys.modules]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_diagnose_runs_without_torch() -> None:
    """Inference uses the exported numpy weights: the loop never loads torch."""
    code = (
        "import sys; from augerviz.networks import load_networks\n"
        "bank, joint = load_networks()\n"
        "bank.probabilities(50.0, 100.0, 1.0, 2.0)\n"
        "sys.exit(1 if 'torch' in sys.modules else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
