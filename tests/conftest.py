"""Settings every test shares.

Hypothesis: no per-example deadline, and examples drawn from a fixed seed. Its default
deadline (200 ms) is a wall-clock bound: on a host loaded by two CPU hogs a 0.02 ms example of
tests/unit/test_bus_schema_keys.py took 584 ms and failed as "flaky" (2026-12-24, the stress
harness's condition, 1c8b275). A test here must not depend on the host's speed; the property
is what it checks. ``derandomize``: every random source has a seed (the same examples on
every run, so a failure reproduces).
"""

from __future__ import annotations

from hypothesis import settings

settings.register_profile("coop", deadline=None, derandomize=True)
settings.load_profile("coop")


def pytest_collection_modifyitems(session, config, items) -> None:
    """Under mutmut, run a mutant's tests fastest first (pytest's -x then stops at the first
    that kills it): mutmut hands them over as a set, so a 10 s closed-loop test often ran
    before the 1 ms unit test that fails on the same mutant. mutmut names the mutant in
    MUTANT_UNDER_TEST and records each test's duration in mutmut-stats.json (the working
    directory is its mutants/ copy). Outside mutmut, the order is pytest's."""
    import json
    import os
    from pathlib import Path

    if "__mutmut_" not in os.environ.get("MUTANT_UNDER_TEST", ""):
        return
    stats = Path("mutmut-stats.json")
    if not stats.is_file():
        return
    duration = json.loads(stats.read_text()).get("duration_by_test", {})
    items.sort(key=lambda item: duration.get(item.nodeid, 0.0))
