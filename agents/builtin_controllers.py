"""The built-in controllers, by the name a scenario gives them (``robots[i].controller``).

Adding one is one line here: its name and ``"module:Class"`` (the class meets
:mod:`agents.controller_api`; tests/unit/test_controller_loader.py runs the start-up check
on every entry).
"""

from __future__ import annotations

#: name -> "module:Class". "paper" is the default of every robot.
BUILT_IN: dict[str, str] = {
    "paper": "agents.paper_controller:PaperController",
    "impedance": "agents.impedance:ImpedanceController",
    "force_feedback": "agents.force_feedback:ForceFeedbackController",
}

#: The controller of a robot whose scenario names none.
DEFAULT = "paper"
