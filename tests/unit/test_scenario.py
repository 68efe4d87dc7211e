"""Scenario loading, round trip, derived values, overrides and every validation rule."""

import copy
import dataclasses
import math
import tomllib

import numpy as np
import pytest
import tomli_w
from hypothesis import given
from hypothesis import strategies as st

from coop.errors import ConfigError
from coop.scenario import Scenario, load_scenario, scenario_from_dict, scenario_to_dict, with_overrides
from coop.scenarios import bundled

PAPER_FILE, SHORT_FILE = bundled("paper"), bundled("short")


def raw(path=PAPER_FILE) -> dict:
    with open(path, "rb") as fh:
        return tomllib.load(fh)


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(PAPER_FILE)


@pytest.fixture(scope="module")
def short() -> Scenario:
    return load_scenario(SHORT_FILE)


def test_paper_values(paper):
    assert (paper.name, paper.duration_s, paper.control_period_s, paper.velocity) == (
        "paper",
        90.0,
        0.001,
        "observer",
    )
    assert paper.n_steps == 90000 and paper.physics_timestep_s == 0.0005
    assert paper.robot_names == ("a465", "a255")
    a465, a255 = paper.robot("a465"), paper.robot("a255")
    assert a465.gains.Lambda == 21.0 and a465.gains.K_R == (80.0, 80.0, 80.0)
    assert a255.gains.Lambda == 20.0 and a255.gains.K_R == (40.0, 20.0, 40.0)
    assert a465.gains.k_d == a255.gains.k_d == 12.0
    # the two faces the paper pushes on
    centre_x = paper.object.center_on_stand_m[0]
    assert centre_x + a465.contact_offset_m[0] == pytest.approx(0.5530, abs=1e-12)
    assert centre_x + a255.contact_offset_m[0] == pytest.approx(0.8522, abs=1e-12)
    assert [p.name for p in paper.phases] == ["approach", "lift", "circles", "put_down", "return"]
    assert [s.kind for s in paper.force_segments] == ["ramp", "sine", "ramp"]
    assert paper.force_segments[1].rate_rad_s == pytest.approx(6 * math.pi / 40, abs=1e-15)
    assert paper.path.circle_omega_rad_s == pytest.approx(2 * math.pi, abs=1e-15)


@pytest.mark.parametrize("path", [PAPER_FILE, SHORT_FILE])
def test_file_has_exactly_the_dict_layout_and_round_trips(path):
    s = load_scenario(path)
    d = scenario_to_dict(s)
    assert d == raw(path)  # same keys, same values (15 == 15.0)
    assert scenario_from_dict(d) == s
    assert scenario_from_dict(tomllib.loads(tomli_w.dumps(d))) == s


def test_phases_and_constrained(paper):
    assert paper.phase_at(0.0).name == "approach" and not paper.constrained_at(14.999)
    assert paper.phase_at(15.0).name == "lift" and paper.constrained_at(15.0)
    assert paper.phase_at(20.0).name == "circles" and paper.phase_at(70.0).name == "put_down"
    assert paper.phase_at(75.0).name == "return" and not paper.constrained_at(90.0)
    assert paper.phase_at(-1.0).name == "approach" and paper.phase_at(1e9).name == "return"


def test_short_is_the_paper_compressed(paper, short):
    assert short.duration_s == 6.0 and short.n_steps == 6000
    # same arms, placement and object geometry; gains and mass may be tuned per scenario
    assert [dataclasses.replace(r, gains=None) for r in short.robots] == [
        dataclasses.replace(r, gains=None) for r in paper.robots
    ]
    assert dataclasses.replace(short.object, mass_kg=0.0) == dataclasses.replace(paper.object, mass_kg=0.0)
    assert [p.name for p in short.phases] == [p.name for p in paper.phases]
    assert [p.constrained for p in short.phases] == [p.constrained for p in paper.phases]
    P = short.path
    # the path's phases sit inside the scenario's phases, as in the paper
    assert short.phase_at(P.approach_start_s).name == "approach"
    assert short.phase_at(P.lift_start_s).name == "lift" and short.phase_at(P.lift_end_s).name == "lift"
    assert short.phase_at(P.circle_start_s).name == "circles"
    assert short.phase_at(P.circle_end_s).name == short.phase_at(P.put_down_start_s).name == "put_down"
    assert short.phase_at(P.put_down_end_s).name == "return" and P.return_end_s <= short.duration_s
    assert (P.circle_end_s - P.circle_start_s) * P.circle_omega_rad_s == pytest.approx(
        2 * math.pi
    )  # one circle
    for seg in short.force_segments:  # the force acts while constrained only
        assert short.constrained_at(seg.start_s) and short.constrained_at(seg.end_s - 1e-9)


