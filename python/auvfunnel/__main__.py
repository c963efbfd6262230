"""``python -m auvfunnel``: the command line (see :mod:`auvfunnel.cli`)."""

from .cli import main

raise SystemExit(main())
