"""Desired Cartesian path of one robot's fingertip-sphere centre, WORLD frame [m, m/s, m/s^2].

Grasp centre g(t) (the box centre, world), with c_s = object.center_on_stand_m, the circle
start point c0 = (c_s.x, c_s.y, circle_top_z_m) and the release point c_r = c_s + (0, 0, d_r),
d_r = path.put_down_clearance_m >= 0 (0 unless the scenario sets it):

    t <  lift_start                      g = c_s, at rest
    [lift_start, lift_end]               rest-to-rest quintic c_s -> c0
    [lift_end, circle_start]             quintic Hermite: c0 at rest -> circle state at circle_start
    [circle_start, circle_end]           the paper's circle, t_i = circle_start, phi = omega (t - t_i):
                                           x = c_s.x,  y = c_s.y + R sin(phi),  z = z_top + R cos(phi) - R
    [circle_end, put_down_start]         quintic Hermite: circle state at circle_end -> c0 at rest
    [put_down_start, put_down_end]       rest-to-rest quintic c0 -> c_r
    t >  put_down_end                    g = c_r, at rest (the fingertips leave from there)

Fingertip-sphere centre while holding (contact_offset and push_direction from the robot spec):

    h(t) = g(t) + contact_offset - fingertip_radius * push_direction

so the sphere touches the face at the contact point. Fingertip path x_d(t):

    t <  approach_start                  initial_tip_pos, at rest
    [approach_start, lift_start]         rest-to-rest quintic initial_tip_pos -> h(lift_start)
    [lift_start, put_down_end]           h(t)
    [put_down_end, return_end]           rest-to-rest quintic h(put_down_end) -> initial_tip_pos
    t >  return_end                      initial_tip_pos, at rest

Every piece is C2 at its ends (the quintics match position, velocity and acceleration), so
x_d, xdot_d, xddot_d are continuous, as the controller's qddot_d feed-forward needs. A
zero-length piece (two equal path times) is skipped; the path then jumps there.

With d_r > 0 the put-down lowers the object to just above its rest instead of into the stand:
the object's weight is released by the force ramp (it slides the last d_r down in the grip as
lambda_d falls below the friction its weight needs) rather than the fingertips dragging it down
onto the stand; see paper.toml for the measured effect.

The two 1 s blends of the paper scenario leave c0 at rest and reach the circle's velocity
R omega along +y: the quintic first backs off along -y, by at most (16/81) R omega T = 11.79 mm
at tau = 2/3 (R = 9.5 mm, omega = 2 pi rad/s, T = 1 s; the circle itself spans |y| <= 9.5 mm),
and dips in z by at most 0.01728 R omega^2 T^2 = 6.48 mm; the blend after the circles mirrors it.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import ArrayLike

from coop.errors import ConfigError
from coop.scenario.quintic import QuinticSegment
from coop.scenario.spec import Scenario

State = tuple[np.ndarray, np.ndarray, np.ndarray]  # position, velocity, acceleration, each (3,) or (N, 3)


class _Hold:
    """At rest at p."""

    def __init__(self, p: np.ndarray):
        self.p = np.asarray(p, dtype=float)

    def sample(self, t: np.ndarray) -> State:
        z = np.zeros((len(t), 3))
        return z + self.p, z, z.copy()


class _Circle:
    """The paper's circle in the y-z plane, started at its top point at t_i (module docstring)."""

    def __init__(self, x: float, y0: float, z_top: float, radius: float, omega: float, t_i: float):
        self.x, self.y0, self.z_top, self.R, self.w, self.t_i = x, y0, z_top, radius, omega, t_i

    def sample(self, t: np.ndarray) -> State:
        phi = self.w * (np.asarray(t, dtype=float) - self.t_i)
        s, c, R, w = np.sin(phi), np.cos(phi), self.R, self.w
        zero = np.zeros_like(phi)
        # same order of operations as the paper's formula, so it is reproduced to the last bit
        p = np.stack([zero + self.x, self.y0 + R * s, self.z_top + R * c - R], axis=1)
        v = np.stack([zero, R * w * c, -R * w * s], axis=1)
        a = np.stack([zero, -R * w * w * s, -R * w * w * c], axis=1)
        return p, v, a


class _Shifted:
    """Another path plus a constant offset."""

    def __init__(self, path: _Piecewise, offset: np.ndarray):
        self.path, self.offset = path, np.asarray(offset, dtype=float)

    def sample(self, t: np.ndarray) -> State:
        p, v, a = self.path.sample(t)
        return p + self.offset, v, a


