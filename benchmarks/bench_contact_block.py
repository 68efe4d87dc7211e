"""The agent's contact block in numpy (the project's code) against the same math in Python floats.

    .venv/bin/python benchmarks/bench_contact_block.py [--n 3] [--repeats 5]

The block is what a step in contact computes around Pinocchio's two calls: J_phi^T and its
rate from the tip's Jacobians (agents.constraint.FaceConstraint.row), OneContact, Delta p and
pdot, (5) and (7) through ``combine`` (agents.reference), the K_R and J_phi^T lambda_d terms of
(11) and the observer's Euler step (13). The Python-float variant is n-general (list
comprehensions), takes the numpy arrays in and gives numpy arrays out, as a kernel inside the
step would. Both are checked equal to 1e-12 on the random state (seed 1) before timing; prints
one JSON line: min over ``--repeats`` of 20 000 calls, µs a call.
"""

from __future__ import annotations

import argparse
import json
import timeit

import numpy as np

from agents import reference
from agents.constraint import OneContact

LAMBDA, BETA, T = 21.0, 5.0, 0.001  # the paper's Lambda [1/s], beta [1/s], the period [s]
PDOT_D, PDDOT_D, PHI_D, OFFSET = 0.01, 0.02, 0.1, 0.3


def state(n: int, seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=3)
    s = {k: rng.normal(size=n) for k in ("q_d", "qdot_d", "qddot_d", "q_hat", "qdot_hat", "qdot_o")}
    s.update(J=rng.normal(size=(3, n)), Jdot=rng.normal(size=(3, n)), p_tip=rng.normal(size=3))
    s.update(normal=normal / np.linalg.norm(normal), K_R=rng.uniform(1, 3, size=n), lambda_d=np.array([5.0]))
    return s


def numpy_block(s: dict):
    out = -s["normal"]
    o = OneContact(out @ s["J"], out @ s["Jdot"])
    delta_p = float(OFFSET - s["normal"] @ s["p_tip"]) - PHI_D
    pdot = float(o.j @ s["qdot_o"])
    qr, qrr = reference.qdot_r_and_qddot_r_hat(
        o, s["q_d"], s["qdot_d"], s["qddot_d"], s["q_hat"], s["qdot_hat"], LAMBDA,
        PDOT_D, PDDOT_D, pdot, BETA, delta_p,
    )  # fmt: skip
    extra = -s["K_R"] * (s["qdot_o"] - qr) - o.J_phi.T @ s["lambda_d"]
    return qr, qrr, extra, s["q_hat"] + T * s["qdot_hat"]


def float_block(s: dict):
    J, Jd, nr = s["J"].tolist(), s["Jdot"].tolist(), s["normal"].tolist()
    n = len(J[0])
    j = [-(nr[0] * J[0][c] + nr[1] * J[1][c] + nr[2] * J[2][c]) for c in range(n)]
    jd = [-(nr[0] * Jd[0][c] + nr[1] * Jd[1][c] + nr[2] * Jd[2][c]) for c in range(n)]
    inv = 1.0 / sum(x * x for x in j)
    c2 = 2.0 * sum(a * b for a, b in zip(jd, j)) * inv * inv
    jp = [x * inv for x in j]
    jpd = [a * inv - b * c2 for a, b in zip(jd, j)]
    p = s["p_tip"].tolist()
    delta_p = (OFFSET - (nr[0] * p[0] + nr[1] * p[1] + nr[2] * p[2])) - PHI_D
    q_d, qdot_d, qddot_d = s["q_d"].tolist(), s["qdot_d"].tolist(), s["qddot_d"].tolist()
    q_hat, qdot_hat, qdot_o = s["q_hat"].tolist(), s["qdot_hat"].tolist(), s["qdot_o"].tolist()
    pdot = sum(a * b for a, b in zip(j, qdot_o))
    a = [x - LAMBDA * (y - w) for x, y, w in zip(qdot_d, q_hat, q_d)]
    b = [x - LAMBDA * (y - w) for x, y, w in zip(qddot_d, qdot_hat, qdot_d)]
    f, g = PDOT_D - BETA * delta_p, PDDOT_D - BETA * (pdot - PDOT_D)
    s1 = f - sum(x * y for x, y in zip(j, a))
    s2 = g - sum(x * y for x, y in zip(j, b)) - sum(x * y for x, y in zip(jd, a))
    qr = [x + y * s1 for x, y in zip(a, jp)]
    qrr = [x + y * s2 + w * s1 for x, y, w in zip(b, jp, jpd)]
    lam = float(s["lambda_d"][0])
    extra = [-k * (x - y) - jj * lam for k, x, y, jj in zip(s["K_R"].tolist(), qdot_o, qr, j)]
    q_next = [x + T * y for x, y in zip(q_hat, qdot_hat)]
    return np.array(qr), np.array(qrr), np.array(extra), np.array(q_next)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3, help="joints")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    s = state(args.n)
    for x, y in zip(numpy_block(s), float_block(s)):
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-12)
    row = {"n": args.n}
    for name, f in (("numpy_us", numpy_block), ("floats_us", float_block)):
        row[name] = round(
            min(timeit.repeat(lambda f=f: f(s), number=20_000, repeat=args.repeats)) / 20_000 * 1e6, 2
        )
    print(json.dumps(row))


if __name__ == "__main__":
    main()
