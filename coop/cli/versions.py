"""``coop --version``: the version of coop-control and of the libraries a bug report needs.

Versions are read from the installed distributions' metadata (:mod:`importlib.metadata`),
so printing them imports none of the libraries.
"""

from __future__ import annotations

import platform
from importlib import metadata

#: Distribution of this package.
DISTRIBUTION = "coop-control"
#: Distribution name -> the name the report gives it.
LIBRARIES = {"eclipse-zenoh": "zenoh", "mujoco": "mujoco", "pin": "pin (pinocchio)", "rerun-sdk": "rerun"}


def _version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "not installed"


def version_text() -> str:
    """``coop-control X`` on the first line, then one line per library and Python's version."""
    lines = [f"{DISTRIBUTION} {_version(DISTRIBUTION)}"]
    lines += [f"  {label} {_version(dist)}" for dist, label in LIBRARIES.items()]
    lines.append(f"  python {platform.python_version()}")
    return "\n".join(lines)
