"""MkDocs hook: one API page per public module of foamshear, and the study pages.

The public modules are found by walking the installed package (``pkgutil``, nothing imported):
every module or package whose dotted name has no part starting with an underscore.  Each gets a
page ``api/<module>.md`` holding one mkdocstrings directive (``::: <module>``), generated at build
time, and an entry in the "API reference" section of the navigation, grouped by layer.  A new
module therefore gets its page without editing anything here.

In the written pages, a dotted name in backticks (`foamshear.analysis.TotalPhase`) links to its
API entry.

The phase study lives in ``docs/study.md`` and ``docs/study_assets/`` (where ``foamshear study``
documents its rules), the γ̇ → 0 study in ``docs/quasistatic.md`` and ``docs/quasistatic_assets/``
(written by ``python -m foamshear.paper.yielding``), the mechanism of Δ < 0 and the amplitude
sweeps in ``docs/mechanism.md`` and ``docs/mechanism_assets/`` (``studies/mechanism.py``,
``python -m foamshear.paper.amplitude``); the hook adds each to the site as the page of its name
(`STUDY_PAGES`).

``python docs/gen_api.py`` prints the public modules, one a line.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
import pkgutil
import re
from pathlib import Path
from typing import Any

PACKAGE = "foamshear"
DOCS = Path(__file__).resolve().parent
#: The layers from the bottom up: the order of the API reference's sections.
LAYERS = (
    "model",
    "engine",
    "theory",
    "analysis",
    "linear",
    "experiment",
    "plotting",
    "workflow",
    "paper",
    "cli",
)
API_NAV_TITLE = "API reference"


def _package_dir() -> Path:
    spec = importlib.util.find_spec(PACKAGE)
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError(f"{PACKAGE} is not importable: install it or put src/ on the path")
    return Path(next(iter(spec.submodule_search_locations)))


def public_modules() -> list[str]:
    """The dotted names of the package's public modules (the package itself first), sorted."""
    root = _package_dir()
    names = [PACKAGE]

    def walk(path: Path, prefix: str) -> None:
        for info in pkgutil.iter_modules([str(path)]):
            if info.name.startswith("_"):
                continue
            name = f"{prefix}.{info.name}"
            names.append(name)
            if info.ispkg:
                walk(path / info.name, name)

    walk(root, PACKAGE)
    return sorted(names, key=lambda n: (n != PACKAGE, n))


def module_file(name: str) -> Path:
    """The source file of a public module (``__init__.py`` for a package)."""
    path = _package_dir().joinpath(*name.split(".")[1:])
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


@functools.cache
def _tree(name: str) -> ast.Module:
    return ast.parse(module_file(name).read_text(encoding="utf-8"))


def summary(name: str) -> str:
    """The first line of a module's docstring (read from the source, not imported)."""
    doc = ast.get_docstring(_tree(name)) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def page_uri(name: str) -> str:
    """Where a module's page lives in the site's sources."""
    return f"api/{name}.md"


def _is_public(module: str) -> bool:
    return module.split(".")[0] == PACKAGE and not any(
        part.startswith("_") for part in module.split(".")
    )


@functools.cache
def module_index(name: str) -> dict[str, Any]:
    """What a module's source says statically: ``__all__``, the names it defines (with the
    first line of their docstrings) and the names it imports from foamshear (name → (module,
    name))."""
    tree = _tree(name)
    is_pkg = module_file(name).name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    exports: list[str] | None = None
    defined: dict[str, str] = {}
    imported: dict[str, tuple[str, str]] = {}
    # a package face that imports its names on first use states them under TYPE_CHECKING
    body = [
        child
        for node in tree.body
        for child in (
            node.body
            if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING"
            else [node]
        )
    ]
    for node in body:
        if isinstance(node, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node) or ""
            defined[node.name] = doc.strip().splitlines()[0] if doc.strip() else ""
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names = [e for t in targets for e in (t.elts if isinstance(t, ast.Tuple) else [t])]
            for target in names:
                if isinstance(target, ast.Name):
                    if target.id == "__all__" and node.value is not None:
                        exports = list(ast.literal_eval(node.value))
                    else:
                        defined.setdefault(target.id, "")
        elif isinstance(node, ast.ImportFrom):
            parent = base[: len(base) - node.level + 1] if node.level else []
            source = ".".join([*parent, node.module] if node.module else parent)
            if source.split(".")[0] == PACKAGE:
                for alias in node.names:
                    imported[alias.asname or alias.name] = (source, alias.name)
    return {"all": exports, "defined": defined, "imported": imported}


