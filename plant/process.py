"""The plant process (``coop plant``): the only one that simulates, and the one that writes
the run directory. :func:`main` is its entry point: it takes :class:`coop.options.PlantOptions`
and parses no flag (the ``coop`` command does, :mod:`coop.cli`).

Sequence:
  1. open the session (router, listening), declare the ``alive/plant`` token;
  2. wait until the agent of every robot of the scenario is alive (``--startup-timeout``),
     check that each runs what the plant runs (:mod:`coop.runtime.agreement`: the scenario's
     values, the model files, the version; a difference refuses the run, below), and ask
     each for its pid (:mod:`coop.runtime.queries`) for metrics.json; with
     ``--await-dashboard S``, wait up to S s more for a dashboard ready to record, and check
     the dashboard that is there the same way (one that joins later is checked when it
     joins, and only it stops if it differs);
  3. run :class:`plant.loop.PlantLoop` with a :class:`plant.zenoh_exchange.ZenohExchange`;
     on a fault of the exchange (an agent went away, a reply timed out, deadlines missed),
     brake every arm for ``HOLD_S`` of simulated time (:func:`plant.brake.safe_stop`) and
     record the fault in metrics.json's "faults" (:mod:`coop.results.faults`);
  4. ask every agent for its rejection counts (:func:`coop.runtime.queries.query_rejects`),
     publish the EndMsg, write truth.npz, metrics.json and scenario.toml into ``--out``,
     then wait (at most 2 s) for the other roles to leave, so that the router, which lives
     in this process, stays up until they have received the end.

The plant writes the run directory because it alone holds the truth; the dashboard only
watches. Exit status (:mod:`coop.results.outcome`): 0 when the run completed and held the
object; 3 when it completed but lost it (one sentence says when); 1 on a fault (a reply timed
out, an agent went away, the physics failed; the run directory still holds the rows simulated
so far); 2 when the start-up check refused the run (an EndMsg "refused" tells the other roles,
the loop never starts and no run directory is written); 130 on Ctrl-C.
"""

from __future__ import annotations

import gc
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import zenoh

from bus_schema import EndMsg, keys
from coop.errors import CoopError, SimulationError
from coop.options import PlantOptions
from coop.results import outcome
from coop.results.faults import fault_record
from coop.results.rundir import default_out_dir
from coop.results.summary import cpu_us_per_step, finish, stop_steps, summarize
from coop.runtime import agreement, cpu_latency, rt_priority
from coop.runtime.liveliness import Liveliness, sigterm_as_interrupt
from coop.runtime.queries import query_pid, query_rejects
from coop.runtime.session import open_session
from coop.scenario.overrides import load_with_overrides
from plant.brake import safe_stop
from plant.loop import PlantLoop
from plant.zenoh_exchange import ExchangeFault, ZenohExchange

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: How long, at most, the plant keeps its router up after the end, for the others to leave
#: [s]: each drops its token once it has the end message, and the plant goes as soon as they
#: all have. 2 s was too short on a host at load 40: the niced dashboard had not read the end
#: yet, saw the plant's token go first, and failed the run ("the plant went away", 2026-12-24,
#: benchmarks/stress). The launcher stops a role that missed the end after its own grace.
LINGER_S = 60.0
#: Braked hold after a fault of the exchange [s of simulated time].
HOLD_S = 1.0


def await_dashboard(live: Liveliness, timeout_s: float) -> bool:
    """Wait up to ``timeout_s`` [s] for the dashboard's token (it holds one once it can
    record); True if it came. Not coming is no error: the run starts, the dashboard may
    still join late."""
    if timeout_s <= 0:
        return False
    if live.wait_for(lambda roles, seen: keys.DASHBOARD_ROLE in roles, timeout_s):
        return True
    print(f"coop plant: no dashboard ready after {timeout_s:g} s; starting without it", file=sys.stderr)
    return False


