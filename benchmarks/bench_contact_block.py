"""The agent's contact block: the numpy reference against agents.contact_block (Python floats).

    .venv/bin/python benchmarks/bench_contact_block.py [--n 3] [--repeats 5]

The block is what a step in contact computes around Pinocchio's two calls: J_phi^T and its
rate from the tip's Jacobians (agents.constraint.FaceConstraint.row), OneContact, Delta p and
pdot, (5) and (7) through ``combine`` (agents.reference), and the K_R and J_phi^T lambda_d terms
of (11). The float variant is :class:`agents.contact_block.ContactBlock`, as the controller
calls it (numpy arrays in and out). Both are checked equal to 1e-12 on the random state
(seed 1) before timing; prints one JSON line: min over ``--repeats`` of 20 000 calls, µs a call.
"""

from __future__ import annotations

import argparse
import json
import timeit

import numpy as np

from agents import reference
from agents.constraint import FaceConstraint, OneContact
from agents.contact_block import ContactBlock

LAMBDA, BETA = 21.0, 5.0  # the paper's Lambda [1/s], a beta [1/s]
PDOT_D, PDDOT_D, PHI_D, OFFSET = 0.01, 0.02, 0.1, 0.3


def state(n: int, seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=3)
    s = {k: rng.normal(size=n) for k in ("q_d", "qdot_d", "qddot_d", "q_hat", "qdot_hat", "qdot_o")}
    s.update(J=rng.normal(size=(3, n)), Jdot=rng.normal(size=(3, n)), p_tip=rng.normal(size=3))
    s.update(normal=normal / np.linalg.norm(normal), K_R=rng.uniform(1, 3, size=n), lambda_d=np.array([5.0]))
    face = FaceConstraint(normal=s["normal"], offset_m=OFFSET)
    s.update(face=face, block=ContactBlock(face, LAMBDA, BETA, s["K_R"]))
    return s


def numpy_block(s: dict):
    face = s["face"]
    o = OneContact(face.row(s["J"]), face.row(s["Jdot"]))
    delta_p = face.phi(s["p_tip"]) - PHI_D
    pdot = float(o.j @ s["qdot_o"])
    qr, qrr = reference.qdot_r_and_qddot_r_hat(
        o, s["q_d"], s["qdot_d"], s["qddot_d"], s["q_hat"], s["qdot_hat"], LAMBDA,
        PDOT_D, PDDOT_D, pdot, BETA, delta_p,
    )  # fmt: skip
    return qr, qrr, -s["K_R"] * (s["qdot_o"] - qr) - o.J_phi.T @ s["lambda_d"]


def float_block(s: dict):
    block = s["block"]
    return block(
        s["J"], s["Jdot"], s["p_tip"], s["q_d"], s["qdot_d"], s["qddot_d"], s["q_hat"], s["qdot_hat"],
        s["qdot_o"], PDOT_D, PDDOT_D, PHI_D, float(s["lambda_d"][0]),
    )  # fmt: skip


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
