"""A real browser opens the web viewer served by ``coop run --viewer web`` and shows the recording.

Headless Debian Chromium, driven by chromedriver through the W3C WebDriver HTTP protocol
(a few urllib calls, no selenium). The viewer renders with Chromium's software rasterizer
(WebGL through SwiftShader; it says "Software rasterizer" in its top bar). Skipped, with the
reason, when chromium or chromedriver is not installed (``.ci/run`` installs both).

The screenshot shows the recording was loaded when every robot's measured-force series, each
drawn in its own colour (dashboards.series.MEASURED_COLOR), appears in the plot half of the
window: the blueprint and static scene alone have no pixel of those colours there. Run for the
two-robot and the three-robot scenario.
"""

from __future__ import annotations

import base64
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

from coop.runtime.session import free_port
from dashboards.process import LINGER_LINE
from dashboards.series import MEASURED_COLOR
from tests.processes import ENV, HANG_GUARD_S, children_of, cmdline

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
WINDOW = (1600, 1000)
#: The viewer keeps serving this long after the run [s]: a hang guard. The test stops at the
#: first screenshot that shows every series, then ends the linger (SIGINT to the dashboard,
#: once it says it lingers). A fixed 15 s ended before the viewer, slow to start in software
#: rendering, had fetched the recording, under two CPU hogs and under 1-3 ms of bus latency
#: (benchmarks/stress, 2026-12-24, 1cc0f0f and 7a939b1: 0 and 88 pixels of a series).
LINGER_S = 300
#: How long the screenshots go on for [s]: a hang guard too.
SHOTS_S = 300
#: Where the last screenshot is kept for a person to look at (inside pytest's tmp dir).
SHOT = "web_viewer.png"

pytestmark = pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="needs Debian's chromium and chromium-driver "
    "(apt-get install -y chromium chromium-driver, as .ci/run does)",
)