def test_base_rotation(paper):
    np.testing.assert_allclose(paper.robot("a465").R_world_base, np.eye(3), atol=1e-15)
    R = paper.robot("a255").R_world_base
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], atol=1e-15)  # its x faces back
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_unknown_robot(paper):
    with pytest.raises(ConfigError, match="robot = 'nope' is invalid: use one of a465, a255"):
        paper.robot("nope")


def test_overrides_revalidate_and_leave_the_original(paper):
    s = with_overrides(paper, velocity="difference", control_period_s=0.002)
    assert (s.velocity, s.control_period_s, s.n_steps) == ("difference", 0.002, 45000)
    assert paper.velocity == "observer"
    s = with_overrides(paper, sensing__seed=7, **{"robots[1].gains.k_d": 10.0, "robots[0].gains.K_R[2]": 60})
    assert (
        s.sensing.seed == 7
        and s.robot("a255").gains.k_d == 10.0
        and s.robot("a465").gains.K_R == (80, 80, 60)
    )
    with pytest.raises(
        ConfigError, match="velocity = 'fast' is invalid: use one of observer, difference, oracle"
    ):
        with_overrides(paper, velocity="fast")
    with pytest.raises(ConfigError, match="^control_period_s = -0.001 is invalid"):
        with_overrides(paper, control_period_s=-0.001)
    with pytest.raises(ConfigError, match="sensing.colour"):
        with_overrides(paper, sensing__colour=1)
    with pytest.raises(ConfigError, match="no such field"):
        with_overrides(paper, **{"robots[5].name": "x"})


def test_any_number_of_robots():
    d = raw()
    one = scenario_from_dict(dict(d, robots=d["robots"][:1]))
    assert one.robot_names == ("a465",)
    three = copy.deepcopy(d["robots"]) + [dict(copy.deepcopy(d["robots"][0]), name="third")]
    assert scenario_from_dict(dict(d, robots=three)).robot_names == ("a465", "a255", "third")


def _set(path: str, value):
    """A mutation of the raw paper dict: set (or, with value ..., delete) the dotted path."""

    def mutate(d):
        keys = [int(k) if k.isdigit() else k for k in path.replace("[", ".").replace("]", "").split(".")]
        node = d
        for k in keys[:-1]:
            node = node[k]
        if value is ...:
            del node[keys[-1]]
        else:
            node[keys[-1]] = value

    return mutate


