"""``python -m armdyn ...``: the same command line as ``armdyn ...``."""

from armdyn.cli import main

raise SystemExit(main())