class WebDriver:
    """The few WebDriver calls needed: a session, navigation, screenshots (through DevTools)."""

    def __init__(self, profile: str):
        self.port = free_port()
        self.proc = subprocess.Popen(
            [CHROMEDRIVER, f"--port={self.port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        self.base = f"http://127.0.0.1:{self.port}"
        for _ in range(100):
            try:
                self.call("GET", "/status")
                break
            except OSError:
                time.sleep(0.1)
        args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            f"--user-data-dir={profile}",
            f"--window-size={WINDOW[0]},{WINDOW[1]}",
        ]
        caps = {
            "capabilities": {
                "alwaysMatch": {
                    "browserName": "chrome",
                    "goog:chromeOptions": {"binary": CHROMIUM, "args": args},
                    # WebDriver's own waits (page load 300 s by default) are hang guards too,
                    # no shorter than the test's; the screenshot goes around its fixed 10 s.
                    "timeouts": {"pageLoad": int(HANG_GUARD_S * 1e3), "script": int(HANG_GUARD_S * 1e3)},
                }
            }
        }
        self.session = self.call("POST", "/session", caps)["sessionId"]

    def call(self, method: str, path: str, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(
            self.base + path, data=data, method=method, headers={"Content-Type": "application/json"}
        )
        # A hang guard: beside another run's SCHED_FIFO roles, software-rendered chromium took
        # more than the 120 s once allowed to answer (benchmarks/stress, 2026-12-24, 0e158c7).
        try:
            with urllib.request.urlopen(req, timeout=HANG_GUARD_S) as reply:
                return json.loads(reply.read())["value"]
        except urllib.error.HTTPError as exc:  # WebDriver's error and message, not only "500"
            raise AssertionError(f"WebDriver {method} {path}: {exc.code} {exc.read()[:2000]!r}") from None

    def open(self, url: str) -> None:
        self.call("POST", f"/session/{self.session}/url", {"url": url})

    def screenshot(self) -> bytes:
        """The window as PNG, by DevTools' Page.captureScreenshot through chromedriver's
        ``goog/cdp/execute``. chromedriver's own screenshot command gives the renderer a fixed
        10 s (WebViewImpl::CaptureScreenshot; "Timed out receiving message from renderer:
        10.000"), which the software-rendered viewer beside another run overran on every try
        for 714 s (benchmarks/stress, 2026-12-25, 8773079). A DevTools command sent through
        ``goog/cdp/execute`` has chromedriver's default of 10 min, and this call's
        HANG_GUARD_S. The two give the same pixels (the viewport, 1600 wide)."""
        params = {"cmd": "Page.captureScreenshot", "params": {"format": "png"}}
        return base64.b64decode(
            self.call("POST", f"/session/{self.session}/goog/cdp/execute", params)["data"]
        )

    def close(self) -> None:
        try:
            self.call("DELETE", f"/session/{self.session}")
        finally:
            self.proc.terminate()  # our own chromedriver, by its Popen object
            self.proc.wait(10)


def _rgb(png: bytes) -> np.ndarray:
    import matplotlib.image as mpimg

    return (mpimg.imread(io.BytesIO(png), format="png")[..., :3] * 255).astype(int)


def _series_pixels(rgb: np.ndarray, robot: int = 0) -> int:
    """Pixels of robot ``robot``'s measured-force colour in the right (plot) half of the window."""
    right = rgb[:, rgb.shape[1] // 2 :]
    return int((np.abs(right - np.array(MEASURED_COLOR[robot])).max(axis=-1) < 40).sum())


def end_linger(run: subprocess.Popen, lines: list[str]) -> None:
    """Once the dashboard says it lingers (the recording written), SIGINT it: it takes that as
    the end of --linger and exits 0, and so does the run. Before that line, a SIGINT would
    interrupt the run; a run that ended without the line (a failure) is left to its status,
    and so is one still without it after HANG_GUARD_S (a hang: the run's own wait fails it)."""
    deadline = time.monotonic() + HANG_GUARD_S
    while run.poll() is None and not any(LINGER_LINE in ln for ln in list(lines)):
        if time.monotonic() > deadline:
            return
        time.sleep(0.1)
    for pid in children_of(run.pid):
        if cmdline(pid)[3:4] == ["dashboard"]:
            os.kill(pid, signal.SIGINT)


@pytest.mark.parametrize("scenario, robots", [("short", 2), ("three_short", 3)])
def test_web_viewer_loads_the_recording_in_headless_chromium(tmp_path, scenario, robots):
    # The browser first: its start takes seconds on a loaded host, and the short run (about
    # 5 s once its plant starts, which it does as soon as the viewer is up) may be over by
    # then, its viewer gone with it.
    driver = WebDriver(tempfile.mkdtemp(dir=tmp_path, prefix="chromium-"))
    run = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "coop.cli",
            "run",
            "--scenario",
            scenario,
            "--viewer",
            "web",
            "--linger",  # the short run may end before the viewer, slow to start here, fetches
            str(LINGER_S),
            "--out",
            str(tmp_path / "run"),
            "--no-progress",
        ],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(run.stdout.readline, "")), daemon=True)
    reader.start()
    deadline = time.monotonic() + HANG_GUARD_S  # a hang guard: the wait lasts while the run does
    url = None
    while url is None and time.monotonic() < deadline and run.poll() is None:
        url = next((ln.split(" at ", 1)[1].strip() for ln in list(lines) if "web viewer at" in ln), None)
        time.sleep(0.1)
    best, best_png = -1, b""
    try:
        assert url and url.startswith("http://127.0.0.1:"), "".join(lines)[-3000:]
        driver.open(url)
        end = time.monotonic() + SHOTS_S
        while time.monotonic() < end:  # while the run goes on, and once after it ended
            done = run.poll() is not None
            png = driver.screenshot()
            n = min(_series_pixels(_rgb(png), i) for i in range(robots))  # every robot's series
            if n >= best:
                best, best_png = n, png
            if done or best > 100:
                break
            time.sleep(2.0)
    finally:
        driver.close()
        end_linger(run, lines)
        try:
            run.wait(60)
        except subprocess.TimeoutExpired:
            run.terminate()
        run.wait(30)
    (tmp_path / SHOT).write_bytes(best_png)
    rgb = _rgb(best_png)
    assert run.returncode == 0, "".join(lines)[-3000:]
    assert rgb.shape[1] == WINDOW[0] and rgb.shape[0] > WINDOW[1] // 2
    assert rgb.std() > 15, "the screenshot is (nearly) uniform: the viewer did not render"
    assert best > 100, (
        f"a robot's force series is missing from the plots ({best} pixels): the viewer did "
        f"not load the recording; screenshot in {tmp_path / SHOT}"
    )
