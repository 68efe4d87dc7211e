"""Where the dashboard's recording goes: always ``DIR/recording.rrd``, plus the chosen viewer.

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
from pathlib import Path
from urllib.parse import quote

import rerun as rr

from coop.options import VIEWERS, check_viewer, default_viewer  # noqa: F401 (the viewer choice is an option)
from coop.runtime.session import free_port

RRD_NAME = "recording.rrd"
#: Memory the web viewer's gRPC server may buffer for late viewers (the file has everything).
SERVER_MEMORY_LIMIT = "512MiB"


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


def open_recording(
    run: str, out_dir: Path, viewer: str, blueprint, web_port: int | None = None, grpc_port: int | None = None
):
    """A RecordingStream writing ``out_dir/recording.rrd`` and feeding ``viewer``.

    Returns ``(rec, url)``: url is the web viewer's address (``web``), else None.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("coop", recording_id=run)
    sinks = [rr.FileSink(str(out_dir / RRD_NAME))]
    url = None
    if viewer == "spawn":
        port = grpc_port or free_port()
        # the venv's own viewer, found even when the venv is not on PATH
        exe = Path(sys.executable).with_name("rerun")
        rr.spawn(port=port, connect=False, recording=rec, executable_path=str(exe) if exe.is_file() else None)
        if _listening(port):
            proxy = f"rerun+http://127.0.0.1:{port}/proxy"
            sinks.append(rr.GrpcSink(proxy))  # type: ignore[arg-type]
            print(f"coop dashboard: native viewer at {proxy}", flush=True)
        else:
            print(
                "coop dashboard: warning: the native viewer did not start (no usable display?); "
                f"recording to {out_dir / RRD_NAME} only",
                file=sys.stderr,
            )
    elif viewer == "web":
        server = rr.GrpcServerSink(
            bind_ip="127.0.0.1", port=grpc_port or free_port(), server_memory_limit=SERVER_MEMORY_LIMIT
        )
        sinks.append(server)  # type: ignore[arg-type]
        web_port = web_port or free_port()
        rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=server.uri)
        url = f"http://127.0.0.1:{web_port}/?url={quote(server.uri, safe='')}"
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    rec.send_blueprint(blueprint, make_active=True, make_default=True)
    return rec, url
