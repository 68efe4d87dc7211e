"""``coop run --viewer spawn`` opens the native viewer's window on an X display and plots the run.

The display is Debian's Xvfb; the viewer renders with Mesa's software Vulkan driver (lavapipe,
``mesa-vulkan-drivers``; the viewer's top bar says "Software rasterizer"). The test goes the
product's own way: ``coop run`` with DISPLAY set spawns the venv's ``rerun`` (dashboards.viewer),
which prints its gRPC address. Then:

- the window: ``xwininfo`` (x11-utils) finds a mapped top-level window named "Rerun";
- the data: the viewer itself (``rerun.experimental.ViewerClient``, over that address) reports
  the run's recording, its sim_time up to the end of the run, and every panel of the blueprint;
- the pixels: screenshots the viewer paints of its own window and of each force panel (a
  capture of Xvfb's root window would be black: the Vulkan swapchain never reaches it). Every
  force panel of every robot shows that robot's measured-force colour
  (dashboards.series.MEASURED_COLOR), and the window is not uniform.

The spawned viewer is detached from ``coop run`` (it outlives the run, as it should for a
person); the test ends it by its pid, found by the port it listens on, and then the X server.
Skipped, with the reason, without Xvfb, xwininfo or lavapipe (``.ci/run`` installs them).
``NATIVE_VIEWER_SHOT=docs/native_viewer.png`` also writes the window's screenshot there,
downscaled (that is how the README's image is made).
"""

from __future__ import annotations

import glob
import io
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from dashboards.series import MEASURED_COLOR
from tests.processes import HANG_GUARD_S

REPO = Path(__file__).resolve().parents[2]
XVFB = shutil.which("Xvfb")
XWININFO = shutil.which("xwininfo")
LAVAPIPE = glob.glob("/usr/share/vulkan/icd.d/lvp_icd*.json")
SCREEN = (1600, 900)
#: Where the window's screenshot is kept for a person to look at (inside pytest's tmp dir).
SHOT = "native_viewer.png"
#: The README's copy is at most this wide [px] (a PNG well under 400 kB).
DOCS_WIDTH = 1280
ROBOTS = ("a465", "a255")  # the short scenario, in the order of MEASURED_COLOR

pytestmark = pytest.mark.skipif(
    XVFB is None or XWININFO is None or not LAVAPIPE,
    reason="needs Debian's xvfb, x11-utils and mesa-vulkan-drivers (Mesa's software Vulkan "
    "driver, lavapipe): apt-get install -y xvfb x11-utils mesa-vulkan-drivers, as .ci/run does",
)


@pytest.fixture
def display(tmp_path):
    """A fresh Xvfb server on a free display number; yields its DISPLAY (":N")."""
    read, write = os.pipe()
    with open(tmp_path / "xvfb.log", "w") as log:
        xvfb = subprocess.Popen(
            [
                XVFB,
                "-displayfd",
                str(write),
                "-screen",
                "0",
                f"{SCREEN[0]}x{SCREEN[1]}x24",
                "-nolisten",
                "tcp",
            ],
            pass_fds=(write,),
            stdout=subprocess.DEVNULL,
            stderr=log,
        )
    os.close(write)
    try:
        with os.fdopen(read) as pipe:
            number = pipe.readline().strip()  # Xvfb writes it once it accepts clients
        assert number.isdigit(), f"Xvfb did not start: {(tmp_path / 'xvfb.log').read_text()}"
        yield f":{number}"
    finally:
        xvfb.terminate()  # our own Xvfb, by its Popen object
        xvfb.wait(10)


def _viewer_processes(port: int) -> list[psutil.Process]:
    """The spawned viewer (its Python launcher and the rerun binary): the ones on ``--port=PORT``."""
    found = []
    for p in psutil.process_iter(["cmdline"]):
        if f"--port={port}" in (p.info["cmdline"] or []):
            found.append(p)
    return found


def _wait_gone(procs: list[psutil.Process], timeout_s: float) -> None:
    """Wait until every process has exited (a zombie counts: its parent may be a PID 1 that never reaps)."""
    deadline = time.monotonic() + timeout_s
    for p in procs:
        while time.monotonic() < deadline:
            try:
                if p.status() == psutil.STATUS_ZOMBIE:
                    break
            except psutil.NoSuchProcess:
                break
            time.sleep(0.1)
        else:
            p.kill()


def _window(display: str) -> str:
    """xwininfo's description of the top-level window named "Rerun", or '' if there is none."""
    out = subprocess.run(
        [XWININFO, "-display", display, "-name", "Rerun"], capture_output=True, text=True, timeout=10
    )
    return out.stdout if out.returncode == 0 else ""


def _patient(call, *args, viewer: list[psutil.Process]):
    """``call(*args)``, asked again while the viewer lives when it times out: rerun gives each
    viewer-control call 15 s, and the software-rendered viewer at normal priority beside
    another run's SCHED_FIFO roles painted a screenshot in more (benchmarks/stress, beside-run,
    2026-12-24, 0e158c7). HANG_GUARD_S bounds the whole."""
    deadline = time.monotonic() + HANG_GUARD_S
    while True:
        try:
            return call(*args)
        except TimeoutError:
            if time.monotonic() > deadline or not any(p.is_running() for p in viewer):
                raise


