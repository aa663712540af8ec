"""``python -m deformbench``: the same command line as the ``deformbench`` script."""

from deformbench.cli import main

raise SystemExit(main())
