"""``python -m ledloc``: the ``ledloc`` command (ledloc.commands.cli)."""

from ledloc.commands.cli import main

raise SystemExit(main())
