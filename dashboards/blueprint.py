"""The dashboard's Rerun blueprint: ready to read, with sim time as the timeline.

Layout (entity paths in :mod:`dashboards.series` and :mod:`dashboards.scene3d`):

    left:   the 3D scene (``/world``) over the phase text log (``/phase``)
    right:  the paper's Figure 1, F_x, F_y, F_z per robot (one row per robot), measured
            (solid line) against desired (dotted: Rerun 0.41 has no dashed line style, so the
            desired force is drawn as small points); then, one column per robot, the
            tracking error [mm], the observation error [rad/s] and the joint torques [N m],
            and for a robot whose controller is not the paper's, its named diagnostics.
"""

from __future__ import annotations

import rerun.blueprint as rrb

AXES = ("x", "y", "z")


def build_blueprint(robots, diagnostics=()) -> rrb.Blueprint:
    """The blueprint for the robots named in ``robots`` (scenario order); ``diagnostics``: the
    robots that get a view of their controller's named diagnostics (``/diagnostics/<R>``)."""
    forces = rrb.Grid(
        *[
            rrb.TimeSeriesView(origin=f"/forces/{r}/f{a}", name=f"{r} F_{a} [N]")
            for r in robots
            for a in AXES
        ],
        grid_columns=len(AXES),
        name="Figure 1: contact forces",
    )
    per_robot = rrb.Horizontal(
        *[
            rrb.Vertical(
                rrb.TimeSeriesView(origin=f"/errors/{r}/tracking_mm", name=f"{r} tracking error [mm]"),
                rrb.TimeSeriesView(origin=f"/errors/{r}/velocity", name=f"{r} observation error [rad/s]"),
                rrb.TimeSeriesView(origin=f"/torques/{r}", name=f"{r} torques [N m]"),
                *(
                    [rrb.TimeSeriesView(origin=f"/diagnostics/{r}", name=f"{r} controller diagnostics")]
                    if r in diagnostics
                    else []
                ),
                name=r,
            )
            for r in robots
        ]
    )
    left = rrb.Vertical(
        rrb.Spatial3DView(origin="/world", name="scene"),
        rrb.TextLogView(origin="/phase", name="phase"),
        row_shares=[4, 1],
    )
    right = rrb.Vertical(forces, per_robot, row_shares=[1, 1])
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[2, 3]),
        rrb.TimePanel(timeline="sim_time", state="expanded"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        collapse_panels=False,
    )
