"""Headless Chromium for checking and picturing a view: open a page, screenshot it.

    with Chromium() as browser:                        # chromium on PATH (scripts/install_gl_chromium.sh)
        browser.open("http://127.0.0.1:8080")
        png = browser.screenshot("view.png")           # after the page has settled

Chromium runs with its own throw-away profile, no sandbox (containers), software WebGL
(SwiftShader), every outside host name unresolvable (``--host-resolver-rules``: only 127.0.0.1
is reachable, so a page that needs the internet shows it) and the DevTools protocol on a pipe-free
local port; pages are driven through that protocol with ``websockets`` (a dependency of viser).
"""

from __future__ import annotations

import base64
import json
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

__all__ = ["Chromium", "find_chromium"]


def find_chromium() -> str | None:
    """The Chromium executable on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class Chromium:
    """A headless Chromium (see the module docstring). Use as a context manager."""

    def __init__(self, width: int = 1280, height: int = 800, executable: str | None = None) -> None:
        exe = executable or find_chromium()
        if exe is None:
            raise FileNotFoundError("chromium is not installed (scripts/install_gl_chromium.sh)")
        self.width, self.height = width, height
        self._profile = tempfile.mkdtemp(prefix="armdyn-chromium-")
        port_file = Path(self._profile) / "DevToolsActivePort"
        self.proc = subprocess.Popen(
            [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
             "--use-angle=swiftshader", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run",
             "--disable-default-apps", "--disable-extensions",
             "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1",
             "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
             f"--user-data-dir={self._profile}", f"--window-size={width},{height}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 60.0
        while not port_file.exists() or not port_file.read_text().strip():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError("chromium did not start its DevTools endpoint")
            time.sleep(0.1)
        self.port = int(port_file.read_text().split()[0])
        self._ws: Any = None
        self._id = 0

    # -- DevTools protocol --------------------------------------------------------------------
    def _page_ws(self) -> str:
        with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/json/list", timeout=10) as r:
            pages = [p for p in json.load(r) if p.get("type") == "page"]
        return str(pages[0]["webSocketDebuggerUrl"])

    def _call(self, method: str, **params: Any) -> dict[str, Any]:
        from websockets.sync.client import connect

        if self._ws is None:
            self._ws = connect(self._page_ws(), max_size=64 * 2**20, open_timeout=20)
        self._id += 1
        self._ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            msg = json.loads(self._ws.recv(timeout=60))
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"chromium {method}: {msg['error']}")
                return dict(msg.get("result", {}))

    def open(self, url: str) -> None:
        """Load ``url`` in the page."""
        self._call("Emulation.setDeviceMetricsOverride", width=self.width, height=self.height,
                   deviceScaleFactor=1, mobile=False)
        self._call("Page.navigate", url=url)

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        r = self._call("Runtime.evaluate", expression=expression, returnByValue=True)
        return r.get("result", {}).get("value")

    def screenshot(self, path: str | Path | None = None) -> bytes:
        """A PNG of the page now (also written to ``path`` if given)."""
        data = base64.b64decode(self._call("Page.captureScreenshot", format="png")["data"])
        if path is not None:
            Path(path).write_bytes(data)
        return data

    def close(self) -> None:
        """End chromium (its process only) and remove its profile."""
        if self._ws is not None:
            try:
                self._ws.close()
            except Exception:
                pass
            self._ws = None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> "Chromium":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
