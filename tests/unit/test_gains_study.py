"""Theorem 1's conditions (20)-(21), the computable parts (coop/analysis/gains_study.py).

(20) lambda_min(K_R) >= mu_1 + 1 + delta and (21) k_d >= (lambda_max(K_R) + omega) / lambda_h,
with mu_1 >= 0, delta > 0, omega > 0 unknown: the study checks lambda_min(K_R) > 1 and
k_d lambda_h > lambda_max(K_R), with lambda_h = min over q of lambda_min(H(q)) estimated on the
desired path and on 20000 seeded joint configurations (the smaller is used).

The values below are worked out by hand from the paper's gains (section 4: K_R1 = 80 I,
K_R2 = diag{40 20 40}, k_d = 12) and the measured lambda_h, which is checked on its own against
MuJoCo's inertia matrix. Relative tolerance of the arithmetic: 1e-12 (exact up to rounding).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from coop import models
from coop.analysis.gains_study import (
    JOINT_SAMPLES,
    SEED,
    gains_rows,
    joint_space_inertia_eigs,
    theorem1_check,
)
from coop.scenario import load_scenario
from coop.scenario.io import scenario_from_dict, scenario_to_dict
from coop.scenarios import resolve_scenario_path

#: min lambda_min(H(q)) over the JOINT_SAMPLES = 20000 seeded configurations [kg m^2] (measured;
#: the path of short.toml and paper.toml gives larger ones: 0.26750 and 0.12110).
LAMBDA_H = {"a465": 0.16537140728843833, "a255": 0.066160047850831}
REL = 1e-12


def test_paper_gains_by_hand():
    """a465: K_R = 80 I, k_d = 12: k_d lambda_h = 12 x 0.1653714 = 1.9844569 N m s, margin
    1.9844569 - 80 = -78.015543 N m s, smallest k_d = 80 / 0.1653714 = 483.75956 1/s.
    a255: K_R = diag{40 20 40}: lambda_min 20, lambda_max 40; 12 x 0.0661600 = 0.7939206,
    margin -39.206079, smallest k_d = 40 / 0.0661600 = 604.59448. (20) holds for both
    (80 > 1, 20 > 1); (21) fails for both: the paper's k_d is 40-50x too small for it."""
    c = theorem1_check((80.0, 80.0, 80.0), 12.0, LAMBDA_H["a465"])
    assert (c.lambda_min_K_R, c.lambda_max_K_R, c.k_d) == (80.0, 80.0, 12.0)
    assert c.kd_lambda_h == pytest.approx(1.9844568874612598, rel=REL)
    assert c.margin_21 == pytest.approx(-78.01554311253874, rel=REL)
    assert c.smallest_k_d == pytest.approx(483.759564677739, rel=REL)
    assert (c.holds_20, c.holds_21) == (True, False)
    c = theorem1_check((40.0, 20.0, 40.0), 12.0, LAMBDA_H["a255"])
    assert (c.lambda_min_K_R, c.lambda_max_K_R) == (20.0, 40.0)
    assert c.kd_lambda_h == pytest.approx(0.793920574209972, rel=REL)
    assert c.margin_21 == pytest.approx(-39.20607942579003, rel=REL)
    assert c.smallest_k_d == pytest.approx(604.594484124116, rel=REL)
    assert (c.holds_20, c.holds_21) == (True, False)


@pytest.mark.parametrize(
    "K_R,holds",
    [
        ((0.5, 80.0, 80.0), False),  # one joint below 1 is enough to break (20)
        ((1.0, 80.0, 80.0), False),  # the boundary: (20) needs mu_1 + 1 + delta with delta > 0
        ((1.001, 80.0, 80.0), True),
        ((80.0, 80.0, 80.0), True),
    ],
)
def test_condition_20_is_flagged(K_R, holds):
    assert theorem1_check(K_R, 1000.0, 1.0).holds_20 is holds


