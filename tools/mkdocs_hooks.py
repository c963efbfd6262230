"""MkDocs hooks of the documentation site (``mkdocs.yml`` names this file under ``hooks:``).

At build time they

* execute the notebooks of ``notebooks/`` (stored without outputs) in quick mode
  (``AUVFUNNEL_QUICK=1`` unless the environment sets it; two at a time, each kernel in its own
  scratch folder) and hand the executed copies to ``mkdocs-jupyter`` as the pages
  ``notebooks/<name>.ipynb``; a cell that fails fails the build;
* draw the figures of ``docs/reproduction.md`` (``scenario{n}_errors/forces/torques.png``,
  :func:`auvfunnel.paper.reproduction.figures`, the paper's full 100 s runs) into the site;
* turn the reStructuredText roles of the docstrings (``:func:`x```) into plain code spans.

``AUVFUNNEL_DOCS_EXECUTE=0`` renders the notebooks without executing them (a quick draft).
``AUVFUNNEL_DOCS_EXECUTED=<folder>`` renders the executed copies found there instead of executing
them again (every notebook must be there): the tests execute the notebooks once per session and
build the site from those copies.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
CELL_TIMEOUT = 600
_ROLE = re.compile(r":(?:func|class|meth|mod|data|attr|exc|obj|py:\w+):<code>~?([^<]*)</code>")

_scratch: Path | None = None


def _log(message: str) -> None:
    from mkdocs.utils import log

    log.info("auvfunnel docs: %s", message)


def _flag(name: str, default: str) -> bool:
    return os.environ.get(name, default).strip().lower() not in ("", "0", "false", "no")


def _execute(source: Path, target: Path, workdir: Path) -> float:
    import nbclient
    import nbformat

    start = time.perf_counter()
    nb = nbformat.read(source, as_version=4)
    workdir.mkdir(parents=True, exist_ok=True)
    client = nbclient.NotebookClient(
        nb,
        timeout=CELL_TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}},
        allow_errors=False,
    )
    client.execute()  # raises CellExecutionError (with the cell and traceback) on failure
    nbformat.write(nb, target)
    return time.perf_counter() - start


def _prepare_notebooks(out: Path) -> list[Path]:
    sources = sorted(NOTEBOOKS.glob("*.ipynb"))
    out.mkdir(parents=True, exist_ok=True)
    executed = os.environ.get("AUVFUNNEL_DOCS_EXECUTED", "").strip()
    if executed:
        missing = [p.name for p in sources if not (Path(executed) / p.name).is_file()]
        if missing:
            raise FileNotFoundError(
                f"AUVFUNNEL_DOCS_EXECUTED={executed} lacks the executed notebooks {missing}"
            )
        for path in sources:
            shutil.copyfile(Path(executed) / path.name, out / path.name)
        _log(f"notebooks rendered from the executed copies in {executed}")
        return [out / p.name for p in sources]
    if not _flag("AUVFUNNEL_DOCS_EXECUTE", "1"):
        for path in sources:
            shutil.copyfile(path, out / path.name)
        _log("notebooks rendered without executing them (AUVFUNNEL_DOCS_EXECUTE=0)")
        return [out / p.name for p in sources]
    os.environ.setdefault("AUVFUNNEL_QUICK", "1")  # the kernels inherit this environment
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {
            p.name: pool.submit(_execute, p, out / p.name, out / "work" / p.stem) for p in sources
        }
        times = {name: f.result() for name, f in futures.items()}
    _log(
        f"executed {len(times)} notebooks (AUVFUNNEL_QUICK={os.environ['AUVFUNNEL_QUICK']}) in "
        f"{time.perf_counter() - start:.1f} s: "
        + ", ".join(f"{n} {t:.1f} s" for n, t in times.items())
    )
    return [out / p.name for p in sources]


def on_config(config):
    """Give every build its own scratch folder (removed in :func:`on_post_build`)."""
    global _scratch
    _scratch = Path(tempfile.mkdtemp(prefix="auvfunnel-docs-"))
    return config


@event_priority(100)  # before mkdocs-jupyter's on_files, which turns .ipynb files into pages
def on_files(files, config):
    """Add the executed notebooks and the reproduction figures to the site's files."""
    import matplotlib

    matplotlib.use("Agg")
    from auvfunnel.paper.reproduction import figures

    assert _scratch is not None
    for path in _prepare_notebooks(_scratch / "notebooks"):
        files.append(
            File(
                f"notebooks/{path.name}",
                str(_scratch),
                config["site_dir"],
                config["use_directory_urls"],
            )
        )
    start = time.perf_counter()
    drawn = figures(_scratch / "figures")
    for path in drawn:
        files.append(File(path.name, str(_scratch / "figures"), config["site_dir"], False))
    _log(f"drew {len(drawn)} reproduction figures in {time.perf_counter() - start:.1f} s")
    return files


def on_page_content(html, page, config, files):
    """``:func:`name``` (reStructuredText roles in the docstrings) -> ``name`` in code."""
    return _ROLE.sub(r"<code>\1</code>", html)


def on_post_build(config):
    """Remove the scratch folder of the executed notebooks and figures."""
    global _scratch
    if _scratch is not None:
        shutil.rmtree(_scratch, ignore_errors=True)
        _scratch = None
