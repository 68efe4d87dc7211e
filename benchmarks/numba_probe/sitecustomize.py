"""An experiment, not the product: the agents' step with bench_numba_step.py's kernels, in a real run.

    PYTHONPATH=benchmarks/numba_probe .venv/bin/coop run --scenario short --mode realtime ...
    PYTHONPATH=benchmarks/numba_probe .venv/bin/coop run --transport inproc --no-dashboard

Python imports ``sitecustomize`` at start-up from the path. In an agent process (``coop.cli
agent``), and in a ``coop run --transport inproc``, this one replaces
:meth:`agents.controller.ControllerObserver.step` by a version that does the observer's
outputs, the contact block and the law around Pinocchio's two calls in numba kernels, for the
case the paper runs (velocity "observer", force.tangential "zero", one face). Every other case
(the first step, skipped states, another variant) takes the numpy step, on the same observer
state. The observer's update is done at once, not deferred. Needs numba (``pip install
numba``), which the project does not depend on.
"""

import sys

# An agent process, or a run in process (plant and agents in one), so that the lockstep loop in
# process can be timed with and without the kernels.
if "agent" in sys.argv[1:3] or ("run" in sys.argv[1:3] and "inproc" in sys.argv):
    import os

    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    import numpy as np
    import pinocchio as pin
    from bench_numba_step import kernels

    from agents import controller as _controller

    _obs, _ref, _law = kernels()
    # Compile (or load from numba's cache) now, before the first state: the run's CPU per step
    # counts from there.
    _v, _M = np.zeros(3), np.eye(3)  # J = I: a warm-up that divides by no zero
    _obs(_v, _v, _v, 1.0, 1.0)
    _ref(_M, _M, _v + 1.0, 0.0, _v, 0.0, _v, _v, _v, _v, _v, _v, 1.0, 0.0, 0.0, 1.0)
    _law(_v, _v, _v, _v, _v, _v, 0.0, _v, _v, 1.0, _v, _v, _v, 1.0)
    _reference_step = _controller.ControllerObserver.step

    def _fast_step(self, t, q, qdot_true=None, periods=1, defer_update=False):
        v = self.velocity
        if (
            v is None
            or periods != 1
            or self.velocity_variant != "observer"
            or self._f_t is not None
            or self.f_td_lever is not None
        ):
            return _reference_step(self, t, q, qdot_true, periods, defer_update)
        q = np.asarray(q, dtype=float)
        self.complete()
        ob = v.observer
        w = self._time_part(t)
        d = w.desired
        L, kd = self.Lambda, self.k_d
        z, qdot_hat, qdot_o = _obs(q, ob.q_hat, ob.qdot_o_hat, L, L + kd)
        m = self.model
        if w.constrained:
            p_tip, J, Jdot = m.tip_jacobian_and_rate(q, qdot_o)
            j, qdot_r, qddot_r = _ref(
                np.ascontiguousarray(J), np.ascontiguousarray(Jdot), self.face.normal,
                self.face.offset_m, p_tip, w.phi_d, d.q_d, d.qdot_d, d.qddot_d, ob.q_hat,
                qdot_hat, qdot_o, L, w.pdot_d, w.pddot_d, self.beta,
            )  # fmt: skip
            lam = float(w.lambda_d[0])
        else:  # free motion: Q = I, J_phi = 0
            j = np.zeros_like(q)
            qdot_r = d.qdot_d - L * (ob.q_hat - d.q_d)
            qddot_r = d.qddot_d - L * (qdot_hat - d.qdot_d)
            lam = 0.0
        q_hat = ob.q_hat
        rnea = pin.rnea(m.model, m.data, q, qdot_r, qddot_r)
        tau, ob.q_hat, ob.qdot_o_hat = _law(
            rnea, m.damping, self.K_R, qdot_o, qdot_r, j, lam, ob.q_hat, ob.qdot_o_hat,
            self.period_s, qdot_hat, qddot_r, z, ob._kd_L,
        )  # fmt: skip
        z_prev, self._z_prev = self._z_prev, z
        return _controller.StepOutput(
            tau, q_hat, qdot_hat, qdot_o, z, qdot_r, d.q_d, w.lambda_d, w.x_d_world,
            w.constrained, z_prev, self.period_s, self.Lambda,
        )  # fmt: skip

    _controller.ControllerObserver.step = _fast_step
