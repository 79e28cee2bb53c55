"""``python -m sinergy`` is the ``sinergy`` command."""

import sys

from .cli import main

sys.exit(main())
