"""Deprecated: this module moved to :mod:`auvfunnel.paper.studies` (this name works for one release).

``import auvfunnel.studies`` warns and gives the module ``auvfunnel.paper.studies`` itself.
"""

import importlib as _importlib
import sys as _sys

from ._deprecation import warn_moved_module as _warn

_warn("auvfunnel.studies", "auvfunnel.paper.studies")
_moved = _importlib.import_module("auvfunnel.paper.studies")

if __name__ == "__main__":  # python -m auvfunnel.studies (now python -m auvfunnel.paper.studies)
    raise SystemExit(_moved.main())
_sys.modules[__name__] = _moved
