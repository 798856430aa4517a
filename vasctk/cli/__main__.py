"""``python -m vasctk.cli``: the ``vasctk`` command."""

from . import main

raise SystemExit(main())
