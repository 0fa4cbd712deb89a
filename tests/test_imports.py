"""The package's stages form layers: each imports only the stages below it.

explorer and cli on top, then diagnostics and simulation, then signals, then recording and
models; ``errors``, ``json_values`` and ``exports`` under everything. viser and trimesh only in
the explorer (and the command that starts it), torch only in ``diagnostics.training``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "augerviz"

LAYER = {
    "errors": 0,
    "json_values": 0,
    "exports": 0,
    "models": 1,
    "recording": 1,
    "signals": 2,
    "diagnostics": 3,
    "simulation": 3,
    "explorer": 4,
    "cli": 5,
}
GUI = ("viser", "trimesh")
TORCH_MODULES = {"augerviz.diagnostics.training"}


def _modules() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names.append(".".join(parts))
    return names


MODULES = _modules()
CORE = [m for m in MODULES if m.split(".")[1:2] and m.split(".")[1] not in ("explorer", "cli")]


def _stage(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "augerviz" and len(parts) > 1 else None


def _imports(module: str) -> set[str]:
    """Every module named by an import statement anywhere in *module* (lazy ones included)."""
    rel = Path(*module.split(".")[1:])
    path = PACKAGE / rel / "__init__.py" if (PACKAGE / rel).is_dir() else PACKAGE / f"{rel}.py"
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def test_every_module_belongs_to_a_stage() -> None:
    assert len(MODULES) > 50
    for module in MODULES:
        stage = _stage(module)
        assert stage is None or stage in LAYER, module


@pytest.mark.parametrize("module", [m for m in MODULES if _stage(m)])
def test_imports_run_down_the_layers(module: str) -> None:
    stage = _stage(module)
    assert stage is not None
    for name in _imports(module):
        target = _stage(name)
        top = name.split(".")[0]
        if target is not None and target in LAYER and target != stage:
            assert LAYER[target] < LAYER[stage], f"{module} imports {name}: a layer up or across"
        if top in GUI:
            assert stage in ("explorer", "cli"), f"{module} imports {top}"
        if top == "torch":
            assert module in TORCH_MODULES, f"{module} imports torch"


def test_the_layer_rule_catches_an_upward_import() -> None:
    """The rule itself can fail: models importing recording, signals importing diagnostics."""
    assert not LAYER["recording"] < LAYER["models"]
    assert not LAYER["diagnostics"] < LAYER["signals"]
    assert not LAYER["explorer"] < LAYER["diagnostics"]
    assert not LAYER["simulation"] < LAYER["diagnostics"]


@pytest.mark.parametrize("module", CORE)
def test_core_module_imports_neither_viser_nor_torch(module: str) -> None:
    """Run for real: what a module pulls in transitively, not just what it names."""
    allowed_torch = module in TORCH_MODULES
    code = (
        "import importlib, sys\n"
        f"importlib.import_module({module!r})\n"
        f"bad = [m for m in {GUI!r} + (() if {allowed_torch} else ('torch',)) "
        "if m in sys.modules]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_explorer_colours_import_no_gui() -> None:
    code = (
        "import sys; import augerviz.explorer.colours, augerviz.explorer.mesh\n"
        "sys.exit(1 if 'viser' in sys.modules or 'torch' in sys.modules else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_diagnose_runs_without_torch() -> None:
    """Inference uses the exported numpy weights: the loop never loads torch."""
    code = (
        "import sys; from augerviz.diagnostics.networks import load_networks\n"
        "bank, joint = load_networks()\n"
        "bank.probabilities(50.0, 100.0, 1.0, 2.0)\n"
        "sys.exit(1 if 'torch' in sys.modules else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