def _exports(module: str, name: str) -> bool:
    """Whether ``module``'s page documents ``name``: it is in its ``__all__`` (or, without one,
    a public name)."""
    if not module_file(module).exists():
        return False
    exports = module_index(module)["all"]
    return name in exports if exports is not None else not name.startswith("_")


def home(module: str, name: str, depth: int = 0) -> tuple[str, str] | None:
    """The public module whose page documents ``module.name`` in full, and the name there:
    the module that defines it, or the last public module on its import chain that exports it
    (an object defined in a private module, or not exported where it is defined, is documented
    where it is exported).  ``None`` if unknown."""
    if depth > 10 or not module_file(module).exists():
        return None
    index = module_index(module)
    if name in index["imported"]:
        source, original = index["imported"][name]
        if _is_public(source) and source != module and _exports(source, original):
            return home(source, original, depth + 1) or (module, name)
        return (module, name)
    if name in index["defined"]:
        return (module, name)
    if module_file(module).name == "__init__.py" and module_file(f"{module}.{name}").exists():
        return None  # a submodule, listed with the modules
    return None


def _summary_of(module: str, name: str) -> str:
    return module_index(module)["defined"].get(name, "")


def page(name: str) -> str:
    """The Markdown source of one module's API page (its title is the module's heading).

    Names the module defines (or exports from a private module) are documented here in full;
    names it re-exports from another public module are listed in a table linking to the page
    that documents them, so that every object is documented once.
    """
    index = module_index(name) if module_file(name).exists() else {"all": None}
    lines = [f"::: {name}"]
    exports = index["all"]
    reexports: list[tuple[str, str, str]] = []
    if exports is not None:
        local = []
        for export in exports:
            where = home(name, export)
            if where is None or where[0] == name:
                local.append(export)
            else:
                reexports.append((export, ".".join(where), _summary_of(*where)))
        members = "[" + ", ".join(local) + "]" if local else "false"
        lines += ["    options:", f"      members: {members}"]
    lines.append("")
    if reexports:
        lines += [
            "## Re-exported names",
            "",
            "| name | what it is |",
            "| --- | --- |",
        ]
        for export, target, text in reexports:
            text = text.replace("|", "\\|")
            ref = _markdown_reference(target, export)
            lines.append(f"| {ref} | {text} |")
        lines.append("")
    submodules = [m for m in public_modules() if m.rpartition(".")[0] == name]
    if submodules:
        lines += ["## Modules", ""]
        lines += [f"- [`{m}`]({m}.md): {summary(m)}" for m in submodules]
        lines.append("")
    return "\n".join(lines)


def _markdown_reference(identifier: str, title: str) -> str:
    return f'<autoref identifier="{identifier}" optional><code>{title}</code></autoref>'


def index_page(modules: list[str]) -> str:
    """The API reference's front page: every public module with its one-line summary, layer
    by layer from the bottom up."""
    lines = [
        "# API reference",
        "",
        "One page per public module, generated from the numpydoc docstrings.  The package face",
        "`foamshear` re-exports the few names most scripts need; below it the layers go from the",
        "bottom up, each importing only the layers listed before it (`plotting` imports none;",
        "`ARCHITECTURE.md` has the diagram).",
        "",
        "| module | what it is |",
        "| --- | --- |",
    ]
    for m in sorted(modules, key=lambda m: (m != PACKAGE, _layer_key(m), m)):
        text = summary(m).replace("|", "\\|")
        lines.append(f"| [`{m}`]({m}.md) | {text} |")
    return "\n".join(lines) + "\n"


