"""``python -m sinergy`` is the ``sinergy`` command."""

import sys

from .app.cli import main

sys.exit(main())
