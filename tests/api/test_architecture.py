"""docs/architecture.md stays true to the tree: it names every C++ and Python source file by its
path from the repository root, every path it names exists (a file name alone names exactly one
source file), every ``file::test`` it cites is a test of that file, every C++ name ``A::b`` it
cites is in the C++ sources, and every link of the page leads to a page and anchor that exist.
Text only: no build, no import of the package."""

from __future__ import annotations

import fnmatch
import re
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
PAGE = DOCS / "architecture.md"

#: Where a path named on the page may start (it is relative to the repository root).
TOP_FOLDERS = (
    "cpp/",
    "python/",
    "tests/",
    "benchmarks/",
    "tools/",
    "docs/",
    "examples/",
    "notebooks/",
    "cmake/",
    ".ci/",
)
TOP_FILES = {"README.md", "mkdocs.yml", "CMakeLists.txt", "pyproject.toml"}
SOURCE_SUFFIXES = (".hpp", ".cpp", ".py", ".pyi")
CPP_NAME = re.compile(r"[A-Za-z_]\w*(?:::[A-Za-z_~]\w*)+(?:\(\))?")


def _prose(text: str) -> str:
    """The page without its fenced code blocks (diagrams and pseudocode)."""
    return re.sub(r"^```.*?^```[ \t]*$", "", text, flags=re.S | re.M)


def _code_spans(text: str) -> list[str]:
    return [span.strip() for span in re.findall(r"`([^`\n]+)`", _prose(text))]


def _is_path(span: str) -> bool:
    return " " not in span and (span in TOP_FILES or span.startswith(TOP_FOLDERS))


def _paths(text: str) -> list[str]:
    """The paths named on the page, without a ``::test`` suffix."""
    return [span.split("::", 1)[0] for span in _code_spans(text) if _is_path(span)]


def _source_files() -> list[str]:
    """Every C++ and Python source file, relative to the repository root."""
    found = [p for p in (ROOT / "cpp").rglob("*") if p.suffix in (".hpp", ".cpp")]
    found += [p for p in (ROOT / "python" / "auvfunnel").rglob("*") if p.suffix in (".py", ".pyi")]
    return sorted(
        p.relative_to(ROOT).as_posix()
        for p in found
        if p.is_file() and "__pycache__" not in p.parts
    )


def test_every_source_file_is_named_by_its_path():
    sources = _source_files()
    assert len(sources) > 80, sources  # (the walk sees the tree)
    named = set(_paths(PAGE.read_text()))
    missing = [path for path in sources if path not in named]
    assert not missing, f"docs/architecture.md does not name (by its path from the root): {missing}"


def test_every_named_path_exists():
    text = PAGE.read_text()
    gone = []
    for path in _paths(text):
        if "*" in path:
            if not any(ROOT.glob(path.rstrip("/"))):
                gone.append(path)
        elif not (ROOT / path).exists():
            gone.append(path)
    assert not gone, f"docs/architecture.md names paths that do not exist: {gone}"


def test_a_file_named_alone_is_one_source_file():
    names: dict[str, list[str]] = {}
    for path in _source_files():
        names.setdefault(path.rsplit("/", 1)[-1], []).append(path)
    bad = []
    for span in _code_spans(PAGE.read_text()):
        if _is_path(span) or "/" in span or not span.endswith(SOURCE_SUFFIXES):
            continue
        if "*" in span:  # a pattern: it matches some source file
            if not fnmatch.filter(names, span):
                bad.append(f"{span}: matches no source file")
        elif len(names.get(span, [])) != 1:
            bad.append(f"{span}: {names.get(span, 'no such file')}")
    assert not bad, f"file names on docs/architecture.md that are missing or ambiguous: {bad}"


def test_every_cited_test_is_in_its_file():
    bad = []
    for span in _code_spans(PAGE.read_text()):
        if not (_is_path(span) and "::" in span):
            continue
        path, name = span.split("::", 1)
        file = ROOT / path
        if not file.is_file() or not re.search(
            rf"^def {re.escape(name)}\(", file.read_text(), re.M
        ):
            bad.append(span)
    assert not bad, f"tests cited on docs/architecture.md that do not exist: {bad}"


