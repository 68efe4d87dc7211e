"""Time series and force arrows of a run, sent to Rerun in columns (one call per entity per batch).

A batch is a list of :class:`Sample` (one per TruthMsg the dashboard kept). Entities, on the
``sim_time`` timeline (duration, seconds of scenario time):

    forces/<R>/f{x,y,z}/measured   contact force the fingertip applies on the object, world frame [N]
    forces/<R>/f{x,y,z}/desired    lambda_d(t) n_R, n_R = the robot's push direction, world frame [N]
                                   (every DESIRED_EVERY-th sample: drawn as dots)
    errors/<R>/tracking_mm         || tip_pos - tip_pos_desired ||, fingertip centre [mm]
    errors/<R>/velocity            observation error qdot_hat - qdot, one series per joint [rad/s]
                                   (NaN where the DiagMsg of that seq never arrived)
    torques/<R>                    applied joint torques, one series per joint [N m]; the
                                   TruthMsg of step k is published before torque k exists, so it
                                   carries torque k-1, logged at t_k - T (not for k = 0)
    world/forces/<R>/{measured,desired}  the same forces as arrows at the fingertip centre,
                                   ARROW_M_PER_N metres per newton
    phase                          TextLog of the scenario phase, at every change
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr

from coop import models
from coop.scenario.desired_force import DesiredForce
from coop.scenario.task_path import TaskPath

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: Length of the force arrows in the 3D view per newton [m/N].
ARROW_M_PER_N = 0.004
#: The desired force is logged every this many samples, so that it draws as a dotted line.
DESIRED_EVERY = 4
MEASURED_COLOR = [
    [220, 60, 50],
    [40, 110, 220],
    [40, 160, 70],
    [230, 150, 30],
]  # per robot, in scenario order
#: Light grey: the desired force must show on the viewer's dark theme (near-black did not).
DESIRED_COLOR = [[200, 200, 200]]
AXES = ("x", "y", "z")


def robot_color(i: int) -> list[int]:
    """The colour of the i-th robot of the scenario (0-based), on every one of its measured
    entities: force series, tracking error and force arrow. Each of up to four robots has its
    own; a fifth and later ones reuse them in order."""
    return MEASURED_COLOR[i % len(MEASURED_COLOR)]


@dataclass
class Sample:
    """What the dashboard knows at one control step k (world frame, SI units).

    ``qdot_hat`` maps a robot to its velocity estimate from the DiagMsg of the same seq,
    or is missing for a robot whose DiagMsg did not arrive.
    """

    seq: int
    t: float
    phase: str
    q: dict
    qdot: dict
    tau: dict
    force_world: dict
    tip_pos: dict
    object_pos: np.ndarray
    object_quat: np.ndarray
    qdot_hat: dict


class SeriesLogger:
    """Sends batches of samples of ``scenario`` to the recording ``rec``."""

    def __init__(self, rec, scenario: Scenario, geometry=None):
        self.rec, self.scenario, self.geometry = rec, scenario, geometry
        self.robots = tuple(scenario.robot_names)
        self.push = {s.name: np.asarray(s.push_direction_in_world, float) for s in scenario.robots}
        self.paths = {
            s.name: TaskPath(scenario, s.name, models.fingertip_radius_m(s.model)) for s in scenario.robots
        }
        self.force_d = DesiredForce(scenario.force_segments)
        self.last_phase: str | None = None
        self.rows = 0  # samples sent so far

    def log_styles(self, n_joints: dict[str, int]) -> None:
        """Static series names and colours (before any data)."""
        rec = self.rec
        for i, r in enumerate(self.robots):
            color = robot_color(i)
            for a in AXES:
                rec.log(
                    f"forces/{r}/f{a}/measured",
                    rr.SeriesLines(names=[f"F_{a} measured"], colors=[color], widths=[1.5]),
                    static=True,
                )
                rec.log(
                    f"forces/{r}/f{a}/desired",
                    rr.SeriesPoints(
                        names=[f"F_{a} desired"], colors=DESIRED_COLOR, marker_sizes=[1.0], markers=["circle"]
                    ),
                    static=True,
                )
            n = n_joints[r]
            joints = [f"joint {j + 1}" for j in range(n)]
            rec.log(
                f"errors/{r}/tracking_mm",
                rr.SeriesLines(names=["tracking error"], colors=[color]),
                static=True,
            )
            rec.log(
                f"errors/{r}/velocity",
                rr.SeriesLines(names=[f"{j} qdot_hat - qdot" for j in joints]),
                static=True,
            )
            rec.log(f"torques/{r}", rr.SeriesLines(names=[f"tau {j}" for j in joints]), static=True)

    def send(self, batch: list[Sample]) -> None:
        """Send one batch (in increasing seq order)."""
        if not batch:
            return
        rec = self.rec
        t = np.array([s.t for s in batch])
        idx = [rr.TimeColumn("sim_time", duration=t)]
        first = self.rows
        keep_d = np.array([(first + i) % DESIRED_EVERY == 0 for i in range(len(batch))])
        idx_d = [rr.TimeColumn("sim_time", duration=t[keep_d])]
        lam = self.force_d.values(t)
        keep_tau = np.array([s.seq > 0 for s in batch])
        idx_tau = [rr.TimeColumn("sim_time", duration=t[keep_tau] - self.scenario.control_period_s)]
        for r in self.robots:
            f = np.array([s.force_world[r] for s in batch])
            fd = lam[:, None] * self.push[r]
            tip = np.array([s.tip_pos[r] for s in batch])
            for j, a in enumerate(AXES):
                rec.send_columns(
                    f"forces/{r}/f{a}/measured", indexes=idx, columns=rr.Scalars.columns(scalars=f[:, j])
                )
                if keep_d.any():
                    rec.send_columns(
                        f"forces/{r}/f{a}/desired",
                        indexes=idx_d,
                        columns=rr.Scalars.columns(scalars=fd[keep_d, j]),
                    )
            err_mm = 1e3 * np.linalg.norm(tip - self.paths[r].sample(t)[0], axis=1)
            rec.send_columns(
                f"errors/{r}/tracking_mm", indexes=idx, columns=rr.Scalars.columns(scalars=err_mm)
            )
            qdot = np.array([s.qdot[r] for s in batch])
            qdot_hat = np.array([s.qdot_hat.get(r, np.full(qdot.shape[1], np.nan)) for s in batch])
            rec.send_columns(
                f"errors/{r}/velocity", indexes=idx, columns=rr.Scalars.columns(scalars=qdot_hat - qdot)
            )
            if keep_tau.any():
                rec.send_columns(
                    f"torques/{r}",
                    indexes=idx_tau,
                    columns=rr.Scalars.columns(scalars=np.array([s.tau[r] for s in batch])[keep_tau]),
                )
            for kind, vec in (("measured", f), ("desired", fd)):
                rec.send_columns(
                    f"world/forces/{r}/{kind}",
                    indexes=idx,
                    columns=rr.Arrows3D.columns(vectors=ARROW_M_PER_N * vec, origins=tip),
                )
        if self.geometry is not None:
            self.geometry.send_poses(
                rec,
                t,
                {r: np.array([s.q[r] for s in batch]) for r in self.robots},
                np.array([s.object_pos for s in batch]),
                np.array([s.object_quat for s in batch]),
            )
        for s in batch:
            if s.phase != self.last_phase:
                rec.set_time("sim_time", duration=s.t)
                rec.log("phase", rr.TextLog(f"t = {s.t:.2f} s: phase {s.phase}", level="INFO"))
                self.last_phase = s.phase
        self.rows += len(batch)

    def log_arrow_styles(self) -> None:
        """Static colours of the force arrows (measured: robot colour, desired: dark)."""
        for i, r in enumerate(self.robots):
            self.rec.log(
                f"world/forces/{r}/measured",
                rr.Arrows3D.from_fields(colors=[robot_color(i)], radii=[0.002]),
                static=True,
            )
            self.rec.log(
                f"world/forces/{r}/desired",
                rr.Arrows3D.from_fields(colors=DESIRED_COLOR, radii=[0.0012]),
                static=True,
            )