BAD = [  # (mutation, field the error must name, words the fix must contain)
    (_set("duration_s", ...), "duration_s", "required"),
    (_set("colour", "red"), "colour", "allowed keys are name, duration_s"),
    (
        _set("robots[1].gains.K_R", [40.0, 20.0]),
        "robots[1].gains.K_R",
        "3 numbers, one per joint of model 'a255'",
    ),
    (_set("robots[1].gains.K_R", [40.0, 0.0, 40.0]), "robots[1].gains.K_R[1]", "> 0"),
    (_set("robots[0].gains.Lambda", -21.0), "robots[0].gains.Lambda", "> 0"),
    (_set("robots[0].gains.k_d", 0), "robots[0].gains.k_d", "> 0"),
    (_set("robots[0].gains.beta", "1"), "robots[0].gains.beta", "number"),
    (_set("robots[0].gains.gamma", 1.0), "robots[0].gains.gamma", "allowed keys are Lambda, K_R, k_d, beta"),
    (
        _set("robots[1].push_direction_in_world", [-1.0, 0.1, 0.0]),
        "robots[1].push_direction_in_world",
        "unit",
    ),
    (_set("robots[1].name", "a465"), "robots[1].name", "unique"),
    (_set("robots[0].model", "ur5"), "robots[0].model", "a255, a465"),
    (_set("robots[0].ik_seed_rad", [0.0, 0.4]), "robots[0].ik_seed_rad", "3 numbers, one per joint"),
    (_set("robots[0].ik_seed_rad", []), "robots[0].ik_seed_rad", "one per joint"),
    (
        _set("robots[0].base_pos_in_world_m", [0.0, 0.0, 0.0, 0.0]),
        "robots[0].base_pos_in_world_m",
        "exactly 3",
    ),
    (_set("robots[0].initial_tip_pos_in_world_m", ...), "robots[0].initial_tip_pos_in_world_m", "required"),
    (_set("robots", []), "robots", "non-empty"),
    (_set("duration_s", 0.0), "duration_s", "> 0"),
    (_set("duration_s", float("nan")), "duration_s", "finite"),
    (_set("control_period_s", 0.0), "control_period_s", "> 0"),
    (_set("control_period_s", 0.0007), "control_period_s", "whole number"),
    (_set("physics_substeps", 0), "physics_substeps", "integer >= 1"),
    (_set("physics_substeps", 2.0), "physics_substeps", "integer"),
    (_set("physics_substeps", True), "physics_substeps", "integer"),
    (_set("velocity", "Observer"), "velocity", "observer, difference, oracle"),
    (_set("sensing.noise_std_rad", -1e-3), "sensing.noise_std_rad", ">= 0"),
    (_set("sensing.seed", -1), "sensing.seed", "integer >= 0"),
    (_set("difference.filter_cutoff_hz", 600.0), "difference.filter_cutoff_hz", "Nyquist"),
    (_set("phases[0].start_s", 1.0), "phases[0].start_s", "start at 0"),
    (_set("phases[2].start_s", 15.0), "phases[2].start_s", "> 15"),
    (_set("phases[4].start_s", 95.0), "phases[4].start_s", "< duration_s"),
    (_set("phases[1].constrained", "yes"), "phases[1].constrained", "true or false"),
    (_set("phases[1].name", "approach"), "phases[1].name", "unique"),
    (_set("force.segments[1].kind", "square"), "force.segments[1].kind", "ramp, sine"),
    (_set("force.segments[1].start_s", 24.0), "force.segments[1].start_s", "overlap"),
    (_set("force.segments[0].end_s", 15.0), "force.segments[0].end_s", "> start_s"),
    (_set("force.segments[2].end_s", 91.0), "force.segments[2].end_s", "duration_s"),
    (_set("force.segments[0].amplitude_N", 1.0), "force.segments[0].amplitude_N", "allowed keys"),
    (_set("force.segments[1].rate_rad_s", ...), "force.segments[1].rate_rad_s", "required"),
    (_set("path.lift_end_s", 14.0), "path.lift_end_s", "non-decreasing"),
    (_set("path.circle_start_s", 18.0), "path.circle_start_s", "lift_end_s"),
    (_set("path.approach_start_s", -1.0), "path.approach_start_s", "approach_start_s"),
    (_set("path.return_end_s", 95.0), "path.return_end_s", "duration_s"),
    (_set("path.circle_radius_m", -0.01), "path.circle_radius_m", ">= 0"),
    (_set("object.mass_kg", 0.0), "object.mass_kg", "> 0"),
    (_set("object.half_size_m", [0.1, 0.04]), "object.half_size_m", "exactly 3"),
    (_set("object.friction", [1.0, -0.005, 0.0]), "object.friction[1]", ">= 0"),
    (_set("object", 3), "object", "table"),
    (_set("robots[1].force_sensor", "yes"), "robots[1].force_sensor", "true or false"),
]


