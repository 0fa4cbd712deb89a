"""The physics, signals and diagnostics core imports no GUI and no torch where not needed."""

from __future__ import annotations

import subprocess
import sys

import pytest

CORE = [
    "augerviz.tube",
    "augerviz.beam",
    "augerviz.faults",
    "augerviz.modes",
    "augerviz.closedform",
    "augerviz.calibration",
    "augerviz.measurements",
]
OPTIONAL = ["augerviz.harmonics", "augerviz.spectrum", "augerviz.peaks", "augerviz.recording"]


@pytest.mark.parametrize("module", CORE + OPTIONAL)
def test_core_module_imports_neither_viser_nor_torch(module: str) -> None:
    code = (
        "import importlib, sys\n"
        f"try:\n    importlib.import_module({module!r})\n"
        "except ModuleNotFoundError as e:\n"
        f"    sys.exit(0 if e.name == {module!r} else 3)\n"
        "bad = [m for m in ('viser', 'torch', 'trimesh') if m in sys.modules]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
