"""The variants of each simulation study of ``coop study`` (see :mod:`coop.analysis.study`), and the
columns its table shows. A study is a function ``scenario -> list[Variant]``.

- ``velocity``: velocity estimators x sensing;
- ``gains-sweep``: k_d x Lambda;
- ``delay``: a torque bus delay of d in {0, 1, 2, 5} control periods x the control period T in
  {1, 2, 5} ms (the physics timestep stays 0.5 ms: physics_substeps = T / 0.5 ms), so the delay
  in seconds is d T, 0 to 25 ms;
- ``delay-gains``: at T = 4 ms (the real-time period on these machines), d in {0, 1, 2, 3}
  periods x K_R scaled by {1, 0.5, 0.25} (every robot): how far lowering K_R moves the delay limit;
- ``mismatch``: the agents' model of their arms (both arms alike): link masses and rotational
  inertias x {0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.2} with the true D, then D x {0, 0.5, 2} with
  the true masses (scenario ``robots[i].model_error``; the plant is never changed);
- ``mass``: the object's mass in MASSES_KG x force.tangential in {zero, weight_share} (issue
  13): how far the weight, carried by friction, leaks into the normal force without the
  weight-share feedforward, and what the feedforward leaves. The scenario's friction and
  desired normal force are kept.
- ``baselines``: every robot's controller in BASELINE_CONTROLLERS (the paper's
  controller-observer, the ``impedance`` and ``force_feedback`` baselines, agents/) x
  BASELINE_CONDITIONS: ideal encoders; 200 counts/deg plus 1e-4 rad of noise; a torque delay
  of 2 periods; the agents' link masses -10 %; a 1 kg box with the ``heavy`` scenario's
  settings (its [changes], the mass made 1 kg). force_feedback's robots have their wrist
  force sensor (``robots[i].force_sensor``); the others have none, as in the paper.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from coop.scenario import TANGENTIAL_FORCES

#: Physics timestep kept by the delay study when the control period changes [s].
PHYSICS_TIMESTEP_S = 0.0005
DELAY_PERIODS = (0, 1, 2, 5)
DELAY_CONTROL_PERIODS_S = (0.001, 0.002, 0.005)
DELAY_GAINS_PERIOD_S = 0.004
DELAY_GAINS_PERIODS = (0, 1, 2, 3)
K_R_SCALES = (1.0, 0.5, 0.25)
MASS_SCALES = (0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.2)
DAMPING_SCALES = (0.0, 0.5, 2.0)
MASSES_KG = (0.1, 0.2, 0.3, 0.5, 1.0, 2.0)

#: Metric columns per robot: (metrics.json key, column header with its unit, format).
ROBOT_COLUMNS = (
    ("force_rms_err_N", "force RMS err [N]", "{:.3f}"),
    ("track_rms_mm", "track RMS [mm]", "{:.3f}"),
    ("velocity_rms_err_rad_s", "vel. est. RMS err [rad/s]", "{:.4f}"),
    ("torque_chatter_Nm_s", "torque chatter RMS dtau/dt [N m/s]", "{:.1f}"),
)
#: Robot columns of the delay and mismatch studies: errors, their peaks, the largest torque.
ROBUSTNESS_COLUMNS = (
    ("force_rms_err_N", "force RMS err [N]", "{:.3f}"),
    ("force_max_err_N", "force max err [N]", "{:.2f}"),
    ("track_rms_mm", "track RMS [mm]", "{:.3f}"),
    ("track_max_mm", "track max [mm]", "{:.2f}"),
    ("torque_max_Nm", "max abs tau [N m]", "{:.1f}"),
)
#: The delay study also shows where a loop diverged, over the whole run (free motion included).
DELAY_ROBOT_COLUMNS = ROBUSTNESS_COLUMNS + (
    ("track_max_run_mm", "track max whole run [mm]", "{:.2f}"),
    ("track_diverged_s", "track > 10 mm at [s]", "{:.3f}"),
)
#: Object columns (metrics.json top-level keys) of the delay and mismatch studies.
LOSS_COLUMNS = (
    ("object_slip_mm", "slip [mm]", "{:.3f}"),
    ("object_creep_max_mm", "creep max [mm]", "{:.2f}"),
    ("object_lost_s", "object lost at [s]", "{:.3f}"),
    ("sim_time_s", "simulated [s]", "{:.2f}"),
    ("run_complete", "run complete", "{}"),
)


@dataclass(frozen=True)
class Variant:
    """One run of a study: ``label`` (a directory name), ``params`` (the table's parameter
    columns, in order) and ``overrides`` (keyword arguments of with_overrides)."""

    label: str
    params: dict
    overrides: dict = field(default_factory=dict)


def velocity_variants(scenario) -> list[Variant]:
    """Observer, difference (no filter; 20, 50, 100 Hz first-order filter) and oracle, each with
    ideal sensing, 200 counts/deg, and 200 counts/deg plus 1e-4 rad noise (seed 0)."""
    estimators = [
        ("observer", {"velocity": "observer"}),
        ("difference", {"velocity": "difference", "difference__filter_cutoff_hz": 0.0}),
    ]
    estimators += [
        (f"difference {hz:g} Hz", {"velocity": "difference", "difference__filter_cutoff_hz": hz})
        for hz in (20.0, 50.0, 100.0)
    ]
    estimators.append(("oracle", {"velocity": "oracle"}))
    sensings = [
        ("ideal", {"sensing__encoder_counts_per_deg": 0.0, "sensing__noise_std_rad": 0.0}),
        ("200 counts/deg", {"sensing__encoder_counts_per_deg": 200.0, "sensing__noise_std_rad": 0.0}),
        (
            "200 counts/deg + 1e-4 rad noise",
            {"sensing__encoder_counts_per_deg": 200.0, "sensing__noise_std_rad": 1e-4},
        ),
    ]
    out = []
    for sname, s in sensings:
        for ename, e in estimators:
            label = re.sub(r"[^A-Za-z0-9]+", "-", f"{ename}-{sname}").strip("-").lower()
            out.append(Variant(label, {"velocity": ename, "sensing": sname}, {**e, **s, "sensing__seed": 0}))  # type: ignore[dict-item]
    return out


def sweep_variants(scenario) -> list[Variant]:
    """k_d in {6, 12, 24} [1/s] x Lambda in {10, 20, 40} [1/s], the same for every robot."""
    out = []
    for kd in (6.0, 12.0, 24.0):
        for lam in (10.0, 20.0, 40.0):
            ov = {}
            for i in range(len(scenario.robots)):
                ov[f"robots[{i}].gains.k_d"] = kd
                ov[f"robots[{i}].gains.Lambda"] = lam
            out.append(Variant(f"kd{kd:g}-lambda{lam:g}", {"k_d [1/s]": kd, "Lambda [1/s]": lam}, ov))
    return out


def _period_and_delay(T: float, d: int) -> dict:
    """Overrides for control period T [s] (physics timestep kept at PHYSICS_TIMESTEP_S) and a
    torque delay of d periods."""
    return {
        "control_period_s": T,
        "physics_substeps": round(T / PHYSICS_TIMESTEP_S),
        "torque_delay_periods": d,
    }


def delay_variants(scenario) -> list[Variant]:
    """T in DELAY_CONTROL_PERIODS_S x d in DELAY_PERIODS; physics timestep PHYSICS_TIMESTEP_S."""
    out = []
    for T in DELAY_CONTROL_PERIODS_S:
        for d in DELAY_PERIODS:
            ms = round(T * 1000, 6)
            out.append(
                Variant(
                    f"T{ms:g}ms-d{d}",
                    {"T [ms]": f"{ms:g}", "delay [periods]": d, "delay [ms]": f"{d * ms:g}"},
                    _period_and_delay(T, d),
                )
            )
    return out


def delay_gains_variants(scenario) -> list[Variant]:
    """T = DELAY_GAINS_PERIOD_S, d in DELAY_GAINS_PERIODS x K_R (every robot's) times K_R_SCALES."""
    T = DELAY_GAINS_PERIOD_S
    ms = round(T * 1000, 6)
    out = []
    for scale in K_R_SCALES:
        for d in DELAY_GAINS_PERIODS:
            ov = _period_and_delay(T, d)
            for i, r in enumerate(scenario.robots):
                ov[f"robots[{i}].gains.K_R"] = [scale * k for k in r.gains.K_R]
            out.append(
                Variant(
                    f"kr{scale:g}-d{d}",
                    {
                        "K_R scale": f"{scale:g}",
                        "T [ms]": f"{ms:g}",
                        "delay [periods]": d,
                        "delay [ms]": f"{d * ms:g}",
                        "effective delay d T + T/2 [ms]": f"{(d + 0.5) * ms:g}",
                    },
                    ov,
                )
            )
    return out


def mismatch_variants(scenario) -> list[Variant]:
    """The agents' mass_scale in MASS_SCALES (D true), then damping_scale in DAMPING_SCALES
    (masses true); every robot alike."""
    grid = [(m, 1.0) for m in MASS_SCALES] + [(1.0, d) for d in DAMPING_SCALES]
    out = []
    for m, d in grid:
        ov = {}
        for i in range(len(scenario.robots)):
            ov[f"robots[{i}].model_error.mass_scale"] = m
            ov[f"robots[{i}].model_error.damping_scale"] = d
        out.append(Variant(f"mass{m:g}-damping{d:g}", {"mass scale": m, "damping scale": d}, ov))
    return out


def mass_variants(scenario) -> list[Variant]:
    """object.mass_kg in MASSES_KG x force.tangential in TANGENTIAL_FORCES."""
    return [
        Variant(
            f"m{m:g}kg-{t.replace('_', '-')}",
            {"mass [kg]": m, "force.tangential": t},
            {"object__mass_kg": m, "force.tangential": t},
        )
        for m in MASSES_KG
        for t in TANGENTIAL_FORCES
    ]


#: The controllers and the conditions of the baselines study (each robot alike).
BASELINE_CONTROLLERS = ("paper", "impedance", "force_feedback")
#: (condition, its overrides; "{i}" stands for every robot's index).
BASELINE_CONDITIONS: tuple[tuple[str, dict], ...] = (
    ("ideal encoders", {"sensing__encoder_counts_per_deg": 0.0, "sensing__noise_std_rad": 0.0}),
    (
        "200 counts/deg + 1e-4 rad noise",
        {"sensing__encoder_counts_per_deg": 200.0, "sensing__noise_std_rad": 1e-4, "sensing__seed": 0},
    ),
    ("torque delay 2 periods", {"torque_delay_periods": 2}),
    ("link masses -10 %", {"robots[{i}].model_error.mass_scale": 0.9}),
    ("1 kg box (heavy settings)", {"heavy": 1.0}),
)
BASELINE_COLUMNS = ROBUSTNESS_COLUMNS[:4]


def heavy_changes(scenario, mass_kg: float) -> dict:
    """The ``heavy`` scenario's [changes] (coop/scenarios/heavy.toml) with the box's mass made
    ``mass_kg``; a change of ``robots[j]`` is made for every robot of ``scenario``."""
    import tomllib

    from coop.scenarios import bundled

    with open(bundled("heavy"), "rb") as fh:
        changes = tomllib.load(fh)["changes"]
    out: dict = {}
    for key, value in changes.items():
        m = re.fullmatch(r"robots\[\d+\]\.(.+)", key)
        for i in range(len(scenario.robots)) if m else (None,):
            out[f"robots[{i}].{m.group(1)}" if m else key] = value
    out["object.mass_kg"] = mass_kg
    return out


def baselines_variants(scenario) -> list[Variant]:
    """BASELINE_CONTROLLERS x BASELINE_CONDITIONS (module docstring)."""
    out = []
    for controller in BASELINE_CONTROLLERS:
        for condition, changes in BASELINE_CONDITIONS:
            ov: dict = {}
            for key, value in changes.items():
                if key == "heavy":
                    ov.update(heavy_changes(scenario, value))
                elif "{i}" in key:
                    ov.update({key.format(i=i): value for i in range(len(scenario.robots))})
                else:
                    ov[key] = value
            for i in range(len(scenario.robots)):
                ov[f"robots[{i}].controller"] = controller
                ov[f"robots[{i}].force_sensor"] = controller == "force_feedback"
            label = re.sub(r"[^A-Za-z0-9]+", "-", f"{controller}-{condition}").strip("-").lower()
            out.append(Variant(label, {"controller": controller, "condition": condition}, ov))
    return out


#: Robot and object columns of the mass study.
MASS_ROBOT_COLUMNS = ROBUSTNESS_COLUMNS[:3]
MASS_OBJECT_COLUMNS = LOSS_COLUMNS[:3]

#: Studies that are computed, not simulated (:mod:`coop.analysis.gains_study`).
NUMERIC_STUDIES = ("gains",)
#: The Monte Carlo study (coop.analysis.robustness): its variants are seeded draws.
ROBUSTNESS = "robustness"

#: Simulation studies: name -> function(scenario) -> variants.
STUDIES = {
    "velocity": velocity_variants,
    "gains-sweep": sweep_variants,
    "delay": delay_variants,
    "delay-gains": delay_gains_variants,
    "mismatch": mismatch_variants,
    "mass": mass_variants,
    "baselines": baselines_variants,
}
#: Table columns of a study, (robot columns, object columns); ROBOT_COLUMNS and none otherwise.
COLUMNS = {
    "delay": (DELAY_ROBOT_COLUMNS, LOSS_COLUMNS),
    "delay-gains": (DELAY_ROBOT_COLUMNS, LOSS_COLUMNS),
    "mismatch": (ROBUSTNESS_COLUMNS, LOSS_COLUMNS),
    "mass": (MASS_ROBOT_COLUMNS, MASS_OBJECT_COLUMNS),
    "baselines": (BASELINE_COLUMNS, ()),
}
