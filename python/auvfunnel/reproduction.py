"""Deprecated: this module moved to :mod:`auvfunnel.paper.reproduction` (this name works for one release).

``import auvfunnel.reproduction`` warns and gives the module ``auvfunnel.paper.reproduction`` itself.
"""

import importlib as _importlib
import sys as _sys

from ._deprecation import warn_moved_module as _warn

_warn("auvfunnel.reproduction", "auvfunnel.paper.reproduction")
_moved = _importlib.import_module("auvfunnel.paper.reproduction")
_sys.modules[__name__] = _moved
