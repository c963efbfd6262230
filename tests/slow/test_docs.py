"""The documentation site: it builds with ``mkdocs build --strict`` (notebooks executed in quick
mode), every public name has a docstring and a place in the API reference, the README's set-up
commands are the ones the site shows, every citation of the model specification names a section
it has, and no page shows raw TeX where MathJax will not typeset it."""

from __future__ import annotations

import importlib
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

import auvfunnel as af
from auvfunnel import _core

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
BUILD_TIMEOUT = 900
SPEC = DOCS / "spec.md"
MATHJAX_CONFIG = DOCS / "javascripts" / "mathjax.js"


def _require(module: str):
    if sys.version_info < (3, 10):
        pytest.skip("the site needs Python >= 3.10 (mkdocstrings-python >= 1.19)")
    try:
        return importlib.import_module(module)
    except ImportError:
        pytest.fail(f"{module} is needed to build the site (pip install '.[test]' or '.[docs]')")


def _directives() -> set[str]:
    """The ``::: identifier`` lines of the API pages."""
    found = set()
    for page in (DOCS / "api").glob("*.md"):
        found.update(re.findall(r"^::: *([\w.]+) *$", page.read_text(), flags=re.M))
    return found


CORE_NAMES = sorted(name for name in vars(_core) if not name.startswith("_"))


def _public_names() -> list[tuple[str, str]]:
    """(name, module that defines it) for every name of ``auvfunnel.__all__`` and ``_core``."""
    names = []
    for name in sorted(set(af.__all__) | set(CORE_NAMES)):
        obj = getattr(af, name)
        module = getattr(obj, "__module__", None) or "auvfunnel._core"
        names.append((name, module))
    return names


def test_every_public_name_is_on_an_api_page():
    directives = _directives()
    missing = []
    for name, module in _public_names():
        if f"{module}.{name}" in directives:
            continue
        if module in directives and name in getattr(importlib.import_module(module), "__all__", []):
            continue
        missing.append(f"{module}.{name}")
    assert not missing, f"not on any page under docs/api/: {missing}"


def _is_enum_member(cls, name: str) -> bool:
    enum = cls.is_class and "__members__" in cls.members and cls.docstring is not None
    return enum and (name in ("name", "value") or "Members:" in cls.docstring.value)


def test_every_public_name_has_a_docstring():
    # What the site shows: griffe reads python/auvfunnel statically and _core from its stub.
    griffe = _require("griffe")
    package = griffe.load("auvfunnel", search_paths=[str(ROOT / "python")], allow_inspection=False)
    missing = []

    def walk(obj) -> None:
        for name, member in obj.members.items():
            if member.is_alias or not member.is_public or re.fullmatch(r"__\w+__", name):
                continue
            doc = member.docstring.value if member.docstring is not None else ""
            if not doc.strip() and _is_enum_member(obj, name):
                # pybind11 enums document their members in the class docstring ("Members:");
                # name and value are pybind11's own properties
                listed = f"  {name} : " in obj.docstring.value
                doc = name if listed or name in ("name", "value") else ""
            if not doc.strip():
                missing.append(member.path)
            if member.is_class or member.is_module:
                walk(member)

    walk(package)
    walk(package["_core"])
    assert set(CORE_NAMES) <= set(package["_core"].members)
    assert not missing, f"public names without a docstring: {missing}"


def _setup_commands(text: str) -> list[str]:
    section = text.split("## Set-up on a fresh machine", 1)[1].split("\n## ", 1)[0]
    return [block.strip() for block in re.findall(r"```bash\n(.*?)```", section, flags=re.S)]


def test_readme_setup_commands_are_the_sites():
    readme = _setup_commands((ROOT / "README.md").read_text())
    assert len(readme) == 2, readme
    install, tests = readme
    assert "pip install" in install and "auvfunnel run" in install
    assert "pytest" in tests
    page = (DOCS / "getting-started.md").read_text()
    blocks = [b.strip() for b in re.findall(r"```bash\n(.*?)```", page, flags=re.S)]
    assert blocks[:2] == readme, "docs/getting-started.md shows other set-up commands"
    # .ci/run runs exactly the README's test command.
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci[-1] == tests


def test_every_notebook_is_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text().split("\nnav:", 1)[1]
    missing = [p.name for p in NOTEBOOKS if f"notebooks/{p.name}" not in nav]
    assert NOTEBOOKS and not missing, f"notebooks missing from the nav of mkdocs.yml: {missing}"


