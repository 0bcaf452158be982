"""The HTML report in a real browser: headless Chromium loads it from disk with the
network off, renders it to a PNG, and reports console errors and image sizes.

Chromium is driven through the DevTools protocol over a pipe (--remote-debugging-pipe:
JSON messages separated by NUL on file descriptors 3 and 4), so the test needs nothing
beyond the standard library and Debian's chromium package. Skipped where Chromium is
absent; .ci/run installs it.
"""

from __future__ import annotations

import base64
import json
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = next((p for p in (os.environ.get("C0TOOL_CHROMIUM"), shutil.which("chromium"),
                             shutil.which("chromium-browser"), shutil.which("google-chrome")) if p), None)
# CI sets C0TOOL_REQUIRE_BROWSER=1 so that a failed Chromium install fails the test
_REQUIRED = os.environ.get("C0TOOL_REQUIRE_BROWSER") == "1"
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(CHROMIUM is None and not _REQUIRED,
                       reason="Chromium not installed (Debian: apt-get install chromium)"),
]

# flags that keep Chromium off this machine's closed network and out of the user's profile
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-default-apps", "--disable-extensions", "--mute-audio", "--hide-scrollbars",
         "--remote-debugging-pipe"]


class DevTools:
    """A minimal DevTools protocol client over Chromium's pipe."""

    def __init__(self, binary: str, profile: str):
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()
        # Chromium reads commands on fd 3 and writes replies on fd 4
        def child_fds():
            os.dup2(to_chrome_r, 3)
            os.dup2(from_chrome_w, 4)
            # dup2 onto itself keeps close-on-exec (a pipe may already be fd 3 or 4)
            os.set_inheritable(3, True)
            os.set_inheritable(4, True)

        self.proc = subprocess.Popen([binary, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     preexec_fn=child_fds, close_fds=False)
        os.close(to_chrome_r)  # os.pipe ends are close-on-exec: the child keeps only fds 3 and 4
        os.close(from_chrome_w)
        self._next = 0
        self.messages: queue.Queue = queue.Queue()
        self.events: list[dict] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        buf = b""
        while True:
            chunk = os.read(self._from_chrome, 1 << 16)
            if not chunk:
                return
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                self.messages.put(json.loads(raw))

    def call(self, method: str, params: dict | None = None, session: str | None = None, timeout: float = 30):
        self._next += 1
        msg = {"id": self._next, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_chrome, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            m = self.messages.get(timeout=max(0.1, deadline - time.monotonic()))
            if m.get("id") == self._next:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m["result"]
            self.events.append(m)

    def wait_event(self, method: str, timeout: float = 30) -> dict:
        deadline = time.monotonic() + timeout
        for e in self.events:
            if e.get("method") == method:
                return e
        while True:
            m = self.messages.get(timeout=max(0.1, deadline - time.monotonic()))
            self.events.append(m)
            if m.get("method") == method:
                return m

    def close(self):
        try:
            self.call("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


@pytest.fixture(scope="module")
def html_report(tmp_path_factory):
    from c0tool.report.build import write_report

    folder = tmp_path_factory.mktemp("report")
    write_report(folder, formats=("html",))
    return folder / "report.html"


def test_report_renders_in_chromium_without_errors(html_report, tmp_path):
    assert CHROMIUM is not None, "C0TOOL_REQUIRE_BROWSER=1 but no chromium on PATH"
    profile = tempfile.mkdtemp(prefix="c0tool-chromium-")
    dt = DevTools(CHROMIUM, profile)
    try:
        target = dt.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = dt.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            dt.call(f"{domain}.enable", session=session)
        dt.call("Emulation.setDeviceMetricsOverride",
                {"width": 1200, "height": 900, "deviceScaleFactor": 1, "mobile": False}, session=session)
        dt.call("Page.navigate", {"url": html_report.as_uri()}, session=session)
        dt.wait_event("Page.loadEventFired")
        images = dt.call("Runtime.evaluate", {
            "expression": "JSON.stringify([...document.images].map(i => [i.alt, i.naturalWidth, i.complete]))",
            "returnByValue": True}, session=session)["result"]["value"]
        title = dt.call("Runtime.evaluate", {"expression": "document.title", "returnByValue": True},
                        session=session)["result"]["value"]
        eq = dt.call("Runtime.evaluate", {
            "expression": "(() => { const i = document.querySelector('img.eq'); return JSON.stringify("
                          "[i.getBoundingClientRect().height, i.naturalHeight, "
                          "parseFloat(getComputedStyle(i.parentElement).fontSize)]); })()",
            "returnByValue": True}, session=session)["result"]["value"]
        shot = dt.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True},
                       session=session)["data"]
    finally:
        dt.close()
        shutil.rmtree(profile, ignore_errors=True)
    png = base64.b64decode(shot)
    (tmp_path / "report.png").write_bytes(png)
    errors = [e for e in dt.events
              if e.get("method") == "Runtime.exceptionThrown"
              or (e.get("method") == "Runtime.consoleAPICalled" and e["params"].get("type") in ("error", "assert"))
              or (e.get("method") == "Log.entryAdded" and e["params"]["entry"].get("level") == "error")]
    assert errors == [], errors
    assert title == "c0tool report"
    images = json.loads(images)
    alts = [a for a, _, _ in images]
    assert len(images) >= 5, alts  # four figures and the rendered equation
    assert all(complete and width > 0 for _, width, complete in images), images
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000
    # the equation image is scaled to the text: one em of its font is one em of the page's
    from c0tool.report.build import MATH_DPI, MATH_FONTSIZE

    shown, natural, font_px = json.loads(eq)
    image_em_px = shown / (natural / (MATH_FONTSIZE * MATH_DPI / 72))
    assert image_em_px == pytest.approx(font_px, rel=0.03), (shown, natural, font_px)
