"""Warnings for the modules that moved (their old names are kept for one release)."""

from __future__ import annotations

import sys
import warnings


def _importer_stacklevel() -> int:
    """The ``stacklevel`` that points a warning of :func:`warn_moved_module` at the code that
    wrote the import: 1 is warn_moved_module, 2 the shim module, 3 its importer. The frames of
    ``importlib._bootstrap`` are not counted (warnings.warn skips them itself); those of
    ``importlib.import_module`` are, and are stepped over."""
    frame = sys._getframe(3)  # the frame that runs the shim module (0 is this function)
    level = 3
    while frame is not None:
        name = frame.f_code.co_filename
        if "importlib" in name and "_bootstrap" in name:
            pass
        elif name.endswith(("importlib/__init__.py", "importlib\\__init__.py")):
            level += 1
        else:
            break
        frame = frame.f_back
    return level


def warn_moved_module(old: str, new: str) -> None:
    """Warn (DeprecationWarning) that the module ``old`` is now ``new``, pointing at the import."""
    warnings.warn(
        f"{old} moved to {new}; import {new} (the old module name will be removed in the next "
        "release)",
        DeprecationWarning,
        stacklevel=_importer_stacklevel(),
    )