def _rgb(png: bytes) -> np.ndarray:
    import matplotlib.image as mpimg

    return (mpimg.imread(io.BytesIO(png), format="png")[..., :3] * 255).astype(int)


def _colour_mask(rgb: np.ndarray, robot: int) -> np.ndarray:
    """Where the pixels have robot ``robot``'s measured-force colour."""
    return np.abs(rgb - np.array(MEASURED_COLOR[robot])).max(axis=-1) < 40


def _colour_pixels(rgb: np.ndarray, robot: int) -> int:
    return int(_colour_mask(rgb, robot).sum())


def test_spawned_native_viewer_shows_the_run_under_xvfb(tmp_path, display):
    from rerun.experimental import ViewerClient

    runtime = tmp_path / "xdg"  # winit wants one; the machine's may not exist
    runtime.mkdir(mode=0o700)
    env = {
        **{k: v for k, v in os.environ.items() if k != "WAYLAND_DISPLAY"},
        "PYTHONPATH": str(REPO),
        "DISPLAY": display,
        "XDG_RUNTIME_DIR": str(runtime),
    }
    out = tmp_path / "run"
    run = subprocess.Popen(
        [sys.executable, "-m", "coop.cli", "run", "--scenario", "short", "--viewer", "spawn"]
        + ["--out", str(out), "--no-progress"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(run.stdout.readline, "")), daemon=True)
    reader.start()
    url, port = None, None
    try:
        deadline = time.monotonic() + 60
        while url is None and time.monotonic() < deadline and run.poll() is None:
            url = next(
                (ln.split(" at ", 1)[1].strip() for ln in list(lines) if "native viewer at" in ln), None
            )
            time.sleep(0.1)
        assert url and url.startswith("rerun+http://127.0.0.1:"), "".join(lines)[-3000:]
        port = int(url.rsplit(":", 1)[1].split("/", 1)[0])
        viewer = _viewer_processes(port)
        assert viewer, f"no viewer process listens on port {port}"
        window = ""  # created unmapped, then mapped
        while "Map State: IsViewable" not in window and time.monotonic() < deadline:
            window = _window(display)
            time.sleep(0.5)
        assert "Map State: IsViewable" in window, f"no mapped window named Rerun on {display}: {window!r}"
        run.wait(120)
        reader.join(5)
        log = "".join(lines)
        assert run.returncode == 0, log[-3000:]
        assert "the native viewer did not start" not in log, log[-3000:]

        client = ViewerClient.connect(url)
        state = _patient(client.get_state, viewer=viewer)
        recording = next(r for r in state.recordings if r.store_id == state.active_recording)
        sim = next(t for t in recording.timelines if t.name == "sim_time")
        assert sim.end >= 5.9e9, f"the viewer holds sim_time up to {sim.end} ns only, not the 6 s run"
        views = {v.name: v for v in state.views}
        forces = {r: [views[f"{r} F_{a} [N]"] for a in "xyz"] for r in ROBOTS}
        for r in ROBOTS:
            for name in (f"{r} tracking error [mm]", f"{r} torques [N m]", f"{r} observation error [rad/s]"):
                assert views[name].visible and views[name].view_class == "TimeSeries", name
        assert views["scene"].view_class == "3D"

        png = _patient(client.take_screenshot, viewer=viewer)
        (tmp_path / SHOT).write_bytes(png)
        rgb = _rgb(png)
        assert rgb.shape[0] >= SCREEN[1] // 2 and rgb.shape[1] >= SCREEN[0] // 2, rgb.shape
        assert rgb.std() > 15, f"the window is (nearly) uniform: the viewer did not render; {tmp_path / SHOT}"
        for i, r in enumerate(ROBOTS):
            assert _colour_pixels(rgb, i) > 1000, (
                f"{r}'s series are missing from the window; {tmp_path / SHOT}"
            )
            for view in forces[r]:  # each force panel on its own: non-blank, in the robot's colour
                panel_png = _patient(client.take_screenshot, view.view_id, viewer=viewer)
                (tmp_path / f"{view.name.split(' [')[0].replace(' ', '_')}.png").write_bytes(panel_png)
                panel = _rgb(panel_png)
                assert panel.std() > 10, f"panel {view.name!r} is blank"
                assert _colour_pixels(panel, i) > 200, f"panel {view.name!r} has no {r} series"
                # a curve along the time axis, not just the legend's dot (about 3 % of the width)
                columns = _colour_mask(panel, i).any(axis=0).mean()
                assert columns > 0.2, f"{r}'s curve spans {columns:.0%} of panel {view.name!r} only"
        target = os.environ.get("NATIVE_VIEWER_SHOT")
        if target:
            from PIL import Image

            image = Image.open(io.BytesIO(png)).convert("RGB")
            image = image.resize((DOCS_WIDTH, round(image.height * DOCS_WIDTH / image.width)), Image.LANCZOS)
            image.save(REPO / target, optimize=True)
    finally:
        if run.poll() is None:  # as Ctrl-C does: coop run forwards SIGINT to its children
            run.send_signal(signal.SIGINT)
            run.wait(30)
        if port is not None:  # the detached viewer, by its pids
            procs = _viewer_processes(port)
            for p in procs:
                p.terminate()
            _wait_gone(procs, 10.0)
