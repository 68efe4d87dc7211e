"""``python -m coop.cli``: how the launcher starts each role (``sys.executable -m coop.cli plant ...``)."""

import sys

from coop.cli.main import main

sys.exit(main())
