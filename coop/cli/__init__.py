"""The ``coop`` command line: the only layer that reads flags (:mod:`coop.cli.main`).

Nothing imports it but ``coop/__main__.py`` and ``python -m coop.cli``.
"""

from coop.cli.main import main

__all__ = ["main"]