@pytest.mark.parametrize(
    "k_d,holds",
    [
        (12.0, False),  # the paper's
        (483.7, False),  # just below 80 / lambda_h = 483.7596
        (483.8, True),  # just above
        (600.0, True),  # margin 600 x 0.1653714 - 80 = 19.222844
    ],
)
def test_condition_21_is_flagged(k_d, holds):
    c = theorem1_check((80.0, 80.0, 80.0), k_d, LAMBDA_H["a465"])
    assert c.holds_21 is holds
    assert c.margin_21 == pytest.approx(k_d * LAMBDA_H["a465"] - 80.0, rel=REL)
    # (21) is set by the largest gain: raising one joint's K_R is enough to break it
    assert (
        theorem1_check(
            (80.0, 80.0, 80.0 + 1.1 * max(c.margin_21, 0.0) + 1e-9), k_d, LAMBDA_H["a465"]
        ).holds_21
        is False
    )


def test_lambda_h_must_be_positive():
    with pytest.raises(ValueError):
        theorem1_check((80.0, 80.0, 80.0), 12.0, 0.0)


@pytest.mark.parametrize("name", ["a465", "a255"])
def test_lambda_h_against_mujoco(name):
    """lambda_min(H(q)) of Pinocchio's CRBA (armature included) over the study's seeded samples
    equals that of MuJoCo's mass matrix (mj_fullM) at the same q, to 1e-12 kg m^2 (measured
    5.3e-16 for the a465, 3.3e-16 for the a255: rounding); the first 2000 samples of the 20000
    are compared, and the 20000 give LAMBDA_H."""
    n = 2000
    lo_pin, _ = joint_space_inertia_eigs(name, n=n)
    m = mujoco.MjModel.from_xml_path(str(models.model_path(name)))
    d = mujoco.MjData(m)
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    qs = np.random.default_rng(SEED).uniform(lo, hi, size=(n, m.nv))
    M = np.zeros((m.nv, m.nv))
    lo_mj = np.empty(n)
    for k, q in enumerate(qs):
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        lo_mj[k] = np.linalg.eigvalsh(M)[0]
    np.testing.assert_allclose(lo_pin, lo_mj, rtol=0, atol=1e-12)
    full, _ = joint_space_inertia_eigs(name)
    assert full.shape == (JOINT_SAMPLES,)
    assert full.min() == pytest.approx(LAMBDA_H[name], rel=REL)


def _short_with_gains(gains: dict[str, dict]):
    d = scenario_to_dict(load_scenario(resolve_scenario_path("short")))
    for r in d["robots"]:
        r["gains"].update(gains.get(r["name"], {}))
    return scenario_from_dict(d)


def test_study_rows_for_the_paper_gains_and_for_violating_ones():
    """The study's table (short.toml's path, 0.8 s): the paper's gains give (20) True, (21)
    False with the hand-computed figures; a465 with K_R = (0.5, 80, 80) is flagged on (20), a255
    with k_d = 700 passes (21) (700 x 0.0661600 - 40 = 6.312 N m s)."""
    header, rows, _ = gains_rows(load_scenario(resolve_scenario_path("short")))
    col = {h: i for i, h in enumerate(header)}
    by = {r[0]: r for r in rows}
    assert by["a465"][2:] == [
        "80",
        "80",
        "12",
        "0.26750",
        "1.23368",
        "0.16537",
        "1.9845",
        "-78.016",
        "483.8",
        "True",
        "False",
    ]
    assert by["a255"][2:] == [
        "20",
        "40",
        "12",
        "0.12110",
        "0.61123",
        "0.06616",
        "0.7939",
        "-39.206",
        "604.6",
        "True",
        "False",
    ]
    _, rows, _ = gains_rows(_short_with_gains({"a465": {"K_R": [0.5, 80.0, 80.0]}, "a255": {"k_d": 700.0}}))
    by = {r[0]: r for r in rows}
    assert by["a465"][col["(20) lambda_min(K_R) > 1"]] == "False"
    assert by["a465"][col["(21) k_d lambda_h > lambda_max(K_R)"]] == "False"
    assert by["a255"][col["(20) lambda_min(K_R) > 1"]] == "True"
    assert by["a255"][col["(21) k_d lambda_h > lambda_max(K_R)"]] == "True"
    assert by["a255"][col["(21) margin k_d lambda_h - lambda_max(K_R) [N m s]"]] == "6.312"
