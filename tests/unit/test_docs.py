"""The documentation site: ``mkdocs build --strict -f docs/mkdocs.yml`` into a temporary directory,
and what a reader must find there.

The site is built once (one test, one build: pytest-xdist would otherwise build it on each
worker).  It must build without a warning; every public module has its API page documenting each
name of its ``__all__``; the docstrings are rendered (no reST roles, section underlines or simple
tables left raw); the phase study is a page with its figures; nothing is loaded from another
host.  The faster tests below check the pieces (module list, docstring rewriting, the CDN check)
without building.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
SRC = ROOT / "src"


def _docs_module(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"_docs_{name}", DOCS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _public_modules_in_tree() -> list[str]:
    """Every module of src/foamshear without a private part, from the file tree itself."""
    names = []
    for path in sorted((SRC / "foamshear").rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if not any(p.startswith("_") for p in parts):
            names.append(".".join(parts))
    return names


def _static_all(module: str) -> list[str] | None:
    path = SRC.joinpath(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            return list(ast.literal_eval(node.value))
    return None


# ---- external loads -----------------------------------------------------------------------------

_EXTERNAL_HTML = re.compile(
    r"<(?:script|img|iframe|source|embed)\b[^>]*\bsrc\s*=\s*[\"']?(?:https?:)?//"
    r"|<link\b[^>]*\bhref\s*=\s*[\"']?(?:https?:)?//",
    re.IGNORECASE,
)
_EXTERNAL_CSS = re.compile(
    r"@import\s+(?:url\()?\s*[\"']?(?:https?:)?//|url\(\s*[\"']?(?:https?:)?//", re.IGNORECASE
)
#: In scripts: an address of a script, stylesheet or font file, or of a known CDN or font host.
_EXTERNAL_JS = re.compile(
    r"(?:https?:)?//[\w.-]+(?:/[^\s\"'`)]*)?\.(?:m?js|css|woff2?|ttf|otf|eot)(?=[\"'`?#\s)]|$)"
    r"|(?:https?:)?//(?:unpkg\.com|cdn\.jsdelivr\.net|cdnjs\.cloudflare\.com|fonts\.googleapis\.com"
    r"|fonts\.gstatic\.com|polyfill\.io|code\.jquery\.com|ajax\.googleapis\.com)",
    re.IGNORECASE,
)


def external_loads(text: str, suffix: str) -> list[str]:
    """What a built file of the site would fetch from another host (empty when nothing)."""
    if suffix == ".html":
        found = _EXTERNAL_HTML.findall(text)
        found += _EXTERNAL_CSS.findall(" ".join(re.findall(r"<style.*?</style>", text, re.S)))
        return found
    if suffix == ".css":
        return _EXTERNAL_CSS.findall(text)
    if suffix in (".js", ".mjs"):  # comments cite addresses; only code loads them
        code = re.sub(r"/\*.*?\*/|(?:^|(?<=\s))//[^\n]*", "", text, flags=re.S | re.M)
        return _EXTERNAL_JS.findall(code)
    return []


def test_external_loads_are_found_and_plain_links_are_not() -> None:
    assert external_loads('<script src="https://cdn.example/x.js"></script>', ".html")
    assert external_loads('<link rel="stylesheet" href="//fonts.googleapis.com/css">', ".html")
    assert external_loads('<img src="https://example.org/a.png">', ".html")
    assert external_loads("<style>@import url('https://x.org/f.css');</style>", ".html")
    assert external_loads("@font-face{src:url(https://x.org/f.woff2)}", ".css")
    assert external_loads('s.src="https://unpkg.com/mermaid@11/dist/mermaid.min.js"', ".js")
    assert external_loads('fetch("https://unpkg.com/resize-observer-polyfill")', ".js")
    assert not external_loads('<a href="https://www.mkdocs.org/">MkDocs</a>', ".html")
    assert not external_loads('<link href="../css/theme.css" rel="stylesheet">', ".html")
    assert not external_loads("/* see https://github.com/mkdocs/mkdocs/issues/233 */", ".css")
    assert not external_loads("// https://github.com/olivernn/lunr.js/issues/279", ".js")
    assert not external_loads("x = 1; // see https://github.com/umdjs/umd/returnExports.js", ".js")
    assert not external_loads("/* https://example.org/lib.js */ y = 2;", ".js")


# ---- the pieces -----------------------------------------------------------------------------


def test_every_public_module_gets_a_page() -> None:
    gen = _docs_module("gen_api")
    modules = gen.public_modules()
    assert modules == sorted(_public_modules_in_tree(), key=lambda n: (n != "foamshear", n))
    assert "foamshear.engine.simulation" in modules and "foamshear.model.packing" in modules
    assert not [m for m in modules if "._" in m]
    nav = gen.api_nav(modules)
    in_nav = re.findall(r"api/([\w.]+)\.md", repr(nav))
    assert sorted(in_nav) == sorted(["index", *modules])


def test_reexports_link_to_the_defining_module() -> None:
    gen = _docs_module("gen_api")
    assert gen.home("foamshear", "make_packing") == ("foamshear.model.packing", "make_packing")
    assert gen.home("foamshear", "__version__") == ("foamshear", "__version__")  # private source
    page = gen.page("foamshear")
    assert 'identifier="foamshear.model.packing.make_packing"' in page
    assert "members: [__version__]" in page


def test_rest_forms_become_markdown() -> None:
    rst = _docs_module("griffe_rst")
    text = rst.rewrite(
        None,
        "Uses :func:`~foamshear.model.packing.make_packing` and ``foamshear.engine``, see [1]_.\n"
        "\n"
        ".. math:: z = \\frac{a}{b}\n"
        "          + c\n"
        "\n"
        "=====  =====\n"
        "name   unit\n"
        "=====  =====\n"
        "omega  1/τ\n"
        "=====  =====\n"
        "\n"
        "Range [low, high] [1/τ].\n"
        "\n"
        ".. [1] A. Author, Phys. Rev. E 1, 1 (2000).\n"
        "\n"
        "A file::\n"
        "\n"
        "    [table]\n"
        "\n"
        ">>> x = ':func:`kept`'\n",
    )
    assert 'identifier="foamshear.model.packing.make_packing" optional' in text
    assert "<code>make_packing()</code>" in text
    assert 'identifier="foamshear.engine" optional' in text
    assert "see [1]." in text and "[1] A. Author" in text and ".. [" not in text
    assert '<div class="math"><math' in text and "<mfrac>" in text
    assert "| name | unit |" in text and "| omega | 1/τ |" in text and "=====" not in text
    assert "[low, high] \\[1/τ]" in text
    assert "A file:\n" in text and "::" not in text.replace(">>> x", "")
    assert ">>> x = ':func:`kept`'" in text


# ---- the site ---------------------------------------------------------------------------------

_RAW_REST = re.compile(
    r":(?:py:)?(?:class|func|meth|attr|mod|obj|data|exc|const|math|ref|doc|term):`"
    r"|\b(?:Parameters|Returns|Yields|Raises|Attributes|Examples|Notes|References|See Also|Warns)"
    r"\s*(?:<br\s*/?>)?\s*-{3,}"
    r"|={3,} +={3,}|\.\. (?:math|note|warning|versionadded|versionchanged)::|\.\. \[\w+\]|\]_\W"
    r"|\w::</p>"
)


def _prose(html: str) -> str:
    """A page's HTML without its code blocks (examples may quote reST on purpose)."""
    return re.sub(r"<pre\b.*?</pre>", "", html, flags=re.S)


