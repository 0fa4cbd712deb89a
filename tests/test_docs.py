"""The documentation stays true to the code: every public name has its API page, every
benchmark its page, the README its size and the CI's test command."""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
from pathlib import Path
from types import ModuleType

import pytest

import augerviz

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _conf() -> ModuleType:
    spec = importlib.util.spec_from_file_location("augerviz_docs_conf", DOCS / "conf.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def conf() -> ModuleType:
    return _conf()  # needs no Sphinx: the API pages are written from the stages alone


def test_every_stage_and_top_module_is_documented(conf: ModuleType) -> None:
    packages = {m.name for m in pkgutil.iter_modules(augerviz.__path__) if m.ispkg}
    assert set(conf.STAGES) == packages
    modules = {
        m.name
        for m in pkgutil.iter_modules(augerviz.__path__)
        if not m.ispkg
        and not m.name.startswith("_")
        and hasattr(importlib.import_module(f"augerviz.{m.name}"), "__all__")
    }
    assert set(conf.TOP_MODULES) == modules
    index = (DOCS / "api" / "index.md").read_text(encoding="utf-8")
    for name in [*conf.STAGES, *conf.TOP_MODULES]:
        assert re.search(rf"^{name}$", index, re.M), f"api/index.md lacks {name}"


def test_every_public_name_is_in_the_api_reference(conf: ModuleType, tmp_path: Path) -> None:
    pages = conf.write_api_pages(tmp_path)
    listed: dict[str, set[str]] = {}
    for path in pages:
        text = path.read_text(encoding="utf-8")
        module = re.search(r"^\.\. currentmodule:: (\S+)$", text, re.M)
        assert module is not None
        entries = re.findall(r"^   (\S+)$", text.split(".. autosummary::", 1)[1], re.M)
        listed[module.group(1)] = {e.rsplit(".", 1)[-1] for e in entries}
    for stage in conf.STAGES:
        package = importlib.import_module(f"augerviz.{stage}")
        missing = set(package.__all__) - listed[f"augerviz.{stage}"]
        assert not missing, f"augerviz.{stage}: {sorted(missing)} not in the API reference"
        for name in package.__all__:
            getattr(package, name)  # every listed name resolves, as autosummary imports it


def test_every_benchmark_has_its_page() -> None:
    for script in sorted((ROOT / "benchmarks").glob("bench_*.py")):
        page = DOCS / "benchmarks" / f"{script.stem}.md"
        assert page.exists(), f"{script.name} has no page docs/benchmarks/{page.name}"
        assert f"benchmarks/{script.name}" in page.read_text(encoding="utf-8"), page.name


def test_readme_is_short_and_runs_the_ci_test_command() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 300
    command = (
        'python3 -m venv .venv && .venv/bin/pip install -q -e ".[test]" '
        "&& .venv/bin/python -m pytest -q"
    )
    assert command in readme
    assert command in (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    for link in re.findall(r"\]\(((?:docs/|CHANGELOG)[^)#]+)", readme):
        assert (ROOT / link).exists(), f"README links to a missing {link}"


HISTORY = re.compile(
    # Numbered rounds of work and the development set's tallies; a benchmark saying which
    # seeds tune a method and which report it is method, not history. The people and the
    # tracker of the work (its helpers and integrator, issue numbers) and this machine's
    # paths are not the product's either. A browser tab's session and `tests/helpers/` are.
    r"\bsessions? \d+|\bsession-\d+|\bround \d+ of|\bdev (set|seed|window|draw|tall)"
    r"|\bintegrator\b|\bintegration branch\b|\bother (helpers|sessions)\b|\bhelpers?'"
    r"|\bsessions'|\bissues? #?\d+|\bissue-\d+|\(#\d+\)|/work/",
    re.IGNORECASE,
)


def test_no_development_history_in_the_product() -> None:
    files = [ROOT / "README.md", ROOT / "CHANGELOG.md"]
    for folder, pattern in (("docs", "*.md"), ("src", "*.py"), ("benchmarks", "*.py")):
        files += sorted((ROOT / folder).rglob(pattern))
    found = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in files
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if HISTORY.search(line)
    ]
    assert not found, "\n".join(found[:20])
