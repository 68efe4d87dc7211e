"""What a module loads when imported: the law and the physics must not load Zenoh.

Each check runs in a fresh interpreter, so that nothing another test imported counts.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

#: The modules that compute (the paper's law, the plant's physics): the bus is the process
#: modules' business (agents.process, plant.process, plant.zenoh_exchange).
NO_ZENOH = [
    "agents.controller",
    "agents.node",
    "agents.velocity",
    "plant.loop",
    "plant.plant",
    "plant.scene",
    "coop.launch.inproc",
    "coop.cli",
]


@pytest.mark.parametrize("module", NO_ZENOH)
def test_importing_does_not_load_zenoh(module):
    code = f"import sys, {module}; assert 'zenoh' not in sys.modules, 'zenoh loaded by {module}'"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
