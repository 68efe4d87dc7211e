"""``coop plant``: the only process that simulates, and the one that writes the run directory.

Sequence:
  1. open the session (router, listening), declare the ``alive/plant`` token;
  2. wait until the agent of every robot of the scenario is alive (``--startup-timeout``),
     and ask each for its pid (:mod:`coop.hello`) for metrics.json;
  3. run :class:`plant.loop.PlantLoop` with a :class:`coop.zenoh_exchange.ZenohExchange`;
     on a fault of the exchange (an agent went away, a reply timed out, deadlines missed),
     brake every arm for ``HOLD_S`` of simulated time (:func:`plant.brake.safe_stop`) and
     record the fault in metrics.json's "faults" (:mod:`coop.faults`);
  4. ask every agent for its rejection counts (:func:`coop.faults.query_rejects`),
     publish the EndMsg, write truth.npz, metrics.json and scenario.toml into ``--out``,
     then wait (at most 2 s) for the other roles to leave, so that the router, which lives
     in this process, stays up until they have received the end.

The plant writes the run directory because it alone holds the truth; the dashboard only
watches. Exit status: 0 when the run completed; 1 on a fault (a reply timed out, an agent
went away, the physics failed; the run directory still holds the rows simulated so far);
130 on Ctrl-C.
"""

from __future__ import annotations

import gc
import os
import sys
import time
from pathlib import Path

import zenoh
from bus_schema import EndMsg, keys
from coop.errors import ConfigError, CoopError

#: How long the plant keeps its router up after the end, for the others to leave [s].
LINGER_S = 2.0
#: Braked hold after a fault of the exchange [s of simulated time].
HOLD_S = 1.0


def cmd_plant(args) -> int:
    """Entry point of ``coop plant``."""
    from coop.cli import default_out_dir, load_with_overrides
    from coop.errors import SimulationError
    from coop.experiment import finish, stop_steps, summarize
    from coop.faults import fault_record, query_rejects
    from plant.brake import safe_stop
    from coop.hello import query_pid
    from coop.role_common import Liveliness, sigterm_as_interrupt
    from coop.zenoh_exchange import ExchangeFault, ZenohExchange
    from coop.zenoh_session import config_from_args, open_session
    from plant.loop import PlantLoop

    sigterm_as_interrupt()
    scenario = load_with_overrides(args)
    if scenario.velocity == "oracle":
        raise ConfigError("--velocity", "oracle", "the oracle exists only with --transport inproc")
    if args.timeout <= 0:
        raise ConfigError("--timeout", args.timeout, "give a positive number of seconds")
    if args.truth_every < 0:
        raise ConfigError("--truth-every", args.truth_every, "give 0 (never) or a step count")
    run = keys.check_name("run", args.run)
    from coop.netfault import from_args as net_from_args

    net = net_from_args(args)
    steps = stop_steps(scenario, args.duration)
    out = Path(args.out) if args.out else default_out_dir(scenario.name)
    agents = {keys.agent_role(r): r for r in scenario.robot_names}
    loop = PlantLoop(scenario)  # before the wait: MuJoCo's set-up is not on the clock
    n = {r: len(loop.plant.idx.robot_dof[r]) for r in scenario.robot_names}

    from coop import rt_priority

    from coop import cpu_latency

    cpu_latency.hold(getattr(args, "cpu_dma_latency", cpu_latency.DEFAULT_US), "plant")
    priority = rt_priority.apply(args, "plant")  # before the session: its threads inherit it
    with open_session(config_from_args(args, connect_timeout_s=args.startup_timeout)) as session:
        exchange = ZenohExchange(session, run, scenario, n, mode=args.mode, timeout_s=args.timeout,
                                 deadline_s=args.deadline, truth_every=args.truth_every,
                                 object_pose=loop.plant.object_pose, net=net)
        running = [False]

        def on_change(role: str, alive: bool) -> None:
            if not alive and running[0] and role in agents:
                exchange.agent_gone(agents[role])

        live = Liveliness(session, run, on_change=on_change)
        token = session.liveliness().declare_token(keys.alive(run, keys.PLANT_ROLE))
        try:
            if not live.wait_for(lambda roles, seen: set(agents) <= roles, args.startup_timeout):
                missing = sorted(set(agents) - live.roles)
                print(f"coop plant: error: {', '.join(missing)} not on run {run} after "
                      f"{args.startup_timeout:g} s; start them with `coop agent --run {run} "
                      f"--robot NAME` and the same endpoints", file=sys.stderr)
                return 1
            pids = {r: query_pid(session, run, r) for r in scenario.robot_names}
        except KeyboardInterrupt:
            return 130
        running[0] = True
        faults: list[dict] = []
        stop_summary = None
        reason, status = "complete", 0
        start = time.perf_counter()
        T = scenario.control_period_s
        # Everything built so far lives to the end of the run: out of the collector's sight,
        # so that its full collections stay short (they walk only what the loop allocates).
        gc.freeze()
        try:
            loop.run(exchange, steps=steps)
        except ExchangeFault as error:
            faults.append(fault_record(error.role, error.kind, error.step * T, str(error),
                                       step=error.step, detected_unix_s=error.detected_unix_s))
            reason, status = "fault", 1
            # The exchange raised before row k was recorded: brake from row k on.
            stop_summary = safe_stop(loop, error.step, getattr(args, "hold", None) or HOLD_S)
            print(f"coop plant: fault: {error}; every arm braked for "
                  f"{stop_summary['hold_s']:g} s (object moved "
                  f"{stop_summary['object_displacement_mm']:.1f} mm)", file=sys.stderr)
        except CoopError as error:
            kind = "simulation" if isinstance(error, SimulationError) else "error"
            faults.append(fault_record(keys.PLANT_ROLE, kind, max(exchange.k, 0) * T, str(error),
                                       step=max(exchange.k, 0)))
            reason, status = "fault", 1
            print(f"coop plant: fault: {error}", file=sys.stderr)
        except KeyboardInterrupt:
            reason, status = "stopped", 130
        wall_s = time.perf_counter() - start
        running[0] = False
        exchange.close()
        k_last = max(exchange.k, 0)
        agent_rejects = {r: query_rejects(session, run, r) for r in scenario.robot_names}
        end = EndMsg(seq=k_last, sim_time_s=k_last * T, reason=reason,
                     detail=faults[0]["detail"] if faults else "")
        session.put(keys.end(run), end.encode(), congestion_control=zenoh.CongestionControl.BLOCK)
        truth = loop.recorder.truth()
        metrics = summarize(scenario, truth, transport="zenoh", mode=args.mode,
                            velocity=scenario.velocity, wall_s=wall_s, plant_pid=os.getpid(),
                            robot_pids=pids, faults=faults, compute_s=loop.compute_s,
                            torque_counters=loop.plant.counters,
                            extra={"loop_wall_s": loop.wall_s or wall_s, "run_id": run,
                                   "end_reason": reason, "safe_stop": stop_summary, "plant_rt_priority": priority,
                                   "net_faults": net.as_dict() if net is not None else None,
                                   **exchange.timing_metrics()})
        for r in scenario.robot_names:
            metrics["robots"][r]["agent_bus_rejects"] = agent_rejects[r]
        finish(out, scenario, truth, metrics)
        # Keep the router up until the others got the end (they drop their tokens).
        live.wait_for(lambda roles, seen: roles <= {keys.PLANT_ROLE}, LINGER_S)
        del token
    print(f"coop plant: {reason}; {metrics['steps']} steps in {wall_s:.2f} s, run directory {out}",
          file=sys.stderr if status else sys.stdout)
    return status
