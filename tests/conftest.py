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