def _docs_imports() -> list[tuple[str, str, str]]:
    """(page, module, name) of every ``from foamshear... import name`` in the pages' Python."""
    found = []
    pages = [*sorted((DOCS / "pages").rglob("*.md")), DOCS / "study.md", DOCS / "quasistatic.md",
             DOCS / "mechanism.md", ROOT / "README.md"]  # fmt: skip
    for page in pages:
        text = page.read_text(encoding="utf-8")
        for block in re.findall(r"```python\n(.*?)```", text, re.S):
            for node in ast.walk(ast.parse(block)):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("foamshear"):
                    found += [(page.name, node.module, a.name) for a in node.names]
                elif isinstance(node, ast.Import):
                    found += [
                        (page.name, a.name, "")
                        for a in node.names
                        if a.name.startswith("foamshear")
                    ]
    return found


def test_docs_code_imports_names_that_exist() -> None:
    imports = _docs_imports()
    assert len(imports) >= 10
    for page, module, name in imports:
        mod = importlib.import_module(module)
        assert not name or hasattr(mod, name), f"{page}: from {module} import {name}"


def test_site_builds_strict_with_every_page(tmp_path: Path) -> None:
    site = tmp_path / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(SRC), env.get("PYTHONPATH")) if p)
    cmd = [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(DOCS / "mkdocs.yml")]
    proc = subprocess.run(
        [*cmd, "-d", str(site)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log[-4000:]
    assert not re.findall(r"^(?:WARNING|ERROR).*$", log, re.M), log[-4000:]

    # Every public module has a page, in the navigation, documenting each name of its __all__:
    # in full (an anchor named by its path) or as a link to the page that documents it.
    nav = (site / "api" / "index.html").read_text(encoding="utf-8")
    for module in _public_modules_in_tree():
        page = site / "api" / f"{module}.html"
        assert page.is_file(), f"no API page for {module}"
        assert f'href="{module}.html"' in nav, f"{module} is not in the navigation"
        html = page.read_text(encoding="utf-8")
        assert f'id="{module}"' in html, module
        for name in _static_all(module) or []:
            anchored = f'id="{module}.{name}"' in html
            linked = re.search(
                rf'<a class="autorefs autorefs-internal"[^>]*><code>{name}</code>', html
            )
            assert anchored or linked, f"{module}.{name} is neither documented nor linked"

    # numpydoc rendered: no reST left in the prose of any page.
    for page in sorted(site.rglob("*.html")):
        raw = _RAW_REST.findall(_prose(page.read_text(encoding="utf-8")))
        assert not raw, f"{page.relative_to(site)}: {raw[:5]}"

    # The phase study is a page of the site, in the navigation, with its figures.
    study = (site / "study.html").read_text(encoding="utf-8")
    assert 'href="study.html"' in (site / "index.html").read_text(encoding="utf-8")
    images = re.findall(r'<img [^>]*src="([^"]+)"', study)
    assert len(images) >= 5
    for src in images:
        assert (site / src).is_file(), src
    # So is the γ̇ → 0 study.
    aqs = (site / "quasistatic.html").read_text(encoding="utf-8")
    assert 'href="quasistatic.html"' in (site / "index.html").read_text(encoding="utf-8")
    images = re.findall(r'<img [^>]*src="([^"]+)"', aqs)
    assert len(images) >= 2
    for src in images:
        assert (site / src).is_file(), src
    # And the mechanism of Δ < 0 with the amplitude sweeps (its Lissajous figures included).
    mech = (site / "mechanism.html").read_text(encoding="utf-8")
    assert 'href="mechanism.html"' in (site / "index.html").read_text(encoding="utf-8")
    images = re.findall(r'<img [^>]*src="([^"]+)"', mech)
    assert any("amplitude_lissajous" in src for src in images)
    for src in images:
        assert (site / src).is_file(), src
    pages = ("tutorial", "reproduce", "howto/own-packing", "howto/cluster", "howto/raft-video",
             "howto/large-systems")  # fmt: skip
    for page in pages:
        assert (site / f"{page}.html").is_file(), page

    # Nothing is fetched from another host: no CDN script, stylesheet or font.
    for path in sorted(site.rglob("*")):
        if path.suffix in (".html", ".css", ".js", ".mjs"):
            loads = external_loads(path.read_text(encoding="utf-8", errors="replace"), path.suffix)
            assert not loads, f"{path.relative_to(site)} loads {loads[:3]}"