def _layer_key(name: str) -> tuple[int, str]:
    parts = name.split(".")
    top = parts[1] if len(parts) > 1 else ""
    rank = LAYERS.index(top) if top in LAYERS else len(LAYERS)
    return (rank, top)


def api_nav(modules: list[str]) -> list[Any]:
    """The navigation of the API reference: the overview, the package face, then one section
    per layer."""
    nav: list[Any] = [{"Overview": "api/index.md"}]
    groups: dict[tuple[int, str], list[str]] = {}
    for m in modules:
        if m == PACKAGE:
            nav.append({m: page_uri(m)})
        else:
            groups.setdefault(_layer_key(m), []).append(m)
    for key in sorted(groups):
        nav.append({f"{PACKAGE}.{key[1]}": [{m: page_uri(m)} for m in groups[key]]})
    return nav


#: Tables wrap their text (the theme keeps every cell on one line, so wide tables scroll).
SITE_CSS = """
.wy-table-responsive table td, .wy-table-responsive table th { white-space: normal; }
.rst-content .doc-contents table code { white-space: nowrap; }
div.math { overflow-x: auto; margin: 0.5em 0 1em; }
"""


def site_css() -> str:
    """The site's own stylesheet: the colours of the highlighted code (Pygments, for
    ``pymdownx.highlight``) and the rules of `SITE_CSS`."""
    from pygments.formatters import HtmlFormatter

    return HtmlFormatter(style="friendly").get_style_defs(".highlight") + SITE_CSS


# ---- MkDocs hooks ----------------------------------------------------------------------------


def on_config(config: Any) -> Any:
    """Put the generated API pages into the navigation's "API reference" entry."""
    modules = public_modules()
    for i, entry in enumerate(config["nav"] or []):
        if isinstance(entry, dict) and API_NAV_TITLE in entry:
            config["nav"][i] = {API_NAV_TITLE: api_nav(modules)}
            break
    else:
        raise ValueError(f"docs/mkdocs.yml: the nav needs an entry {API_NAV_TITLE!r}")
    return config


_CODE_NAME = re.compile(r"(?<![`\w])`(foamshear(?:\.[A-Za-z_]\w*)+)`(?!`)")


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """In the written pages, link each `foamshear.x.y` in backticks to its API entry (shown as
    code when it has none), outside fenced code."""
    if page.file.src_uri.startswith("api/"):
        return markdown
    out, fenced = [], False
    for line in markdown.split("\n"):
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
        elif not fenced:
            line = _CODE_NAME.sub(lambda m: _markdown_reference(m[1], m[1]), line)
        out.append(line)
    return "\n".join(out)


#: Pages kept in ``docs/`` beside their assets folder ``<name>_assets/``.
STUDY_PAGES = ("study", "quasistatic", "mechanism")


def on_files(files: Any, config: Any) -> Any:
    """Add the API pages (generated) and the study pages (from ``docs/``) to the site."""
    from mkdocs.structure.files import File

    modules = public_modules()
    files.append(File.generated(config, "api/index.md", content=index_page(modules)))
    for m in modules:
        files.append(File.generated(config, page_uri(m), content=page(m)))
    files.append(File.generated(config, "css/site.css", content=site_css()))
    for name in STUDY_PAGES:
        files.append(File.generated(config, f"{name}.md", abs_src_path=str(DOCS / f"{name}.md")))
        for asset in sorted((DOCS / f"{name}_assets").iterdir()):
            if asset.is_file():
                uri = f"{name}_assets/{asset.name}"
                files.append(File.generated(config, uri, abs_src_path=str(asset)))
    return files


if __name__ == "__main__":
    print("\n".join(public_modules()))
