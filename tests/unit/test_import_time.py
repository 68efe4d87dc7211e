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
    "agents.controller_api",
    "agents.controller_loader",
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


def test_the_launchers_check_of_built_in_controllers_loads_no_pinocchio():
    """coop run over Zenoh checks every robot's controller before it spawns: for built-ins that
    is a name, and the launcher stays as light as it was (the agents import the model)."""
    code = (
        "import sys\n"
        "from coop.launch.launcher import check_controllers\n"
        "from coop.scenario import load_scenario\n"
        "from coop.scenarios import resolve_scenario_path\n"
        "check_controllers(load_scenario(resolve_scenario_path('short')))\n"
        "assert 'pinocchio' not in sys.modules and 'agents.controller' not in sys.modules\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
