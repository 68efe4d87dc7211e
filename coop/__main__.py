"""``python -m coop``: the ``coop`` command, run by this interpreter."""

import sys

from coop.cli import main

sys.exit(main())
