"""``python -m chutesim``: the command line (see :mod:`chutesim.cli`)."""

import sys

from .cli import main

sys.exit(main())