@pytest.mark.parametrize("mutate, field, fix", BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_bad_values_are_one_sentence_config_errors(mutate, field, fix):
    d = raw()
    mutate(d)
    with pytest.raises(ConfigError) as err:
        scenario_from_dict(d)
    assert err.value.field == field
    assert fix in err.value.fix
    assert str(err.value).startswith(f"{field} = ") and "\n" not in str(err.value)


def test_equal_path_times_are_allowed():
    d = raw()
    d["path"]["lift_end_s"] = d["path"]["circle_start_s"] = 20.0
    assert scenario_from_dict(d).path.lift_end_s == 20.0


def test_load_errors(tmp_path):
    with pytest.raises(ConfigError, match="readable"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(ConfigError, match="TOML syntax"):
        load_scenario(bad)


@given(
    seed=st.integers(0, 2**31),
    noise=st.floats(0.0, 1e-2),
    counts=st.floats(0.0, 1000.0),
    velocity=st.sampled_from(["observer", "difference", "oracle"]),
)
def test_round_trip_with_any_valid_sensing(seed, noise, counts, velocity):
    d = raw()
    d["sensing"] = {"encoder_counts_per_deg": counts, "noise_std_rad": noise, "seed": seed}
    d["velocity"] = velocity
    s = scenario_from_dict(d)
    assert scenario_from_dict(tomllib.loads(tomli_w.dumps(scenario_to_dict(s)))) == s


# --- a scenario that names a base (coop/scenario/io.py, load_scenario) ---

HEAVY_CHANGES = {
    "object.mass_kg": 2.0,
    "force.tangential": "dynamics_share",
    "robots[0].gains.beta": 5.0,
    "robots[1].gains.beta": 5.0,
}


@pytest.mark.parametrize("name, base", [("heavy", "paper"), ("heavy_short", "short")])
def test_heavy_is_its_base_with_four_changes(name, base, paper, short):
    original = {"paper": paper, "short": short}[base]
    assert raw(bundled(name))["base"] == base and raw(bundled(name))["changes"] == HEAVY_CHANGES
    heavy = load_scenario(bundled(name))
    assert heavy == with_overrides(original, name=name, **HEAVY_CHANGES)
    assert (heavy.object.mass_kg, heavy.force_tangential) == (2.0, "dynamics_share")
    assert [r.gains.beta for r in heavy.robots] == [5.0, 5.0]
    # everything else is the base's: change those five fields back and nothing differs
    undo = {"name": base, "object.mass_kg": 0.1, "force.tangential": "zero"}
    undo |= {f"robots[{i}].gains.beta": 20.0 for i in (0, 1)}
    assert with_overrides(heavy, **undo) == original


def test_a_base_beside_the_file_and_a_base_of_a_base(tmp_path, short):
    (tmp_path / "mine.toml").write_text('base = "short"\nname = "mine"\n[changes]\n"sensing.seed" = 7\n')
    (tmp_path / "child.toml").write_text('base = "mine.toml"\n[changes]\n"object.mass_kg" = 0.3\n')
    child = load_scenario(tmp_path / "child.toml")
    assert child == with_overrides(short, name="mine", sensing__seed=7, object__mass_kg=0.3)
    # a name under [changes] is a change like any other; the top-level name wins
    (tmp_path / "named.toml").write_text('base = "short"\nname = "top"\n[changes]\nname = "inner"\n')
    assert load_scenario(tmp_path / "named.toml").name == "top"


@pytest.mark.parametrize(
    "text, field, fix",
    [
        ('base = "paper"\nduration_s = 10.0\n', "duration_s", "only base, name and \\[changes\\]"),
        ('base = "nowhere"\n', "base", "name a bundled scenario"),
        ("base = 3\n", "base", "name a bundled scenario"),
        ('base = "paper"\nchanges = 2\n', "changes", "a table"),
        ('base = "paper"\n[changes]\n"object.weight_kg" = 2.0\n', "object.weight_kg", "unknown key"),
        ('base = "paper"\n[changes]\n"object.mass_kg" = -2.0\n', "object.mass_kg", "a number > 0"),
        ('base = "loop.toml"\n', "base", "its own base"),
    ],
)
def test_a_wrong_base_file_is_one_sentence(tmp_path, text, field, fix):
    path = tmp_path / "loop.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=fix) as e:
        load_scenario(path)
    assert e.value.field == field


def test_force_sensor_is_optional_and_written_only_where_set(paper):
    """robots[i].force_sensor: absent means false (the paper's arms sense no force), and a
    scenario without one writes the same file as before the field existed."""
    assert [r.force_sensor for r in paper.robots] == [False, False]
    assert all("force_sensor" not in r for r in scenario_to_dict(paper)["robots"])
    sensed = with_overrides(paper, **{"robots[1].force_sensor": True})
    assert [r.force_sensor for r in sensed.robots] == [False, True]
    d = scenario_to_dict(sensed)
    assert ["force_sensor" in r for r in d["robots"]] == [False, True]
    assert scenario_from_dict(tomllib.loads(tomli_w.dumps(d))) == sensed
