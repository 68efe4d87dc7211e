"""A user's controller: a joint-space PD with gravity compensation and the desired force fed forward.

    tau = g(q) + K_p (q_d - q) + K_d (qdot_d - qdot) + J(q)^T n lambda_d(t)        [N m]

q_d, qdot_d: the inverse kinematics of the fingertip's desired path x_d(t); qdot: a backward
difference of the measured q over the periods since the last state; n: the push direction,
base frame (the force the fingertip applies on the object, into it); lambda_d(t): the desired
normal force [N] (0 outside the force segments). No observer. Gains [N m/rad], [N m s/rad] from
``[robots.controller_options]`` (kp, kd: one number, or one per joint).
"""

import numpy as np

from agents.controller_api import RobotContext


class JointPD:
    def __init__(self, scenario, robot, options):
        self.ctx = RobotContext(scenario, robot)
        self.kp = np.broadcast_to(np.asarray(options.get("kp", 400.0), float), (self.ctx.n,))
        self.kd = np.broadcast_to(np.asarray(options.get("kd", 10.0), float), (self.ctx.n,))
        self.q_last, self.error = None, np.zeros(self.ctx.n)

    def step(self, t_s, q_rad, periods=1):
        ctx = self.ctx
        q_d, qdot_d, _ = ctx.desired_joints(t_s)
        dt = periods * ctx.period_s
        qdot = np.zeros(ctx.n) if self.q_last is None else (q_rad - self.q_last) / dt
        self.q_last, self.error = q_rad.copy(), q_d - q_rad
        _, J = ctx.tip_jacobian_base(q_rad)
        push = J.T @ ctx.push_direction_base * ctx.desired_force_N(t_s)
        return ctx.gravity_torque_Nm(q_rad) + self.kp * self.error + self.kd * (qdot_d - qdot) + push

    def diagnostics(self):
        return {"error_mrad": 1e3 * self.error}
