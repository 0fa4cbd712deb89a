"""Sphinx configuration of the augerviz documentation.

The API reference is generated from each stage's ``__all__`` when the build starts
(:func:`write_api_pages`), so a name added to, moved within or removed from a stage is
documented, re-homed or dropped without anyone editing a list by hand.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import sys
from pathlib import Path
from typing import Any

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent / "src"))

import augerviz  # noqa: E402

project = "augerviz"
author = "the augerviz authors"
copyright = "2026, the augerviz authors"
release = augerviz.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "format_drill_profile.md", "**/README.md"]
templates_path = ["_templates"]
html_theme = "furo"
html_title = f"augerviz {release}"
html_static_path: list[str] = []
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

autosummary_generate = False
autosummary_imported_members = True
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = True
python_use_unqualified_type_names = True

# The public stages, in the order of the data flow, and the top-level modules.
STAGES = ["models", "recording", "simulation", "signals", "diagnostics", "explorer", "cli"]
TOP_MODULES = ["errors", "json_values", "exports"]


def stage_names(stage: str) -> list[str]:
    """The public names of ``augerviz.<stage>``: its ``__all__``, in its order."""
    return list(importlib.import_module(f"augerviz.{stage}").__all__)


def _page(module: str, names: list[str]) -> str:
    """One page per stage: a summary table of its names, then each name's documentation.

    The names are documented on their stage's page rather than one generated page each: a
    few hundred pages made the build spend most of its time rendering each page's navigation.
    """
    title = f"``{module}``"
    lines = [
        title,
        "=" * len(title),
        "",
        f".. automodule:: {module}",
        "   :no-members:",
        "",
        f".. currentmodule:: {module}",
        "",
        ".. autosummary::",
        "   :nosignatures:",
        "",
    ]
    lines += [f"   {name}" for name in names]
    lines.append("")
    package = importlib.import_module(module)
    for name in names:
        lines += _directive(getattr(package, name), name)
    return "\n".join(lines) + "\n"


def _directive(obj: Any, name: str) -> list[str]:
    """The autodoc directive documenting *obj*, exported as *name*."""
    if isinstance(obj, type) and issubclass(obj, BaseException):
        return [f".. autoexception:: {name}", "   :members:", ""]
    if isinstance(obj, type):
        return [f".. autoclass:: {name}", "   :members:", ""]
    if inspect.isroutine(obj):
        return [f".. autofunction:: {name}", ""]
    return [f".. autodata:: {name}", ""]


def write_api_pages(out: Path = DOCS / "api") -> dict[Path, list[str]]:
    """Write ``<out>/<stage>.rst``, one page per stage documenting its ``__all__``, and
    return each page with the names it lists.

    A page is rewritten only when its text changes, so an unchanged stage does not make
    Sphinx read its objects again.
    """
    out.mkdir(parents=True, exist_ok=True)
    written: dict[Path, list[str]] = {}
    pages = {f"augerviz.{s}": stage_names(s) for s in STAGES}
    for mod in TOP_MODULES:
        pages[f"augerviz.{mod}"] = list(importlib.import_module(f"augerviz.{mod}").__all__)
    generated = out / "generated"
    if generated.is_dir():  # the per-name pages of earlier builds are not part of the site
        for stale in generated.glob("*.rst"):
            stale.unlink()
    for module, names in pages.items():
        path = out / f"{module.removeprefix('augerviz.')}.rst"
        text = _page(module, names)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
        written[path] = names
    return written


# Written at configuration time: autosummary reads its sources before ``builder-inited``
# handlers of later extensions run.
write_api_pages()

# Warnings are errors (``-W``), and every cross-reference must resolve (``nitpicky``) except
# those to third-party and standard-library types, which have no inventory offline.
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|numpy\.typing|npt|h5py|torch|viser|scipy|trimesh|tqdm|pyuff)(\..*)?"),
    (
        r"py:.*",
        r"(typing|collections|collections\.abc|pathlib|os|io|enum|dataclasses|threading|"
        r"multiprocessing|concurrent|asyncio|argparse|subprocess|socket|types|json|queue|"
        r"contextlib|abc|datetime|signal|weakref|functools|re|http|ssl|selectors)(\..*)?",
    ),
    (
        r"py:.*",
        r"(NDArray|ArrayLike|DTypeLike|Path|Callable|Iterator|Iterable|Sequence|Mapping|"
        r"MutableMapping|Generator|Any|Self|Literal|ClassVar|Final|TypeAlias|TypeVar|Protocol|"
        r"NamedTuple|Enum|IntEnum|StrEnum|Event|Thread|Lock|RLock|Queue|Process|Future|"
        r"Executor|TextIO|BinaryIO|IO|Namespace|ArgumentParser|SimpleNamespace|ModuleType|"
        r"File|Dataset|Group|Tensor|Module|ViserServer|ClientHandle|GuiApi|SceneApi|"
        r"float64|float32|int64|bool_|floating|integer|ndarray|dtype|generic|"
        r"AbstractContextManager|_thread\..*|Popen|CompletedProcess)",
    ),
    (
        r"py:class",
        r"(int|float|str|bytes|bool|complex|object|list|dict|tuple|set|frozenset|"
        r"type|None|Exception|ValueError|RuntimeError|OSError|KeyError|TypeError|"
        r"BaseException|slice|range|memoryview|bytearray|callable|optional)",
    ),
    (r"py:.*", r"(\.\.\.|…|default|optional|array|array_like|array-like|sequence|iterable)"),
]


def _resolve_short(app: Any, env: Any, node: Any, contnode: Any) -> Any:
    """Resolve ``augerviz.<stage>.<module>.<name>`` and bare ``name`` references to the one
    documented ``augerviz.<stage>.<name>``: the reference documents each public name once, at
    its stage, while docstrings name the module that defines it or the bare name."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    domain = env.get_domain("py")
    from sphinx.util.nodes import make_refnode

    if node.get("reftype") == "mod":
        # A defining module is documented through its stage (and the names it exports).
        stage = ".".join(target.split(".")[:2])
        if target.startswith("augerviz.") and stage in domain.modules:
            entry = domain.modules[stage]
            return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode)
        return None
    last = target.rsplit(".", 1)[-1].lstrip("~")
    candidates = [
        name
        for name in domain.objects
        if name.rsplit(".", 1)[-1] == last and name.startswith("augerviz.")
    ]
    parts = target.split(".")
    if len(parts) >= 4 and parts[0] == "augerviz":  # augerviz.stage.module.name
        staged = f"augerviz.{parts[1]}.{parts[-1]}"
        if staged in domain.objects:
            candidates = [staged]
        if f"augerviz.{parts[1]}.{parts[2]}" in domain.objects and len(parts) >= 5:
            candidates = [f"augerviz.{parts[1]}.{parts[2]}.{parts[-1]}"]  # Class.member
    if len(candidates) != 1:
        module = node.get("py:module") or ""
        stage = ".".join(module.split(".")[:2])
        staged = [c for c in candidates if c.startswith(stage + ".")]
        if len(staged) != 1:
            return None
        candidates = staged
    entry = domain.objects[candidates[0]]
    return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode)


