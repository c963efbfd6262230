"""Warnings for the modules that moved (their old names are kept for one release), and the lazy
attributes of a package (PEP 562) that the package and :mod:`auvfunnel.paper` share."""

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


def lazy_attributes(namespace: dict, lazy: dict, module_name: str):
    """``(__getattr__, __dir__)`` for a module whose names ``lazy`` (name -> (module,
    attribute or None)) are imported on first use and then cached in ``namespace`` (the
    module's globals)."""

    def __getattr__(name: str):
        if name in lazy:
            import importlib

            module, attribute = lazy[name]
            value = importlib.import_module(module)
            if attribute is not None:
                value = getattr(value, attribute)
            namespace[name] = value
            return value
        raise AttributeError(f"module {module_name!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted({*namespace, *lazy})

    return __getattr__, __dir__
