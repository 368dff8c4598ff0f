"""``python -m diagrams.cli``: the ``smcosim`` command."""

from . import main

raise SystemExit(main())