def _augerviz_object(target: str, node: Any) -> bool:
    """Whether *target* names a real (documented or private) object of augerviz.

    A docstring may name a private helper or an attribute set in ``__init__``; those have no
    page, but they exist: the reference is shown as text. A name that exists nowhere (a
    rename the docstring missed) stays unresolved and fails the build.
    """
    target = target.lstrip("~.")
    if not target or any(c.isspace() for c in target):
        return False
    head, _, attr = target.rpartition(".")
    modules = [m for n, m in sorted(sys.modules.items()) if n.startswith("augerviz") and m]
    for mod in modules:
        obj: Any = mod
        path = (
            target.removeprefix(mod.__name__ + ".")
            if target.startswith(mod.__name__ + ".")
            else target
        )
        try:
            for part in path.split("."):
                obj = getattr(obj, part)
            return True
        except AttributeError:
            pass
    cls_name = node.get("py:class") or (head.rsplit(".", 1)[-1] if head else "")
    for mod in modules:
        cls = getattr(mod, cls_name.split(".")[-1], None) if cls_name else None
        name = attr or target
        if isinstance(cls, type):
            try:
                source = inspect.getsource(cls)
            except (OSError, TypeError):
                continue
            if f"self.{name}" in source or name in getattr(cls, "__annotations__", {}):
                return True
    return False


def _existing_as_text(app: Any, env: Any, node: Any, contnode: Any) -> Any:
    if node.get("refdomain") == "py" and _augerviz_object(node.get("reftarget", ""), node):
        return contnode
    return None


def _stage_attr_docs(stage: str) -> dict[str, list[str]]:
    """The ``#:`` / string doc comments of every module-level name in a stage's modules."""
    from sphinx.pycode import ModuleAnalyzer

    docs: dict[str, list[str]] = {}
    package = importlib.import_module(f"augerviz.{stage}")
    for info in pkgutil.iter_modules(package.__path__):
        try:
            found = ModuleAnalyzer.for_module(f"augerviz.{stage}.{info.name}").find_attr_docs()
        except Exception:
            continue
        for (scope, name), lines in found.items():
            if not scope:
                docs.setdefault(name, list(lines))
    return docs


_ATTR_DOCS: dict[str, dict[str, list[str]]] = {}


def _constant_doc(  # noqa: PLR0917 - the signature of autodoc-process-docstring
    app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]
) -> None:
    """A stage's constant is documented by the doc comment in its defining module, not by the
    docstring of its type (``dict``, ``tuple``) that autodoc falls back to."""
    parts = name.split(".")
    if what not in ("data", "attribute") or len(parts) != 3 or parts[0] != "augerviz":
        return
    stage = parts[1]
    if stage not in _ATTR_DOCS:
        _ATTR_DOCS[stage] = _stage_attr_docs(stage)
    type_doc = inspect.getdoc(type(obj)) or ""
    if lines and "\n".join(lines).strip() != type_doc.strip():
        return
    lines[:] = _ATTR_DOCS[stage].get(parts[2], [])


def _attribute_docstring_verbatim(self: Any) -> list[str]:
    """Napoleon reads ``text: more`` in an attribute docstring as ``type: description``; here
    a field's docstring is prose (``Auger-torque excess (N·m): binding``), kept as written."""
    return self._consume_to_end()


def setup(app: Any) -> dict[str, bool]:
    from sphinx.ext.napoleon.docstring import GoogleDocstring

    GoogleDocstring._parse_attribute_docstring = _attribute_docstring_verbatim
    app.connect("autodoc-process-docstring", _constant_doc)
    app.connect("missing-reference", _resolve_short)
    app.connect("missing-reference", _existing_as_text, priority=900)
    return {"parallel_read_safe": True}