def _cpp_texts() -> list[str]:
    files = [p for p in (ROOT / "cpp").rglob("*") if p.suffix in (".hpp", ".cpp")]
    return [p.read_text() for p in files]


def _in_cpp(owner: str, member: str, texts: list[str]) -> bool:
    """``owner::member`` is written in the C++ sources, or a file declares ``owner`` (a struct,
    class or namespace) and names ``member``."""
    if any(f"{owner}::{member}" in text for text in texts):
        return True
    declares = re.compile(rf"\b(?:struct|class|namespace|enum class)\s+(?:\w+::)*{owner}\b")
    uses = re.compile(rf"\b{re.escape(member)}\b")
    return any(declares.search(text) and uses.search(text) for text in texts)


def test_every_cited_cpp_name_is_in_the_sources():
    texts = _cpp_texts()
    bad = []
    for span in _code_spans(PAGE.read_text()):
        if _is_path(span) or not CPP_NAME.fullmatch(span):
            continue
        parts = [p for p in span.removesuffix("()").split("::") if p not in ("auvfunnel", "std")]
        if len(parts) >= 2 and not _in_cpp(parts[-2], parts[-1], texts):
            bad.append(span)
    assert not bad, f"C++ names on docs/architecture.md that the sources do not have: {bad}"


def _slug(title: str) -> str:
    """The anchor Python-Markdown's toc extension gives a heading."""
    title = re.sub(r"`|\*\*|\[([^\]]*)\]\([^)]*\)", r"\1", title)
    value = unicodedata.normalize("NFKD", title).encode("ascii", "ignore").decode()
    value = re.sub(r"[^\w\s-]", "", value).strip().lower()
    return re.sub(r"[-\s]+", "-", value)


def _anchors(page: Path) -> set[str]:
    text = _prose(page.read_text())
    found = set(re.findall(r"\{#([\w-]+)\}", text))
    for title in re.findall(r"^#{1,6} +(.+?) *(?:\{#[\w-]+\})? *$", text, flags=re.M):
        found.add(_slug(title))
    return found


def test_every_link_of_the_page_leads_to_a_page_and_anchor():
    bad = []
    for target in re.findall(r"\]\(([^)\s]+)\)", _prose(PAGE.read_text())):
        if target.startswith(("http://", "https://", "mailto:")):
            continue
        file, _, anchor = target.partition("#")
        page = PAGE if not file else (DOCS / file)
        if file.startswith("notebooks/") and not page.exists():
            page = ROOT / file  # the hooks hand the executed notebooks to the site
        if not page.is_file():
            bad.append(target)
        elif anchor and page.suffix == ".md" and anchor not in _anchors(page):
            bad.append(target)
    assert not bad, f"links of docs/architecture.md that lead nowhere: {bad}"


#: The layers of cpp/src/, in order: a layer includes private headers of its own layer and of
#: the layers before it only (docs/architecture.md, "C++ sources").
LAYERS = ("numerics", "model", "control", "navigation", "simulation")


def test_the_core_is_in_folders_by_layer_and_no_layer_includes_a_later_one():
    src = ROOT / "cpp" / "src"
    assert sorted(p.name for p in src.iterdir() if p.is_dir()) == sorted(LAYERS)
    assert not [p.name for p in src.iterdir() if p.is_file()], "a source file outside the layers"
    wrong = []
    for path in src.rglob("*.[ch]pp"):
        layer = LAYERS.index(path.parent.name)
        for included in re.findall(r'^#include "(\w+)/[\w.]+"', path.read_text(), re.M):
            if included in LAYERS and LAYERS.index(included) > layer:
                wrong.append(f"{path.relative_to(ROOT)} includes {included}/")
            assert included in LAYERS or included == "auvfunnel", (path, included)
    assert not wrong, wrong