def refuse(session, run: str, live: Liveliness, sentence: str) -> int:
    """The run does not start: tell every role why (EndMsg "refused", which they exit 2 on),
    keep the router up until they left (at most LINGER_S), and return exit status 2."""
    end = EndMsg(seq=0, sim_time_s=0.0, reason="refused", detail=sentence)
    session.put(keys.end(run), end.encode(), congestion_control=zenoh.CongestionControl.BLOCK)
    live.wait_for(lambda roles, seen: roles <= {keys.PLANT_ROLE}, LINGER_S)
    print(f"coop plant: error: {sentence}", file=sys.stderr)
    return 2


def check_late_dashboard(session, run: str, scenario: Scenario) -> None:
    """A dashboard that joined after the start: the same check, but a difference stops only
    it (its queryable saw the plant's fields), never the run."""
    try:
        refusal = agreement.check_dashboards(session, run, scenario)
    except zenoh.ZError:
        return  # the run ended, and the session closed, while this thread asked
    if refusal is not None:
        print(f"coop plant: warning: {refusal}; the run goes on without it", file=sys.stderr)


def main(options: PlantOptions, initial_poses: Callable[[Scenario], Mapping[str, np.ndarray]]) -> int:
    """Entry point of the plant process (``coop plant``); returns the exit status.

    ``initial_poses(scenario)`` gives every robot's starting joint positions (the agents'
    q_d(0), :func:`agents.node.initial_poses`): the caller passes it in, as the plant knows
    no agent code.
    """
    sigterm_as_interrupt()
    scenario = load_with_overrides(options.scenario)
    net = options.validate(scenario)
    run = options.run
    steps = stop_steps(scenario, options.duration)
    out = Path(options.out) if options.out else default_out_dir(scenario.name)
    agents = {keys.agent_role(r): r for r in scenario.robot_names}
    loop = PlantLoop(
        scenario, initial_poses(scenario)
    )  # before the wait: MuJoCo's set-up is not on the clock
    n = {r: len(loop.plant.idx.robot_dof[r]) for r in scenario.robot_names}

    cpu_latency.hold(options.cpu_dma_latency, "plant")
    # Before the session: its threads inherit it.
    priority = rt_priority.take(options.mode, options.rt_priority, "plant")
    startup_timeout = options.startup_timeout
    with open_session(options.endpoints.config(connect_timeout_s=startup_timeout)) as session:
        exchange = ZenohExchange(
            session,
            run,
            scenario,
            n,
            mode=options.mode,
            timeout_s=options.timeout,
            deadline_s=options.deadline,
            truth_every=options.truth_every,
            object_pose=loop.plant.object_pose,
            net=net,
            plant_slip=options.plant_slip,
        )
        running, checks_late = [False], [False]

        def on_change(role: str, alive: bool) -> None:
            if not alive and running[0] and role in agents:
                exchange.agent_gone(agents[role])
            if alive and checks_late[0] and role == keys.DASHBOARD_ROLE:  # off Zenoh's thread
                args = (session, run, scenario)
                threading.Thread(target=check_late_dashboard, args=args, daemon=True).start()

        live = Liveliness(session, run, on_change=on_change)
        token = session.liveliness().declare_token(keys.alive(run, keys.PLANT_ROLE))
        try:
            if not live.wait_for(lambda roles, seen: set(agents) <= roles, startup_timeout):
                missing = sorted(set(agents) - live.roles)
                print(
                    f"coop plant: error: {', '.join(missing)} not on run {run} after "
                    f"{startup_timeout:g} s; start them with `coop agent --run {run} "
                    f"--robot NAME` and the same endpoints",
                    file=sys.stderr,
                )
                return 1
            refusal = agreement.check_agents(session, run, scenario)
            if refusal is None:
                pids = {r: query_pid(session, run, r) for r in scenario.robot_names}
                await_dashboard(live, options.await_dashboard)
                checks_late[0] = True  # from here on, a dashboard that joins is checked when it does
                if keys.DASHBOARD_ROLE in live.roles:
                    refusal = agreement.check_dashboards(session, run, scenario)
            if refusal is not None:
                return refuse(session, run, live, refusal)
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
        cpu_start = time.process_time()  # every thread of this process, Zenoh's included
        try:
            loop.run(exchange, steps=steps)
        except ExchangeFault as error:
            faults.append(
                fault_record(
                    error.role,
                    error.kind,
                    error.step * T,
                    str(error),
                    step=error.step,
                    detected_unix_s=error.detected_unix_s,
                    waited_s=error.waited_s,
                )
            )
            reason, status = "fault", 1
            # The exchange raised before row k was recorded: brake from row k on.
            stop_summary = safe_stop(loop, error.step, HOLD_S)
            print(
                f"coop plant: fault: {error}; every arm braked for "
                f"{stop_summary['hold_s']:g} s (object moved "
                f"{stop_summary['object_displacement_mm']:.1f} mm)",
                file=sys.stderr,
            )
        except CoopError as error:
            kind = "simulation" if isinstance(error, SimulationError) else "error"
            faults.append(
                fault_record(
                    keys.PLANT_ROLE, kind, max(exchange.k, 0) * T, str(error), step=max(exchange.k, 0)
                )
            )
            reason, status = "fault", 1
            print(f"coop plant: fault: {error}", file=sys.stderr)
        except KeyboardInterrupt:
            reason, status = "stopped", 130
        wall_s = time.perf_counter() - start
        loop_cpu_s = time.process_time() - cpu_start
        running[0] = False
        exchange.close()
        k_last = max(exchange.k, 0)
        agent_replies = {
            r: query_rejects(session, run, r, alive=lambda r=r: keys.agent_role(r) in live.roles)
            for r in scenario.robot_names
        }
        end = EndMsg(
            seq=k_last, sim_time_s=k_last * T, reason=reason, detail=faults[0]["detail"] if faults else ""
        )
        session.put(keys.end(run), end.encode(), congestion_control=zenoh.CongestionControl.BLOCK)
        truth = loop.recorder.truth()
        metrics = summarize(
            scenario,
            truth,
            transport="zenoh",
            mode=options.mode,
            velocity=scenario.velocity,
            wall_s=wall_s,
            plant_pid=os.getpid(),
            robot_pids=pids,
            faults=faults,
            compute_s=loop.compute_s,
            torque_counters=loop.plant.counters,
            extra={
                "loop_wall_s": loop.wall_s or wall_s,
                "run_id": run,
                "end_reason": reason,
                "safe_stop": stop_summary,
                "plant_rt_priority": priority,
                "net_faults": net.as_dict() if net is not None else None,
                **exchange.timing_metrics(),
            },
        )
        periods = k_last + 1
        cpu = {keys.PLANT_ROLE: cpu_us_per_step(loop_cpu_s, periods)}
        for r in scenario.robot_names:
            reply = agent_replies[r]
            metrics["robots"][r]["agent_bus_rejects"] = reply.counts if reply is not None else None
            cpu[r] = cpu_us_per_step(reply.loop_cpu_s if reply is not None else None, periods)
        metrics["cpu_us_per_step"] = cpu
        finish(out, scenario, truth, metrics)
        # Keep the router up until the others got the end (they drop their tokens).
        live.wait_for(lambda roles, seen: roles <= {keys.PLANT_ROLE}, LINGER_S)
        del token
    if status == 0 and outcome.object_lost(metrics):
        status = outcome.OBJECT_LOST
        print(outcome.lost_sentence(metrics, out, "coop plant"), file=sys.stderr)
    print(
        f"coop plant: {reason}; {metrics['steps']} steps in {wall_s:.2f} s, run directory {out}",
        file=sys.stderr if status else sys.stdout,
    )
    return status
