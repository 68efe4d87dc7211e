"""Time series and force arrows of a run, sent to Rerun in columns (one call per entity per batch).

A batch is a :class:`Columns` of N control steps: made from a list of :class:`Sample` (one per
TruthMsg the dashboard kept, the live view) with :meth:`Columns.from_samples`, or from the
plant's truth.npz, every step (:mod:`dashboards.truth_file`, the recording). Entities, on the
``sim_time`` timeline (duration, seconds of scenario time):

    forces/<R>/f{x,y,z}/measured   contact force the fingertip applies on the object, world frame [N]
    forces/<R>/f{x,y,z}/desired    lambda_d(t) n_R, n_R = the robot's push direction, world frame [N]
                                   (the first sample of every DESIRED_DT_S of sim time: drawn as dots)
    errors/<R>/tracking_mm         || tip_pos - tip_pos_desired ||, fingertip centre [mm]
    errors/<R>/velocity            observation error qdot_hat - qdot, one series per joint [rad/s]
                                   (NaN where the DiagMsg of that seq never arrived)
    diagnostics/<R>/<name>         a controller's named diagnostics (agents.controller_api's
                                   diagnostics(), the DiagMsg's "named"), one series per entry,
                                   at the sim times of the DiagMsgs that paired with a truth;
                                   none for the paper's controller-observer, whose values
                                   have their own entities
    torques/<R>                    applied joint torques, one series per joint [N m], at the start
                                   of the period they act over: truth.npz's row k at t_k; the
                                   TruthMsg of step k is published before torque k exists, so it
                                   carries torque k-1, logged at t_k - T (not for k = 0)
    world/forces/<R>/{measured,desired}  the same forces as arrows at the fingertip centre,
                                   ARROW_M_PER_N metres per newton
    phase                          TextLog of the scenario phase, at every change
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr

from coop import models
from coop.scenario.desired_force import DesiredForce
from coop.scenario.task_path import TaskPath
from dashboards import columns

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: Length of the force arrows in the 3D view per newton [m/N].
ARROW_M_PER_N = 0.004
#: The desired force is logged once per this much sim time [s], so that it draws as a dotted
#: line whatever the sample rate: every 4th live sample at 100 Hz, every 40th step at 1 kHz.
DESIRED_DT_S = 0.04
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
    or is missing for a robot whose DiagMsg did not arrive or carries none; ``named`` maps
    each robot whose DiagMsg arrived to its named diagnostics (name -> float64[k], maybe none).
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
    named: dict = field(default_factory=dict)


def named_columns(batch: list[Sample], robots) -> dict:
    """robot -> name -> (t (K,) [s], values (K, k)): each named diagnostic over the samples
    that carry it with the length it first came with."""
    out: dict = {r: {} for r in robots}
    for s in batch:
        for r, values in s.named.items():
            for name, v in values.items():
                rows = out[r].setdefault(name, ([], [], len(v)))
                if len(v) == rows[2]:
                    rows[0].append(s.t)
                    rows[1].append(v)
    return {r: {n: (np.array(t), np.array(v)) for n, (t, v, _) in d.items()} for r, d in out.items()}


@dataclass
class Columns:
    """N control steps as arrays, in increasing time (world frame, SI units); per robot R:
    ``q``, ``qdot``, ``qdot_hat`` (NaN where unknown) (N, n) [rad, rad/s]; ``tau`` (M, n) [N m]
    at sim times ``tau_t`` (M,) [s]; ``force_world``, ``tip_pos`` (N, 3) [N, m]. ``t`` (N,) [s],
    ``phase`` N names, ``object_pos`` (N, 3) [m], ``object_quat`` (N, 4) (w, x, y, z);
    ``named``: robot -> name -> (t, values), the named diagnostics (:func:`named_columns`)."""

    t: np.ndarray
    phase: list
    q: dict
    qdot: dict
    qdot_hat: dict
    tau: dict
    tau_t: np.ndarray
    force_world: dict
    tip_pos: dict
    object_pos: np.ndarray
    object_quat: np.ndarray
    named: dict = field(default_factory=dict)

    @classmethod
    def from_samples(cls, batch: list[Sample], robots, control_period_s: float) -> Columns:
        """A batch of live samples; each carries the torque of the step before (see above)."""
        t = np.array([s.t for s in batch])
        has_tau = np.array([s.seq > 0 for s in batch])

        def stack(attr: str, r: str, only_tau_rows: bool = False) -> np.ndarray:
            return np.array([getattr(s, attr)[r] for s, k in zip(batch, has_tau) if k or not only_tau_rows])

        qdot = {r: stack("qdot", r) for r in robots}
        return cls(
            t=t,
            phase=[s.phase for s in batch],
            q={r: stack("q", r) for r in robots},
            qdot=qdot,
            qdot_hat={
                r: np.array([s.qdot_hat.get(r, np.full(qdot[r].shape[1], np.nan)) for s in batch])
                for r in robots
            },
            tau={r: stack("tau", r, only_tau_rows=True) for r in robots},
            tau_t=t[has_tau] - control_period_s,
            force_world={r: stack("force_world", r) for r in robots},
            tip_pos={r: stack("tip_pos", r) for r in robots},
            object_pos=np.array([s.object_pos for s in batch]),
            object_quat=np.array([s.object_quat for s in batch]),
            named=named_columns(batch, robots),
        )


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
        self.last_desired = -1  # the DESIRED_DT_S slot of the last desired force sent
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
        """Send one batch of live samples (in increasing seq order)."""
        if batch:
            self.send_columns(Columns.from_samples(batch, self.robots, self.scenario.control_period_s))

    def _desired_rows(self, t: np.ndarray) -> np.ndarray:
        """Which rows carry a desired force: the first of each DESIRED_DT_S slot not sent yet."""
        slot = np.floor(t / DESIRED_DT_S + 1e-9).astype(np.int64)
        keep = np.empty(len(t), bool)
        keep[0] = slot[0] > self.last_desired
        keep[1:] = slot[1:] > slot[:-1]
        if keep.any():
            self.last_desired = int(slot[keep][-1])
        return keep

    def send_columns(self, c: Columns) -> None:
        """Send N steps: one send_columns call per entity (about 35 for two robots)."""
        if len(c.t) == 0:
            return
        rec = self.rec
        t = c.t
        # Arrow built here, not by rr.Scalars.columns & co.: half the CPU (dashboards.columns)
        idx = [columns.TimeIndex(t)]
        keep_d = self._desired_rows(t)
        idx_d = [columns.TimeIndex(t[keep_d])]
        lam = self.force_d.values(t)
        idx_tau = [columns.TimeIndex(c.tau_t)]
        for r in self.robots:
            f = c.force_world[r]
            fd = lam[:, None] * self.push[r]
            tip = c.tip_pos[r]
            for j, a in enumerate(AXES):
                rec.send_columns(f"forces/{r}/f{a}/measured", indexes=idx, columns=columns.scalars(f[:, j]))
                if keep_d.any():
                    rec.send_columns(
                        f"forces/{r}/f{a}/desired",
                        indexes=idx_d,
                        columns=columns.scalars(fd[keep_d, j]),
                    )
            err_mm = 1e3 * np.linalg.norm(tip - self.paths[r].sample(t)[0], axis=1)
            rec.send_columns(f"errors/{r}/tracking_mm", indexes=idx, columns=columns.scalars(err_mm))
            rec.send_columns(
                f"errors/{r}/velocity",
                indexes=idx,
                columns=columns.scalars(c.qdot_hat[r] - c.qdot[r]),
            )
            if len(c.tau_t):
                rec.send_columns(f"torques/{r}", indexes=idx_tau, columns=columns.scalars(c.tau[r]))
            for kind, vec in (("measured", f), ("desired", fd)):
                rec.send_columns(
                    f"world/forces/{r}/{kind}",
                    indexes=idx,
                    columns=columns.arrows(ARROW_M_PER_N * vec, tip),
                )
        self.send_named(c.named)
        if self.geometry is not None:
            self.geometry.send_poses(rec, t, c.q, c.object_pos, c.object_quat)
        for k, phase in enumerate(c.phase):
            if phase != self.last_phase:
                rec.set_time("sim_time", duration=float(t[k]))
                rec.log("phase", rr.TextLog(f"t = {t[k]:.2f} s: phase {phase}", level="INFO"))
                self.last_phase = phase
        self.rows += len(t)

    def send_named(self, named: dict) -> None:
        """The named diagnostics of :func:`named_columns`: one send_columns per name."""
        for r, by_name in named.items():
            for name, (t, values) in by_name.items():
                if len(t):
                    self.rec.send_columns(
                        f"diagnostics/{r}/{name}",
                        indexes=[columns.TimeIndex(t)],
                        columns=columns.scalars(values),
                    )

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