@pytest.fixture(scope="module")
def site(tmp_path_factory, executed_notebooks):
    """``mkdocs build --strict`` into a temporary folder, with the notebooks that
    tests/slow/test_notebooks.py checks (executed once per session, in quick mode)."""
    _require("mkdocs")
    _require("mkdocstrings")
    _require("mkdocs_jupyter")
    _require("material")
    failed = sorted(executed_notebooks.errors)
    assert not failed, f"notebooks that failed to execute (see test_notebook_executes): {failed}"
    out = tmp_path_factory.mktemp("site")
    env = dict(
        os.environ,
        AUVFUNNEL_QUICK="1",
        AUVFUNNEL_DOCS_EXECUTED=str(executed_notebooks.folder),
        NO_MKDOCS_2_WARNING="1",
    )
    # The notebook kernels import the auvfunnel under test, like tests/slow/test_notebooks.py.
    package_root = str(Path(af.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", "mkdocs.yml", "-d", str(out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
    )
    elapsed = time.perf_counter() - start
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-8000:]
    print(f"mkdocs build --strict (quick mode): {elapsed:.1f} s")
    return out


def test_site_builds_strict_with_every_page(site):
    for page in (
        "index.html",
        "getting-started/index.html",
        "architecture/index.html",
        "performance/index.html",
        "reproduction/index.html",
        "reliability/index.html",
    ):
        assert (site / page).stat().st_size > 0, page
    # The figures of docs/reproduction.md are drawn by the build.
    text = (DOCS / "reproduction.md").read_text()
    figures = re.findall(r"\]\((scenario\d_\w+\.png)\)", text)
    assert len(figures) == 6
    for name in figures:
        assert (site / name).stat().st_size > 10_000, name


def test_site_renders_the_notebooks_executed(site):
    for path in NOTEBOOKS:
        html = (site / "notebooks" / path.stem / "index.html").read_text()
        # executed: the stored notebooks have no outputs; the rendered ones show their figures
        figures = re.findall(r'<img[^>]*src="data:image/png;base64,', html)
        assert figures, f"{path.name}: no figure rendered (not executed?)"
        assert "Traceback" not in html, path.name


def test_site_api_pages_show_every_public_name(site):
    html = "".join(p.read_text() for p in (site / "api").glob("*/index.html"))
    missing = [
        f"{module}.{name}"
        for name, module in _public_names()
        if f'id="{module}.{name}"' not in html
    ]
    assert not missing, f"API pages do not render {missing}"


def _spec_anchors() -> dict[str, str]:
    """Section number -> anchor of docs/spec.md (``## 1 Title {#s1}``, ``### 1.1 Title {#s1-1}``)."""
    found = {}
    for number, anchor in re.findall(
        r"^#{2,3} (\d+(?:\.\d+)?) [^\n]*\{#(s[\d-]+)\}\s*$", SPEC.read_text(), flags=re.M
    ):
        assert anchor == "s" + number.replace(".", "-"), f"{number}: anchor {anchor}"
        found[number] = anchor
    return found


def test_spec_sections_have_their_anchors():
    anchors = _spec_anchors()
    # the sections the code cites (docs/spec.md §1.1 ... §7) and the project's own (§8 ...)
    expected = ["1", "1.1", "1.2", "1.3", "1.4", *map(str, range(2, 14))]
    expected += [f"2.{m}" for m in range(1, 9)]
    assert not set(expected) - set(anchors), sorted(set(expected) - set(anchors))


def test_every_citation_of_the_spec_names_a_section_it_has():
    anchors = _spec_anchors()
    bad = []
    folders = ("python", "cpp", "tests", "benchmarks", "tools", "docs", "notebooks", "examples")
    paths = [ROOT / "README.md", ROOT / "mkdocs.yml"]
    for folder in folders:
        paths += [p for p in (ROOT / folder).rglob("*") if p.is_file()]
    for path in paths:
        if path.suffix not in (".py", ".hpp", ".cpp", ".h", ".md", ".ipynb", ".yml", ".toml"):
            continue
        text = path.read_text(errors="replace")
        cited = re.findall(r"docs/spec\.md §(\d+(?:\.\d+)?)", text)
        cited += [
            a.replace("s", "", 1).replace("-", ".")
            for a in re.findall(r"spec\.md#(s\d+(?:-\d+)?)\b", text)
        ]
        bad += [f"{path.relative_to(ROOT)}: §{n}" for n in cited if n not in anchors]
    assert not bad, f"citations of sections docs/spec.md does not have: {bad}"


# A TeX delimiter in text: "$\", "\(", "\[", "$$", or $x$ (an opening "$" before a non-space,
# a closing one after a non-space and not before a digit: "US$ 5" or "$5 and $6" are not math).
RAW_TEX = re.compile(r"\$\\|\\\(|\\\[|\$\$|\$[^\s$][^$]*?(?<=[^\s$])\$(?!\d)|\$[^\s$\d]\$")


