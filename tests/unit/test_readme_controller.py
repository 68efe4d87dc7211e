"""README's "Adding a controller" quotes examples/joint_pd.py's class as it is."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_the_readmes_example_is_the_file():
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("## Adding a controller") :]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None and block.group(1).startswith("class JointPD:")
    assert block.group(1) in (REPO / "examples" / "joint_pd.py").read_text()
