"""``python -m testbed.cli``: the ``becca`` command line."""

import sys

from .main import main

sys.exit(main())
