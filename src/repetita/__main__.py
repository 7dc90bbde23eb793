"""``python -m repetita`` runs the command-line interface."""

from repetita.cli import main

raise SystemExit(main())
