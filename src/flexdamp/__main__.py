"""``python -m flexdamp``: the command line."""

from .cli import main

raise SystemExit(main())
