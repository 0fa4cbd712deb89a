"""The package's stages form layers: each imports only the stages below it.

explorer and cli on top, then diagnostics and simulation, then signals, then recording and
models; ``errors``, ``json_values`` and ``exports`` under everything. viser and trimesh only in
the explorer (and the command that starts it), torch only in ``diagnostics.training``.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "augerviz"

LAYER = {
    "_types": 0,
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


def _first_importer_of(modules: list[str], forbidden: tuple[str, ...]) -> tuple[str, list[str]]:
    """In one fresh interpreter, import ``modules`` one after another; the first whose import
    brought in a forbidden package, and which ones (``("", [])`` when none did).

    What an import pulls in only grows, so a module that pulls in a package on its own is the
    first after which that package shows in ``sys.modules`` (one process for all of them, not
    one per module: the same verdict, a second instead of a minute and a half)."""
    code = (
        "import importlib, json, sys\n"
        f"forbidden = {forbidden!r}\n"
        f"for name in {modules!r}:\n"
        "    importlib.import_module(name)\n"
        "    bad = [m for m in forbidden if m in sys.modules]\n"
        "    if bad:\n"
        "        print(json.dumps([name, bad])); break\n"
        "else:\n"
        "    print(json.dumps(['', []]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    name, bad = json.loads(proc.stdout.strip().splitlines()[-1])
    return name, bad


def test_core_modules_import_neither_viser_nor_torch() -> None:
    """Run for real: what a module pulls in transitively, not just what it names."""
    plain = [m for m in CORE if m not in TORCH_MODULES]
    assert _first_importer_of(plain, (*GUI, "torch")) == ("", [])
    assert _first_importer_of(sorted(TORCH_MODULES), GUI) == ("", [])


def test_the_import_check_names_the_module_that_pulls_a_package_in() -> None:
    """The check above can fail: the models pull in numpy, and the first importer is named."""
    modules = ["augerviz.errors", "augerviz.models.beam", "augerviz.signals.peaks"]
    assert _first_importer_of(modules, ("numpy", "viser")) == ("augerviz.models.beam", ["numpy"])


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


# -- the import graph: no circles, no private name taken from another module ------------------

#: Private modules that are a package's own (imported by name, not a private helper taken from a
#: module that owns it): the compiled root scan and the shared types.
PRIVATE_MODULES = {"augerviz.models._roots", "augerviz._types"}


def _module_path(module: str, root: Path = PACKAGE) -> Path:
    rel = Path(*module.split(".")[1:])
    return root / rel / "__init__.py" if (root / rel).is_dir() else root / f"{rel}.py"


def _graph(
    modules: list[str], source: Callable[[str], str]
) -> tuple[dict[str, set[str]], list[str]]:
    """The import graph of ``modules`` (every import statement, lazy and ``TYPE_CHECKING`` ones
    included: each is an arrow a reader follows) and every private name one of them takes from
    another: ``from m import _x``, or ``m._x`` on a module it imported."""
    known = set(modules)
    edges: dict[str, set[str]] = {m: set() for m in modules}
    private: list[str] = []
    for module in modules:
        tree = ast.parse(source(module))
        bound: dict[str, str] = {}  # local name -> the package module it stands for
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in known:
                        edges[module].add(alias.name)
                        if alias.asname:
                            bound[alias.asname] = alias.name
            elif isinstance(node, ast.ImportFrom) and node.module in known and not node.level:
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    if sub in known or sub in PRIVATE_MODULES:  # a module, from its package
                        edges[module].add(sub)
                        bound[alias.asname or alias.name] = sub
                    else:
                        edges[module].add(node.module)
                        if _is_private(alias.name):
                            private.append(f"{module} imports {node.module}.{alias.name}")
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in bound
                and _is_private(node.attr)
                and f"{bound[node.value.id]}.{node.attr}" not in known
            ):
                private.append(f"{module} uses {bound[node.value.id]}.{node.attr}")
    for module, targets in edges.items():
        targets.discard(module)
    return edges, private


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def _package_graph() -> tuple[dict[str, set[str]], list[str]]:
    return _graph(MODULES, lambda m: _module_path(m).read_text())


def test_the_package_has_no_import_circle() -> None:
    edges, _ = _package_graph()
    assert sum(len(v) for v in edges.values()) > 100  # the graph was read
    assert _circles(edges) == []


def test_no_private_name_is_imported_across_modules() -> None:
    _, private = _package_graph()
    assert private == []


TESTS = Path(__file__).resolve().parent


def test_no_test_module_imports_from_another_test_module() -> None:
    """Helpers two test files share live in ``conftest.py`` or ``tests/helpers``."""
    offenders = []
    for path in sorted(TESTS.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            offenders += [
                f"{path.name} imports {n}"
                for n in names
                if n.split(".")[-1].startswith("test_") or n.startswith("tests.test_")
            ]
    assert offenders == []


def test_the_graph_rules_catch_a_constructed_circle_and_private_imports() -> None:
    """The rules can fail: a three-module loop (one leg lazy, one under ``TYPE_CHECKING``), a
    private name taken with ``from``, inside a function, and through a module alias."""
    sources = {
        "augerviz.a": "from augerviz.b import run\n",
        "augerviz.b": "def run():\n    from augerviz.c import _helper\n    return _helper()\n",
        "augerviz.c": (
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from augerviz.a import run\n"
        ),
        "augerviz.d": "import augerviz.c as c\n\ndef f():\n    return c._secret\n",
        "augerviz.e": "from augerviz import _types\nfrom augerviz.c import public\n",
        "augerviz._types": "",
    }
    edges, private = _graph(list(sources), sources.__getitem__)
    assert _circles(edges) == [["augerviz.a", "augerviz.b", "augerviz.c"]]
    assert private == [
        "augerviz.b imports augerviz.c._helper",
        "augerviz.d uses augerviz.c._secret",
    ]
    del sources["augerviz.c"]
    edges, _ = _graph(list(sources), sources.__getitem__)
    assert _circles(edges) == []
