"""The start-up check's parts without a bus: DigestMsg (bus_schema/digest.py), the fields of what
a role runs (coop/scenario/digest.py) and the refusal's sentences (coop/runtime/agreement.py).
The bus side, with real processes, is tests/system/test_scenario_agreement.py."""

from __future__ import annotations

import hashlib
import json
import shutil
import tomllib
from pathlib import Path

import msgpack
import pytest

from bus_schema import MAX_PAYLOAD_BYTES, BusSchemaError, DigestMsg
from coop import models
from coop.results import rundir
from coop.runtime import agreement
from coop.scenario import digest, load_scenario, with_overrides
from coop.scenarios import available, resolve_scenario_path

REPO = Path(__file__).resolve().parents[2]
KEY = "coop/r1/a465/digest"


def bundled(name: str):
    return load_scenario(resolve_scenario_path(name))


def test_round_trip_and_wire_map():
    msg = DigestMsg("short", (("version", "0.4.1"), ("duration_s", "6.0")))
    assert DigestMsg.decode(msg.encode(), key=KEY) == msg
    wire = msgpack.unpackb(msg.encode())
    assert wire == {"v": 1, "n": "short", "f": ["version", "duration_s"], "x": ["0.4.1", "6.0"]}
    text = json.dumps([["version", "0.4.1"], ["duration_s", "6.0"]], separators=(",", ":"))
    assert msg.digest == hashlib.sha256(text.encode()).hexdigest()
    assert DigestMsg("other name", msg.fields).digest == msg.digest  # the name is no field
    assert DigestMsg("short", (("version", "0.4.1"), ("duration_s", "90.0"))).digest != msg.digest


def _crafted(**entries) -> bytes:
    m = {"v": 1, "n": "short", "f": ["a", "b"], "x": ["1", "2"], **entries}
    return msgpack.packb({k: v for k, v in m.items() if v is not None})


@pytest.mark.parametrize(
    "payload, kind",
    [
        (b"\xc1", "not_msgpack"),
        (msgpack.packb([1, 2]), "not_a_map"),
        (_crafted(v=2), "schema_version"),
        (_crafted(f=None), "missing_field"),
        (_crafted(n=None), "missing_field"),
        (_crafted(f="a"), "bad_type"),
        (_crafted(x=["1", 2]), "bad_type"),
        (_crafted(n=3), "bad_type"),
        (_crafted(x=["1"]), "shape"),
        (_crafted(f=["a", "a"]), "bad_type"),
        (_crafted(f=["", "b"]), "bad_type"),
        (_crafted(x=["1", "y" * MAX_PAYLOAD_BYTES]), "too_large"),
    ],
)
def test_untrusted_payloads_are_rejected_with_their_kind(payload, kind):
    with pytest.raises(BusSchemaError) as error:
        DigestMsg.decode(payload, key=KEY)
    assert error.value.kind == kind and error.value.key == KEY


def test_constructor_catches_sender_bugs():
    with pytest.raises(ValueError, match="unique"):
        DigestMsg("s", (("a", "1"), ("a", "2")))
    with pytest.raises(ValueError, match="strings"):
        DigestMsg("s", (("a", 1),))  # type: ignore[arg-type]


def test_differences_in_order_with_absent_fields():
    a = DigestMsg("s", (("x", "1"), ("y", "2"), ("z", "3")))
    b = DigestMsg("s", (("x", "1"), ("y", "5"), ("w", "9")))
    assert a.differences(b) == [("y", "2", "5"), ("z", "3", None), ("w", None, "9")]
    assert a.differences(a) == []


def test_the_version_field_is_the_installed_distributions():
    version = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    assert digest.role_fields(bundled("short"))[0] == ("version", version)


