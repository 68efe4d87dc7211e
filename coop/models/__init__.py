"""Robot model files, the one source of truth for MuJoCo (the plant) and Pinocchio (the agents).

Each ``<name>.xml`` is a standalone MJCF file whose world frame is the robot's base frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path

from coop.errors import ConfigError

MODELS_DIR = Path(__file__).resolve().parent

#: Names every robot model must define: the fingertip sphere geom, the tip site at its centre,
#: and the wrist force/torque sensor site.
FINGERTIP_GEOM = "fingertip"
TIP_SITE = "tip"
FT_SENSOR_SITE = "ft_sensor"


def available() -> list[str]:
    """Names of the robot models shipped with the project."""
    return sorted(p.stem for p in MODELS_DIR.glob("*.xml"))


def model_path(name: str) -> Path:
    """Path of the MJCF file of robot model ``name`` (e.g. ``"a465"``)."""
    path = MODELS_DIR / f"{name}.xml"
    if not path.is_file():
        raise ConfigError("model", name, f"choose one of {available()}")
    return path


@cache
def joint_count(name: str) -> int:
    """The number n_i of joints of robot model ``name``: its MJCF file's ``<joint>`` elements
    (every one a hinge, by the project's conventions; README, "Adding an arm")."""
    return sum(1 for _ in ET.parse(model_path(name)).getroot().iter("joint"))


@cache
def joint_names(name: str) -> tuple[str, ...]:
    """The names of robot model ``name``'s joints, in file order (the order of q, as MuJoCo
    and Pinocchio read the file), e.g. ``("waist", "shoulder", "elbow")`` for the a465."""
    return tuple(
        j.get("name", f"joint{i}") for i, j in enumerate(ET.parse(model_path(name)).getroot().iter("joint"))
    )


@cache
def fingertip_radius_m(name: str) -> float:
    """Radius [m] of the robot's spherical fingertip, read from its MJCF file."""
    root = ET.parse(model_path(name)).getroot()
    for geom in root.iter("geom"):
        if geom.get("name") == FINGERTIP_GEOM:
            return float(geom.get("size", "").split()[0])
    raise ConfigError("model", name, f"its MJCF file must define a sphere geom named {FINGERTIP_GEOM!r}")
