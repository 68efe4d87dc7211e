"""What the plant's start-up check costs (coop/runtime/agreement.py): the fields, and the queries.

Two figures, each the median of ``--repeats`` rounds in one process:

- ``fields``: :func:`coop.scenario.digest.role_fields` of every role of the scenario (each
  agent's part, then every robot as the dashboard's and the plant's), plus the DigestMsg
  encode and decode of each: what the roles compute before the check [ms];
- ``check``: :func:`coop.runtime.agreement.check_agents` then ``check_dashboards`` over real
  Zenoh on 127.0.0.1, from a router session (the plant) to one client session per agent and
  one for the dashboard, each serving its digest as the roles do (:func:`agreement.serve`):
  the plant's side of the check before its loop, its own fields included [ms].

Run: ``.venv/bin/python benchmarks/bench_startup_check.py [--scenario short] [--repeats 20]``.
The whole-command cost is a before/after of ``coop run --scenario short --viewer none``, in
alternated pairs (BENCHMARKS.md, 2026-12-24).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # run from a checkout


def time_fields(scenario) -> float:
    """One round of every role's fields, encoded and decoded [s]."""
    from bus_schema import DigestMsg
    from coop.runtime import agreement

    start = time.perf_counter()
    msgs = [agreement.agent_check(scenario, r) for r in scenario.robot_names]
    msgs.append(agreement.dashboard_check(scenario))
    for m in msgs:
        DigestMsg.decode(m.encode(), key="coop/b/digest")
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="short")
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()

    from bus_schema import keys
    from coop.runtime import agreement
    from coop.runtime.session import free_port, local_endpoint, make_config, open_session
    from coop.scenario import load_scenario
    from coop.scenarios import resolve_scenario_path

    scenario = load_scenario(resolve_scenario_path(args.scenario))
    time_fields(scenario)  # warm: imports, the version's and model files' caches
    fields_s = [time_fields(scenario) for _ in range(args.repeats)]

    run, ep = keys.new_run_id(), local_endpoint(free_port())
    refused: list[str] = []
    with open_session(make_config(listen=[ep])) as plant:
        clients = [open_session(make_config(connect=[ep])) for _ in range(len(scenario.robots) + 1)]
        sessions = [c.__enter__() for c in clients]
        served = [
            agreement.serve(s, keys.digest(run, r), agreement.agent_check(scenario, r), r, refused.append)
            for s, r in zip(sessions, scenario.robot_names, strict=False)
        ]
        served.append(
            agreement.serve(
                sessions[-1], keys.run_digest(run), agreement.dashboard_check(scenario), "d", refused.append
            )
        )
        time.sleep(0.5)  # the declarations reach the router
        check_s = []
        for _ in range(args.repeats + 1):
            start = time.perf_counter()
            assert agreement.check_agents(plant, run, scenario) is None
            assert agreement.check_dashboards(plant, run, scenario) is None
            check_s.append(time.perf_counter() - start)
        del served
        for c in clients:
            c.__exit__(None, None, None)
    assert refused == [], refused
    check_s = check_s[1:]  # the first query of a session sets up its routes
    print(f"scenario {args.scenario}, {len(scenario.robots)} robots, {args.repeats} rounds")
    for name, xs in (("fields", fields_s), ("check", check_s)):
        ms = sorted(x * 1e3 for x in xs)
        print(f"{name:7s} median {statistics.median(ms):7.2f} ms  min {ms[0]:7.2f}  max {ms[-1]:7.2f}")


if __name__ == "__main__":
    main()
