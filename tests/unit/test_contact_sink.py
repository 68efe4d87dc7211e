"""Why heavy.toml lowers beta: MuJoCo's soft contact is mass-normalised.

A box resting on a plane through a pair with the fingertip contact's solref and solimp
(plant/scene.py) sinks into it by the same depth whatever its mass: the compliance per newton
goes as 1/m, so a light box gets a soft contact. The law reads a fingertip's sink as a
position error along the push, and beta turns it into a force error (README, "Heavier
objects"). Negative solref values (stiffness and damping given directly) are in units of
acceleration too, so they do not make the sink mass-independent. These are MuJoCo's
properties, checked here so that a MuJoCo that changes them fails this test.
"""

import mujoco
import pytest

from plant.scene import FINGERTIP_SOLIMP, FINGERTIP_SOLREF

XML = """<mujoco><option timestep="0.0005" cone="elliptic" impratio="100"/>
<worldbody><geom name="floor" type="plane" size="1 1 .1"/>
<body name="box" pos="0 0 0.05"><freejoint/><geom name="b" type="box" size=".05 .05 .05" mass="{m}"/></body>
</worldbody><contact><pair geom1="floor" geom2="b" condim="6" solref="{solref}" solimp="{solimp}"/></contact>
</mujoco>"""


def sink_m(mass_kg: float, solref: tuple[float, float]) -> float:
    """Depth [m] of a resting box in the floor after 2 s, the physics timestep of the scene."""
    solimp = " ".join(map(str, FINGERTIP_SOLIMP))
    model = mujoco.MjModel.from_xml_string(
        XML.format(m=mass_kg, solref=" ".join(map(str, solref)), solimp=solimp)
    )
    data = mujoco.MjData(model)
    for _ in range(4000):
        mujoco.mj_step(model, data)
    return 0.05 - float(data.qpos[2])


@pytest.mark.parametrize("solref", [FINGERTIP_SOLREF, (-1e6, -2e3)], ids=["time-constant", "direct"])
def test_the_sink_does_not_depend_on_the_mass(solref):
    light, heavy = sink_m(0.1, solref), sink_m(2.0, solref)
    assert light > 0
    # measured 2026-12-21: 0.533 um at both masses (time constant), 0.133 um (direct)
    assert heavy == pytest.approx(light, rel=1e-3)
    # so the compliance per newton of weight is 20 times larger for the 0.1 kg box
    assert (light / (0.1 * 9.81)) / (heavy / (2.0 * 9.81)) == pytest.approx(20.0, rel=1e-3)
