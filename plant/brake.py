"""The plant's safe stop: what every arm does once the control loop cannot go on.

When an agent dies (its liveliness token disappears), a lockstep reply times out, or real-time
deadlines are missed too many times in a row, no torque from the bus can be trusted any more.
The plant then brakes every arm itself, for ``hold_s`` seconds of simulated time, before it
ends the run:

    tau_i = tau_f + K (q_f - q) - D qdot,   clipped to the actuator range,

with q_f the joint positions and tau_f the torque applied when the fault was detected. tau_f
already holds the arm against gravity and keeps pushing on the object, so the object stays
squeezed between the fingertips instead of dropping; the joint-space PD to the pose q_f with
its damping D stops every motion (a brake, not a controller: there is no task-space goal).
K and D are per joint, from the diagonal of MuJoCo's joint-space inertia M(q_f):
K_jj = w^2 M_jj, D_jj = 2 zeta w M_jj, a critically damped joint at ``BRAKE_HZ``.

Every braked period is recorded in truth.npz like a normal row (the agents' estimates are
NaN there), so the stop can be inspected and tested.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

#: Natural frequency of the joint brake [Hz].
BRAKE_HZ = 5.0
#: Damping ratio of the joint brake [1].
BRAKE_ZETA = 1.0
#: Default braked hold after a fault [s of simulated time].
HOLD_S = 1.0


def brake_gains(plant, name: str, hz: float = BRAKE_HZ, zeta: float = BRAKE_ZETA):
    """Stiffness K [N m/rad] and damping D [N m s/rad] of robot ``name``'s joints, per joint."""
    m, d = plant.model, plant.data
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    dof = plant.idx.robot_dof[name]
    Mjj = np.diag(M)[dof]
    w = 2 * math.pi * hz
    return w * w * Mjj, 2 * zeta * w * Mjj


def safe_stop(loop, k0: int, hold_s: float = HOLD_S) -> dict:
    """Brake every arm of ``loop`` (a :class:`plant.loop.PlantLoop`) from row ``k0`` on.

    Args:
        loop: the plant loop whose run stopped at control step ``k0`` (row k0 not recorded).
        k0: first control step of the stop.
        hold_s: how long to hold [s of simulated time]; cut at the scenario's end.

    Returns:
        A summary for metrics.json: "start_s", "hold_s" actually simulated [s],
        "steps", "object_displacement_mm" (object centre, start to end of the hold),
        "object_speed_max_m_s" and "arm_speed_max_rad_s" over the hold, "object_drop_mm"
        (how much lower the object ends than it started, >= 0 means it sank).
    """
    plant, rec, scenario = loop.plant, loop.recorder, loop.scenario
    T = scenario.control_period_s
    names = plant.robot_names
    steps = max(0, min(round(hold_s / T), scenario.n_steps - k0))
    hold = {}
    for name in names:
        K, D = brake_gains(plant, name)
        hold[name] = (plant.joint_positions(name), K, D, plant.robot_truth(name).tau.copy())
    pos0, _ = plant.object_pose()
    v_obj_max, v_arm_max = 0.0, 0.0
    for k in range(k0, k0 + steps):
        for name in names:
            q_f, K, D, tau_f = hold[name]
            tr = plant.robot_truth(name)
            tau = tau_f + K * (q_f - tr.q) - D * tr.qdot
            tr.tau = plant.apply_torques(name, tau)
            # no agent estimates in the stop: None, recorded as NaN
            rec.record_robot(k, name, tr, tr.q, None, None)
            v_arm_max = max(v_arm_max, float(np.max(np.abs(tr.qdot))))
        rec.record_object(k, *plant.object_pose())
        v_obj_max = max(v_obj_max, object_speed(plant))
        plant.step()
    pos1, _ = plant.object_pose()
    return {
        "start_s": k0 * T,
        "hold_s": steps * T,
        "steps": steps,
        "object_displacement_mm": float(np.linalg.norm(pos1 - pos0) * 1e3),
        "object_drop_mm": float((pos0[2] - pos1[2]) * 1e3),
        "object_speed_max_m_s": v_obj_max,
        "arm_speed_max_rad_s": v_arm_max,
    }


def object_speed(plant) -> float:
    """Linear speed of the object's centre [m/s] (its free joint's first three velocities)."""
    m = plant.model
    jnt = int(np.flatnonzero(m.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0])
    adr = int(m.jnt_dofadr[jnt])
    return float(np.linalg.norm(plant.data.qvel[adr : adr + 3]))
