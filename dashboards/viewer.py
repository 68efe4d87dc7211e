"""Where the dashboard's recording goes: always ``DIR/recording.rrd``, plus the chosen viewer.

Two recording streams of the same recording id (the run's): the file's (:func:`open_file`),
which gets the static scene at start and every step at the end of the run, and the live
viewer's (:func:`open_viewer`), which gets the static scene and the thinned live samples
(:mod:`dashboards.live`). The file never holds the live samples twice over.

spawn   the native viewer (``rerun`` executable), fed over gRPC; needs a display. Its gRPC
        address is printed ("native viewer at rerun+http://127.0.0.1:PORT/proxy"): another
        viewer, or ``rerun.experimental.ViewerClient``, can connect to it there
web     a gRPC server and the web viewer, both on free ports of 127.0.0.1; the URL is printed
none    the file only
"""

from __future__ import annotations

import socket
import sys
import time
from datetime import timedelta
from pathlib import Path
from urllib.parse import quote

import rerun as rr

from coop.options import VIEWERS, check_viewer, default_viewer  # noqa: F401 (the viewer choice is an option)
from coop.runtime.session import free_port

RRD_NAME = "recording.rrd"
#: Memory the web viewer's gRPC server may buffer for late viewers (the file has everything).
SERVER_MEMORY_LIMIT = "512MiB"
#: Tick of the live stream's chunk batcher [s] (see open_viewer).
BATCHER_TICK_S = 0.05


def _listening(port: int, wait_s: float = 3.0) -> bool:
    """Whether something accepts TCP connections on 127.0.0.1:port within ``wait_s`` [s]."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return True
        except OSError:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.1)


def open_file(run: str, out_dir: Path, blueprint) -> rr.RecordingStream:
    """A RecordingStream writing ``out_dir/recording.rrd`` only."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("coop", recording_id=run)
    rec.set_sinks(rr.FileSink(str(out_dir / RRD_NAME)), default_blueprint=blueprint)
    rec.send_blueprint(blueprint, make_active=True, make_default=True)
    return rec


def open_viewer(run: str, viewer: str, blueprint, web_port: int | None = None, grpc_port: int | None = None):
    """A RecordingStream feeding ``viewer`` ("spawn" or "web"; "none": no stream).

    Returns ``(rec, url)``: rec None for "none" or a native viewer that did not start; url is
    the web viewer's address (``web``), else None.
    """
    if viewer not in ("spawn", "web"):
        return None, None
    # The batcher's tick: a network sink's default is 8 ms, but the dashboard sends a batch only
    # every LIVE_FLUSH_S (0.2 s), so the shorter tick only wakes Rerun's thread for nothing.
    batcher = rr.ChunkBatcherConfig(flush_tick=timedelta(seconds=BATCHER_TICK_S))
    rec = rr.RecordingStream("coop", recording_id=run, batcher_config=batcher)
    url = None
    if viewer == "spawn":
        port = grpc_port or free_port()
        # the venv's own viewer, found even when the venv is not on PATH
        exe = Path(sys.executable).with_name("rerun")
        rr.spawn(port=port, connect=False, recording=rec, executable_path=str(exe) if exe.is_file() else None)
        if not _listening(port):
            print(
                "coop dashboard: warning: the native viewer did not start (no usable display?); "
                "recording to the file only",
                file=sys.stderr,
            )
            return None, None
        proxy = f"rerun+http://127.0.0.1:{port}/proxy"
        sink = rr.GrpcSink(proxy)
        print(f"coop dashboard: native viewer at {proxy}", flush=True)
    else:
        sink = rr.GrpcServerSink(  # type: ignore[assignment]
            bind_ip="127.0.0.1", port=grpc_port or free_port(), server_memory_limit=SERVER_MEMORY_LIMIT
        )
        web_port = web_port or free_port()
        rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=sink.uri)  # type: ignore[attr-defined]
        url = f"http://127.0.0.1:{web_port}/?url={quote(sink.uri, safe='')}"  # type: ignore[attr-defined]
    rec.set_sinks(sink, default_blueprint=blueprint)  # type: ignore[arg-type]
    rec.send_blueprint(blueprint, make_active=True, make_default=True)
    return rec, url