def _typeset_classes() -> str:
    """The classes whose elements the site's MathJax typesets, as a regex alternation (from
    ``TYPESET = [".arithmatex", ...]`` of docs/javascripts/mathjax.js; "" where there is none)."""
    if not MATHJAX_CONFIG.exists():
        return ""
    found = re.search(r"^const TYPESET = \[([^\]]*)\];", MATHJAX_CONFIG.read_text(), flags=re.M)
    selectors = re.findall(r"\"\.([\w-]+)\"", found.group(1)) if found else []
    return "|".join(selectors)


def _tex(html: str, typeset_classes: str) -> tuple[list[str], int]:
    """(TeX delimiters left in the page's text outside code and outside the elements MathJax
    typesets, number of typeset elements that hold TeX). The typeset elements are those of the
    classes ``typeset_classes`` (a regex alternation): arithmatex's ``span``/``div.arithmatex``
    and the notebooks' markdown cells, whose math mkdocs-jupyter leaves as ``$...$`` in
    ``div.jp-RenderedMarkdown``."""
    from bs4 import BeautifulSoup

    soup = BeautifulSoup(html, "html.parser")
    for node in soup.find_all(["code", "pre", "script", "style", "textarea"]):
        node.decompose()
    for node in soup.find_all(class_="clipboard-copy-txt"):  # notebooks: hidden copy of a cell
        node.decompose()
    typeset = 0
    if typeset_classes:
        nodes = soup.find_all(class_=re.compile(rf"^(?:{typeset_classes})$"))
        typeset = sum(bool(RAW_TEX.search(node.get_text(" "))) for node in nodes)
        for node in nodes:
            node.decompose()
    text = soup.get_text(" ")
    return [text[max(0, m.start() - 30) : m.end() + 30] for m in RAW_TEX.finditer(text)], typeset


def _raw_tex(html: str, typeset_classes: str) -> list[str]:
    """The TeX delimiters of :func:`_tex` that MathJax does not typeset."""
    return _tex(html, typeset_classes)[0]


def test_raw_tex_check_tells_math_from_prose():
    classes = "arithmatex|jp-RenderedMarkdown"
    assert _raw_tex("<p>costs US$ 5, or $5 and $6; a $ sign</p>", classes) == []
    assert _raw_tex("<p>the gain <code>$\\tau$</code></p><pre>\\(x\\)</pre>", classes) == []
    assert _raw_tex('<p><span class="arithmatex">\\(\\tau\\)</span></p>', classes) == []
    assert _raw_tex('<div class="jp-RenderedMarkdown x"><p>$F(u) = f_i$</p></div>', classes) == []
    for raw in ("$\\tau$", "$F(u) = f_i$", "$B$", "\\(x\\)", "$$x$$", "\\[x\\]"):
        assert _raw_tex(f"<p>column {raw} of</p>", classes), raw
    assert _raw_tex('<div class="jp-RenderedMarkdown"><p>$B$</p></div>', "arithmatex")
    assert _tex('<div class="jp-RenderedMarkdown"><p>$B$ and</p></div><p>x</p>', classes) == ([], 1)


def test_site_typesets_every_equation(site):
    """Outside code, every TeX delimiter of every page (Markdown pages and rendered notebooks)
    lies in an element that the site's MathJax configuration typesets, and every page loads
    that configuration and MathJax."""
    classes = _typeset_classes()
    assert classes, f"{MATHJAX_CONFIG.relative_to(ROOT)}: no MathJax configuration"
    config = MATHJAX_CONFIG.read_text()
    assert "elements: TYPESET" in config, "MathJax does not typeset TYPESET's elements"
    for delimiters in ('["\\\\(", "\\\\)"]', '["$", "$"]', '["\\\\[", "\\\\]"]', '["$$", "$$"]'):
        assert delimiters in config, f"MathJax does not take the delimiters {delimiters}"
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 40
    raw, unconfigured, math_pages = {}, [], set()
    for page in pages:
        html = page.read_text()
        name = str(page.relative_to(site))
        found, typeset = _tex(html, classes)
        if found:
            raw[name] = found[:3]
        if typeset:
            math_pages.add(name)
        scripts = re.findall(r'<script src="([^"]+)"', html)
        if not any(s.endswith("javascripts/mathjax.js") for s in scripts) or not any(
            "mathjax@3" in s for s in scripts
        ):
            unconfigured.append(name)
    assert not raw, f"raw TeX outside the typeset elements: {raw}"
    assert not unconfigured, f"pages without the MathJax configuration: {unconfigured}"
    # the pages whose math this test is about: the specification, a guide page, the notebooks
    for name in ("spec/index.html", "vehicles/index.html", "notebooks/09_real_vehicles/index.html"):
        assert name in math_pages, f"{name}: no math found (markup changed?)"
