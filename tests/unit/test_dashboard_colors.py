"""The colours of every entity the dashboard styles (dashboards/series.py, dashboards/scene3d.py),
for the three-robot scenario (three_short) and the four-robot one (four_short).

The styles are static log calls made once, before any data; a stand-in recording keeps each
(entity, archetype) so that the colours can be read back (Rerun packs a colour as 0xRRGGBBAA).
Each robot has one colour, its own, on its measured force series (x, y, z), its tracking error
and its measured force arrow; every desired force, series and arrow, is dark; the desired path
is green; each geom has its MJCF rgba.
"""

from __future__ import annotations

import numpy as np
import pytest

from coop.scenario import load_scenario
from coop.scenarios import resolve_scenario_path
from dashboards.scene3d import SceneGeometry
from dashboards.series import AXES, DESIRED_COLOR, MEASURED_COLOR, SeriesLogger, robot_color

DESIRED = tuple(DESIRED_COLOR[0]) + (255,)
PATH_GREEN = (40, 200, 90, 255)


class Recording:
    """Keeps every static log call: entity path -> archetype (a Transform3D, which places a
    static geom, is kept apart in ``poses``)."""

    def __init__(self):
        self.static: dict[str, object] = {}
        self.poses: dict[str, object] = {}

    def log(self, path: str, archetype, static: bool = False) -> None:
        assert static, path
        kept = self.poses if type(archetype).__name__ == "Transform3D" else self.static
        assert path not in kept, f"{path} styled twice"
        kept[path] = archetype


def rgba(batch) -> list[tuple[int, int, int, int]]:
    """Colours of a Rerun ColorBatch, as (r, g, b, a)."""
    return [
        ((v >> 24) & 255, (v >> 16) & 255, (v >> 8) & 255, v & 255)
        for v in batch.as_arrow_array().to_pylist()
    ]


def color_of(archetype) -> tuple[int, int, int, int] | None:
    batch = getattr(archetype, "colors", None)
    if batch is None:
        batch = getattr(archetype, "albedo_factor", None)  # Mesh3D
    if batch is None:
        return None
    colors = rgba(batch)
    assert len(set(colors)) == 1, colors  # one colour per entity
    return colors[0]


def styled(name: str):
    scenario = load_scenario(resolve_scenario_path(name))
    rec = Recording()
    logger = SeriesLogger(rec, scenario)
    logger.log_styles({r: 3 for r in scenario.robot_names})
    logger.log_arrow_styles()
    return scenario, rec


@pytest.mark.parametrize("name,robots", [("three_short", 3), ("four_short", 4)])
def test_every_robot_has_its_own_colour_on_every_measured_entity(name, robots):
    scenario, rec = styled(name)
    assert len(scenario.robot_names) == robots
    own = {}
    for i, r in enumerate(scenario.robot_names):
        measured = [f"forces/{r}/f{a}/measured" for a in AXES] + [
            f"errors/{r}/tracking_mm",
            f"world/forces/{r}/measured",
        ]
        colours = {color_of(rec.static[e]) for e in measured}
        assert colours == {tuple(MEASURED_COLOR[i]) + (255,)}, (r, colours)
        own[r] = colours.pop()
        for e in [f"forces/{r}/f{a}/desired" for a in AXES] + [f"world/forces/{r}/desired"]:
            assert color_of(rec.static[e]) == DESIRED, e
        # per-joint series: Rerun's own palette, one colour per joint, not the robot's
        for e in (f"errors/{r}/velocity", f"torques/{r}"):
            assert color_of(rec.static[e]) is None, e
    assert len(set(own.values())) == robots, own  # all different
    assert DESIRED not in own.values()
    # and nothing else was styled
    assert len(rec.static) == robots * (2 * len(AXES) + 5)


def test_robot_color_is_the_palette_in_scenario_order():
    assert [robot_color(i) for i in range(4)] == MEASURED_COLOR
    assert len({tuple(c) for c in MEASURED_COLOR}) == 4
    assert robot_color(4) == MEASURED_COLOR[0]  # a fifth robot reuses the first colour


def test_scene_colours_three_robots():
    """The 3D scene of three_short: every geom is drawn in its MJCF rgba, each robot's desired
    path in green."""
    scenario = load_scenario(resolve_scenario_path("three_short"))
    geometry = SceneGeometry(scenario)
    rec = Recording()
    geometry.log_static(rec)
    m = geometry.model
    for g, path in geometry.static_geoms + geometry.geoms:
        want = tuple(int(round(255 * float(c))) for c in m.geom_rgba[g])  # float32 -> float
        assert color_of(rec.static[path]) == want, path
    for r in scenario.robot_names:
        assert color_of(rec.static[f"world/path/{r}"]) == PATH_GREEN, r
    # the arms are told apart by their geom names; each robot's geoms are all there
    for r in scenario.robot_names:
        assert any(p.startswith(f"world/geoms/{r}/") for _, p in geometry.geoms), r
    assert np.all(m.geom_rgba[:, 3] > 0)  # nothing invisible
