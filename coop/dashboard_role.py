"""``coop dashboard``: the process that watches a run (truth and every agent's diagnostics).

For now it only counts what it receives and prints one line at the end; the Rerun views come
in a later issue. The plant never waits for it: a dashboard may join late, leave early, or
not run at all. It writes nothing into the run directory (the plant writes it all).

Exit status: 0 after an EndMsg (whatever its reason: the dashboard itself did not fail);
1 if no EndMsg arrives and the plant disappears, or no plant appears within
``--startup-timeout``; 130 on Ctrl-C.
"""

from __future__ import annotations

import sys

from bus_schema import BusSchemaError, DiagMsg, EndMsg, RejectCounter, TruthMsg, keys
from coop.role_common import RunMember


class DashboardProcess(RunMember):
    """Counts valid TruthMsg and DiagMsg per robot; rejects are counted, never shown."""

    def __init__(self, session, run: str, scenario):
        super().__init__(run)
        self.names = tuple(scenario.robot_names)
        self.rejects = RejectCounter()
        self.counts = {"truth": 0, **{f"{r}.diag": 0 for r in self.names}}
        self.last_truth: TruthMsg | None = None
        self.subs = [session.declare_subscriber(keys.truth(run), self._on_truth),
                     session.declare_subscriber(keys.end(run), self._on_end),
                     session.liveliness().declare_subscriber(
                         keys.alive(run, keys.PLANT_ROLE), self.on_plant, history=True)]
        for r in self.names:
            self.subs.append(session.declare_subscriber(keys.diag(run, r), self._diag_callback(r)))
        self.token = session.liveliness().declare_token(keys.alive(run, keys.DASHBOARD_ROLE))

    def _on_truth(self, sample) -> None:
        try:
            msg = TruthMsg.decode(sample.payload.to_bytes(), key=keys.truth(self.run),
                                  robots=self.names)
        except BusSchemaError as error:
            self.rejects.add(error)
            return
        self.last_truth = msg
        self.counts["truth"] += 1

    def _diag_callback(self, robot: str):
        key = keys.diag(self.run, robot)

        def on_diag(sample) -> None:
            try:
                DiagMsg.decode(sample.payload.to_bytes(), key=key)
            except BusSchemaError as error:
                self.rejects.add(error)
                return
            self.counts[f"{robot}.diag"] += 1

        return on_diag

    def _on_end(self, sample) -> None:
        try:
            end = EndMsg.decode(sample.payload.to_bytes(), key=keys.end(self.run))
        except BusSchemaError as error:
            self.rejects.add(error)
            return
        self.finish(0, f"run ended ({end.reason}) at t = {end.sim_time_s:.3f} s")





def cmd_dashboard(args) -> int:
    """Entry point of ``coop dashboard``."""
    from coop.cli import load_with_overrides
    from coop.role_common import sigterm_as_interrupt
    from coop.zenoh_session import config_from_args, open_session

    sigterm_as_interrupt()
    scenario = load_with_overrides(args)
    run = keys.check_name("run", args.run)
    with open_session(config_from_args(args, connect_timeout_s=args.startup_timeout)) as session:
        dash = DashboardProcess(session, run, scenario)
        try:
            status = dash.wait(args.startup_timeout)
        except KeyboardInterrupt:
            print("coop dashboard: interrupted", file=sys.stderr)
            return 130
    counts = ", ".join(f"{v} {k}" for k, v in dash.counts.items())
    print(f"coop dashboard: {dash.message}; received {counts}; "
          f"{dash.rejects.total} payloads rejected", file=sys.stderr if status else sys.stdout)
    return status
