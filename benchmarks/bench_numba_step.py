"""Would numba pay for the agent's step? The paper's step in contact, numpy against numba kernels.

    .venv/bin/pip install numba          # not a dependency of the project: this script only
    .venv/bin/python benchmarks/bench_numba_step.py [--steps 2000] [--repeats 7]

The reference is :meth:`agents.controller.ControllerObserver.step` (numpy). The candidate
keeps the same two Pinocchio calls (the tip's J and dJ/dt along qdot_o, and the RNEA of (11))
and the same tabulated time part, and does everything between them in three ``@njit`` kernels:

- the observer's outputs, z = q - q_hat, qdot_hat (13), qdot_o (8);
- the contact block: J_phi^T = -J^T n and its rate, Property 5 for one contact, (2)'s
  Delta p, and the sums (5) and (7) (:class:`agents.constraint.OneContact`);
- the law (11) after the RNEA, and the observer's update (13)-(14).

Both run the same steps of the paper's circles (from t = 30 s, the desired path standing in for
the measured positions, as ``bench_agent_step.py``), each with its own observer state. The
script checks that the torques agree to 1e-12 (relative) at every step, then prints the hot
step [µs] of each (min and median of the repeats), and numba's import and compile times.
Only the paper's case is covered: robot a465, one contact face, ``force.tangential = "zero"``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

T0_S = 30.0


def kernels():
    """The three kernels, compiled (cached beside this file by numba)."""
    from numba import njit

    @njit(cache=True)
    def observer_outputs(q, q_hat, qdot_o_hat, L, L_plus_kd):
        n = q.shape[0]
        z, qdot_hat, qdot_o = np.empty(n), np.empty(n), np.empty(n)
        for i in range(n):
            z[i] = q[i] - q_hat[i]
            qdot_hat[i] = qdot_o_hat[i] + L_plus_kd * z[i]
            qdot_o[i] = qdot_hat[i] - L * z[i]
        return z, qdot_hat, qdot_o

    @njit(cache=True)
    def contact_references(J, Jdot, normal, offset, p_tip, phi_d, q_d, qdot_d, qddot_d, q_hat,
                           qdot_hat, qdot_o, L, pdot_d, pddot_d, beta):  # fmt: skip
        n = J.shape[1]
        j, jd = np.zeros(n), np.zeros(n)
        for c in range(n):
            for r in range(3):
                j[c] -= normal[r] * J[r, c]
                jd[c] -= normal[r] * Jdot[r, c]
        jj, jdj = 0.0, 0.0
        for c in range(n):
            jj += j[c] * j[c]
            jdj += jd[c] * j[c]
        inv = 1.0 / jj
        np_ = 0.0
        for r in range(3):
            np_ += normal[r] * p_tip[r]
        delta_p = (offset - np_) - phi_d
        pdot = 0.0
        for c in range(n):
            pdot += j[c] * qdot_o[c]
        f = pdot_d - beta * delta_p
        g = pddot_d - beta * (pdot - pdot_d)
        a, b = np.empty(n), np.empty(n)
        ja, jb, jda = 0.0, 0.0, 0.0
        for c in range(n):
            a[c] = qdot_d[c] - L * (q_hat[c] - q_d[c])
            b[c] = qddot_d[c] - L * (qdot_hat[c] - qdot_d[c])
            ja += j[c] * a[c]
            jb += j[c] * b[c]
            jda += jd[c] * a[c]
        s1 = f - ja
        s2 = g - jb - jda
        qdot_r, qddot_r = np.empty(n), np.empty(n)
        for c in range(n):
            jp = j[c] * inv
            jpd = jd[c] * inv - j[c] * (2.0 * jdj * inv * inv)
            qdot_r[c] = a[c] + jp * s1
            qddot_r[c] = b[c] + jp * s2 + jpd * s1
        return j, qdot_r, qddot_r

    @njit(cache=True)
    def law_and_update(rnea, damping, K_R, qdot_o, qdot_r, j, lambda_d, q_hat, qdot_o_hat, T,
                       qdot_hat, qddot_r, z, kd_L):  # fmt: skip
        n = rnea.shape[0]
        tau, q_hat_new, qdot_o_hat_new = np.empty(n), np.empty(n), np.empty(n)
        for c in range(n):
            tau[c] = (rnea[c] + damping[c] * qdot_r[c]) - K_R[c] * (qdot_o[c] - qdot_r[c]) - j[c] * lambda_d
            q_hat_new[c] = q_hat[c] + T * qdot_hat[c]
            qdot_o_hat_new[c] = qdot_o_hat[c] + T * (qddot_r[c] + kd_L * z[c])
        return tau, q_hat_new, qdot_o_hat_new

    return observer_outputs, contact_references, law_and_update


class NumbaStep:
    """The paper's step in contact with the kernels: same inputs and torque as the reference."""

    def __init__(self, controller, kernel_fns):
        import pinocchio as pin

        self.pin = pin
        self.c = controller
        self.k_obs, self.k_ref, self.k_law = kernel_fns
        self.q_hat = None
        self.qdot_o_hat = None

    def step(self, t: float, q: np.ndarray) -> np.ndarray:
        c = self.c
        if self.q_hat is None:
            self.q_hat, self.qdot_o_hat = q.copy(), np.zeros_like(q)
        w = c.time_parts(t)
        d = w.desired
        L, kd = c.Lambda, c.k_d
        z, qdot_hat, qdot_o = self.k_obs(q, self.q_hat, self.qdot_o_hat, L, L + kd)
        p_tip, J, Jdot = c.model.tip_jacobian_and_rate(q, qdot_o)
        face = c.face
        j, qdot_r, qddot_r = self.k_ref(
            np.ascontiguousarray(J), np.ascontiguousarray(Jdot), face.normal, face.offset_m, p_tip,
            w.phi_d, d.q_d, d.qdot_d, d.qddot_d, self.q_hat, qdot_hat, qdot_o, L, w.pdot_d,
            w.pddot_d, c.beta,
        )  # fmt: skip
        m = c.model
        rnea = self.pin.rnea(m.model, m.data, q, qdot_r, qddot_r)
        tau, self.q_hat, self.qdot_o_hat = self.k_law(
            rnea, m.damping, c.K_R, qdot_o, qdot_r, j, float(w.lambda_d[0]), self.q_hat,
            self.qdot_o_hat, c.period_s, qdot_hat, qddot_r, z, kd * L,
        )  # fmt: skip
        return tau


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    from agents.controller import ControllerObserver
    from coop.scenario import load_scenario
    from coop.scenarios import bundled

    start = time.perf_counter()
    import numba  # noqa: F401

    import_s = time.perf_counter() - start
    sc = load_scenario(bundled("paper"))
    T, k0 = sc.control_period_s, round(T0_S / sc.control_period_s)
    start = time.perf_counter()
    fns = kernels()
    probe = ControllerObserver(sc, "a465")
    q_probe = probe.time_parts.q_d[k0]
    NumbaStep(probe, fns).step(k0 * T, q_probe)  # first call: compile, or load numba's cache
    compile_s = time.perf_counter() - start

    ref, cand = ControllerObserver(sc, "a465"), None
    cand = NumbaStep(ControllerObserver(sc, "a465"), fns)
    q_d = ref.time_parts.q_d[k0 : k0 + args.steps]
    worst = 0.0
    for i in range(args.steps):
        t = (k0 + i) * T
        a, b = ref.step(t, q_d[i]).tau, cand.step(t, q_d[i])
        worst = max(worst, float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(a))))))
    assert worst < 1e-12, f"the kernels' torque differs from the reference by {worst:.3g} (relative)"

    def timed(make):
        per_step = []
        for _ in range(args.repeats):
            s = make()
            begin = time.perf_counter()
            for i in range(args.steps):
                s((k0 + i) * T, q_d[i])
            per_step.append((time.perf_counter() - begin) / args.steps * 1e6)
        return per_step

    numpy_us = timed(lambda: ControllerObserver(sc, "a465").step)
    numba_us = timed(lambda: NumbaStep(ControllerObserver(sc, "a465"), fns).step)
    print(
        json.dumps(
            {
                "robot": "a465",
                "steps": args.steps,
                "torque_max_rel_diff": worst,
                "numpy_us_min": round(min(numpy_us), 1),
                "numpy_us_median": round(statistics.median(numpy_us), 1),
                "numba_us_min": round(min(numba_us), 1),
                "numba_us_median": round(statistics.median(numba_us), 1),
                "numba_import_s": round(import_s, 2),
                "first_call_s": round(compile_s, 2),
            }
        )
    )


if __name__ == "__main__":
    main()