class _Piecewise:
    """Segment k is used on [starts[k], starts[k+1]); the first from -inf, the last to +inf."""

    def __init__(self, pieces: list[tuple[float, object]]):
        # zero-length pieces would never be selected: drop them so that starts increase strictly
        kept = [(s, seg) for k, (s, seg) in enumerate(pieces) if k + 1 == len(pieces) or pieces[k + 1][0] > s]
        self.starts = [s for s, _ in kept]
        self.segments = [seg for _, seg in kept]

    def sample(self, t: ArrayLike) -> State:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        idx = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.segments) - 1)
        p, v, a = np.empty((len(t), 3)), np.empty((len(t), 3)), np.empty((len(t), 3))
        for k in np.unique(idx):
            m = idx == k
            p[m], v[m], a[m] = self.segments[k].sample(t[m])
        return p, v, a

    def __call__(self, t: float) -> State:
        k = max(bisect.bisect_right(self.starts, t) - 1, 0)
        segment = self.segments[k]
        if isinstance(segment, QuinticSegment):
            return segment(t)  # its scalar path, cheaper than a one-row sample
        p, v, a = segment.sample(np.array([float(t)]))  # type: ignore[attr-defined]
        return p[0], v[0], a[0]


def _rest(p: np.ndarray) -> State:
    return p, np.zeros(3), np.zeros(3)


def _state_at(segment: _Hold | _Circle | _Shifted, t: float) -> State:
    p, v, a = segment.sample(np.array([t]))
    return p[0], v[0], a[0]


def _blend(t0: float, t1: float, start: State, end: State) -> QuinticSegment | None:
    return QuinticSegment(t0, t1, *start, *end) if t1 > t0 else None


class TaskPath:
    """x_d(t), xdot_d(t), xddot_d(t) of the fingertip-sphere centre of robot `robot_name`.

    World frame, [m], [m/s], [m/s^2]. `fingertip_radius_m` is the radius of the sphere [m].
    """

    def __init__(self, scenario: Scenario, robot_name: str, fingertip_radius_m: float):
        if not (
            isinstance(fingertip_radius_m, (int, float))
            and math.isfinite(fingertip_radius_m)
            and fingertip_radius_m >= 0.0
        ):
            raise ConfigError("fingertip_radius_m", fingertip_radius_m, "write a finite number >= 0")
        robot, P = scenario.robot(robot_name), scenario.path
        self.scenario, self.robot_name, self.fingertip_radius_m = (
            scenario,
            robot_name,
            float(fingertip_radius_m),
        )
        cs = np.array(scenario.object.center_on_stand_m, dtype=float)
        c0 = np.array([cs[0], cs[1], P.circle_top_z_m])
        circle = _Circle(
            cs[0], cs[1], P.circle_top_z_m, P.circle_radius_m, P.circle_omega_rad_s, P.circle_start_s
        )
        rest, at = _rest, _state_at
        c_r = cs + np.array([0.0, 0.0, P.put_down_clearance_m])  # the release point (docstring)

        pieces = [
            (-math.inf, _Hold(cs)),
            (P.lift_start_s, _blend(P.lift_start_s, P.lift_end_s, rest(cs), rest(c0))),
            (P.lift_end_s, _blend(P.lift_end_s, P.circle_start_s, rest(c0), at(circle, P.circle_start_s))),
            (P.circle_start_s, circle),
            (
                P.circle_end_s,
                _blend(P.circle_end_s, P.put_down_start_s, at(circle, P.circle_end_s), rest(c0)),
            ),
            (P.put_down_start_s, _blend(P.put_down_start_s, P.put_down_end_s, rest(c0), rest(c_r))),
            (P.put_down_end_s, _Hold(c_r)),
        ]
        self._grasp = _Piecewise([(s, seg) for s, seg in pieces if seg is not None])

        self.hold_offset_m = np.array(
            robot.contact_offset_m, dtype=float
        ) - self.fingertip_radius_m * np.array(robot.push_direction_in_world, dtype=float)
        hold = _Shifted(self._grasp, self.hold_offset_m)
        tip0 = np.array(robot.initial_tip_pos_in_world_m, dtype=float)
        h_grasp, h_release = at(hold, P.lift_start_s)[0], at(hold, P.put_down_end_s)[0]
        pieces = [
            (-math.inf, _Hold(tip0)),
            (P.approach_start_s, _blend(P.approach_start_s, P.lift_start_s, rest(tip0), rest(h_grasp))),
            (P.lift_start_s, hold),  # type: ignore[list-item]
            (P.put_down_end_s, _blend(P.put_down_end_s, P.return_end_s, rest(h_release), rest(tip0))),
            (P.return_end_s, _Hold(tip0)),
        ]
        self._tip = _Piecewise([(s, seg) for s, seg in pieces if seg is not None])

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        """Sorted times [s] at which the fingertip path or the grasp-centre path changes piece."""
        return tuple(sorted({s for s in self._tip.starts + self._grasp.starts if math.isfinite(s)}))

    def __call__(self, t: float) -> State:
        """(x_d, xdot_d, xddot_d) at t [s], each np.ndarray(3), world frame."""
        return self._tip(t)

    def sample(self, t: ArrayLike) -> State:
        """Vectorised __call__: times (N,) -> three (N, 3) arrays."""
        return self._tip.sample(t)

    def grasp_centre(self, t: float) -> State:
        """(g, gdot, gddot) of the grasp centre at t [s], each np.ndarray(3), world frame."""
        return self._grasp(t)

    def sample_grasp_centre(self, t: ArrayLike) -> State:
        """Vectorised grasp_centre: times (N,) -> three (N, 3) arrays."""
        return self._grasp.sample(t)