def test_the_same_values_give_the_same_fields_however_they_were_written(tmp_path):
    """By bundled name, from the run directory's scenario.toml (what `coop run` hands every
    role), from a renamed copy of the file, and as a base with changes against --set."""
    short = bundled("short")
    rundir.write_scenario(tmp_path, short)
    copy = tmp_path / "mine.toml"
    copy.write_text(resolve_scenario_path("short").read_text().replace('name = "short"', 'name = "mine"'))
    fields = digest.role_fields(short)
    assert digest.role_fields(load_scenario(tmp_path / rundir.SCENARIO)) == fields
    assert digest.role_fields(load_scenario(copy)) == fields
    derived = tmp_path / "derived.toml"
    derived.write_text('base = "short"\n[changes]\n"robots[1].gains.K_R" = [40, 20, 40.5]\n')
    changed = with_overrides(short, **{"robots[1].gains.K_R": [40.0, 20.0, 40.5]})
    assert digest.role_fields(load_scenario(derived)) == digest.role_fields(changed) != fields


def test_an_agents_fields_are_its_own_part_only():
    """An agent knows only its robot (agents.process.own_part) and l: its fields are those of
    its own part, name no other robot, and are what the plant computes for it."""
    from agents.process import own_part

    three = bundled("three_short")
    for robot in three.robot_names:
        fields = digest.role_fields(three, (robot,))
        assert fields == digest.role_fields(own_part(three, robot), (robot,))
        assert ("fingers", "3") in fields
        others = [r for r in three.robot_names if r != robot]
        assert not any(o in name for o in others for name, _ in fields), robot
        assert not any(f'"{o}"' in text for o in others for _, text in fields), robot


def test_first_difference_of_short_and_paper_names_the_field_and_both_values():
    plant = agreement.agent_check(bundled("short"), "a465")
    agent = agreement.agent_check(bundled("paper"), "a465")
    sentence = agreement.mismatch(plant, agent, "on the plant", "for agent a465")
    assert sentence == (
        "duration_s is 6.0 on the plant and 90.0 for agent a465 (25 more fields differ; "
        "scenario 'short' on the plant, 'paper' for agent a465)"
    )
    assert agreement.mismatch(plant, plant, "here", "there") is None


def test_a_changed_model_file_is_a_difference_of_that_file(tmp_path, monkeypatch):
    """Another host's installation with one mass changed in a255.xml: a copy of coop/models/
    stands in for it (the system test runs a real agent from such a copy)."""
    other = tmp_path / "models"
    shutil.copytree(models.MODELS_DIR, other)
    xml = (other / "a255.xml").read_text()
    i = xml.index('mass="')
    (other / "a255.xml").write_text(xml[: i + 6] + "9" + xml[i + 6 :])
    short = bundled("short")
    here = DigestMsg("short", digest.role_fields(short, ("a255",)))
    digest.model_sha256.cache_clear()
    monkeypatch.setattr(models, "MODELS_DIR", other)
    try:
        there = DigestMsg("short", digest.role_fields(short, ("a255",)))
    finally:
        digest.model_sha256.cache_clear()
    (field, mine, theirs), *rest = here.differences(there)
    assert rest == [] and field == "models.a255" and mine != theirs
    assert theirs == hashlib.sha256((other / "a255.xml").read_bytes()).hexdigest()[:16]
    sentence = agreement.mismatch(here, there, "here", "on the plant")
    assert sentence is not None and sentence.startswith(f"model file a255.xml (its SHA-256) is {mine} here")


def test_fields_are_named_for_the_sentence():
    assert agreement.describe("version") == "the coop-control version"
    assert agreement.describe("robots.a255.gains.K_R") == "robot a255's gains.K_R"
    assert agreement.describe("models.panda") == "model file panda.xml (its SHA-256)"
    assert agreement.describe("object.mass_kg") == "object.mass_kg"


def test_every_bundled_scenarios_check_is_far_below_the_payload_limit():
    sizes = {name: len(agreement.dashboard_check(bundled(name)).encode()) for name in available()}
    largest = max(sizes, key=sizes.__getitem__)
    # Measured 2026-12-24: four_short, 4229 bytes (123 fields); the limit is 65536.
    assert largest == "four_short" and sizes[largest] < 1.25 * 4229, sizes
    assert sizes[largest] < MAX_PAYLOAD_BYTES / 10
