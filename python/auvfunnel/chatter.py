"""Deprecated: this module moved to :mod:`auvfunnel.paper.chatter` (this name works for one release).

``import auvfunnel.chatter`` warns and gives the module ``auvfunnel.paper.chatter`` itself.
"""

import importlib as _importlib
import sys as _sys

from ._deprecation import warn_moved_module as _warn

_warn("auvfunnel.chatter", "auvfunnel.paper.chatter")
_moved = _importlib.import_module("auvfunnel.paper.chatter")
_sys.modules[__name__] = _moved
