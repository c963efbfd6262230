"""The documentation site: it builds with ``mkdocs build --strict`` (notebooks executed in quick
mode), every public name has a docstring and a place in the API reference, the README's set-up
commands are the ones the site shows."""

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
def site(tmp_path_factory):
    """``mkdocs build --strict`` into a temporary folder, notebooks in quick mode."""
    _require("mkdocs")
    _require("mkdocstrings")
    _require("mkdocs_jupyter")
    _require("material")
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, AUVFUNNEL_QUICK="1", AUVFUNNEL_DOCS_EXECUTE="1", NO_MKDOCS_2_WARNING="1")
    # The notebook kernels import the auvfunnel under test, like tests/build/test_notebooks.py.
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
