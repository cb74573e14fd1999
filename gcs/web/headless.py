"""A headless Chromium driving the page, for the browser tests and ``gcs bench web``.

``web/browser.mjs`` (Node.js, puppeteer-core and @sparticuz/chromium from the npm
registry: a Chromium with SwiftShader WebGL that renders here without a GPU or a
display) answers one JSON command per line; this is its Python end.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import threading
from pathlib import Path

from gcs.web.server import WEB_DIR

DRIVER = WEB_DIR / "browser.mjs"


class BrowserError(RuntimeError):
    """The headless browser is not installed, did not start, or a command failed (the message says)."""


def browser_missing() -> str | None:
    """Why the headless browser cannot run here (None: it can)."""
    if shutil.which("node") is None:
        return "Node.js (node) not found: the headless browser needs Node.js 20+"
    for pkg in ("puppeteer-core", "@sparticuz/chromium"):
        if not (WEB_DIR / "node_modules" / pkg / "package.json").is_file():
            return f"{pkg} not installed in {WEB_DIR / 'node_modules'}: run `make web` (npm ci in web/)"
    return None


def install_web(timeout_s: float = 600.0) -> str | None:
    """``npm ci`` in web/ when the browser is missing; None when installed, else why not (npm's words)."""
    if browser_missing() is None:
        return None
    if shutil.which("npm") is None:
        return "npm not found: the page's front end and its headless browser come from the npm registry"
    try:
        r = subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=WEB_DIR, capture_output=True,
                           text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return f"npm ci in {WEB_DIR} did not finish within {timeout_s:g} s (is the npm registry reachable?)"
    if r.returncode != 0:
        return f"npm ci in {WEB_DIR} failed (is the npm registry reachable?): {r.stderr.strip()[-600:]}"
    return browser_missing()


class HeadlessBrowser:
    """``with HeadlessBrowser() as b: b.open(url); b.wait("window.__gcs.frames > 0")``; tabs by number."""

    def __init__(self, start_timeout_s: float = 60.0) -> None:
        why = browser_missing()
        if why is not None:
            raise BrowserError(why)
        self.proc = subprocess.Popen(["node", str(DRIVER)], cwd=WEB_DIR, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1)
        self._id = 0
        self._lock = threading.Lock()
        first = self._read(start_timeout_s)
        if not first.get("ok"):
            raise BrowserError(f"headless browser did not start: {first}")

    def _read(self, timeout_s: float) -> dict:
        box: list[str] = []
        t = threading.Thread(target=lambda: box.append(self.proc.stdout.readline()), daemon=True)
        t.start()
        t.join(timeout_s)
        if not box or not box[0]:
            err = ""
            if self.proc.poll() is not None:
                err = self.proc.stderr.read()[-2000:]
            raise BrowserError(f"headless browser gave no answer within {timeout_s:g} s {err}".strip())
        return json.loads(box[0])

    def command(self, cmd: str, timeout_s: float = 30.0, **kw):
        with self._lock:
            self._id += 1
            self.proc.stdin.write(json.dumps({"id": self._id, "cmd": cmd, **kw}) + "\n")
            self.proc.stdin.flush()
            answer = self._read(timeout_s)
        if not answer.get("ok"):
            raise BrowserError(f"{cmd} {kw}: {answer.get('error')}")
        return answer.get("value")

    def open(self, url: str, tab: int = 0, width: int = 1280, height: int = 800) -> None:
        self.command("open", url=url, tab=tab, width=width, height=height)

    def eval(self, expr: str, tab: int = 0):
        return self.command("eval", expr=expr, tab=tab)

    def wait(self, expr: str, timeout_s: float = 10.0, tab: int = 0):
        """The value of ``expr`` once truthy (polled every 50 ms); BrowserError after ``timeout_s``."""
        return self.command("wait", timeout_s=timeout_s + 5.0, expr=expr, timeout_ms=int(timeout_s * 1000),
                            tab=tab)

    def screenshot(self, path: str | Path, tab: int = 0) -> Path:
        self.command("screenshot", path=str(path), tab=tab)
        return Path(path)

    def reload(self, tab: int = 0) -> None:
        self.command("reload", tab=tab)

    def close_tab(self, tab: int) -> None:
        self.command("closetab", tab=tab)

    def logs(self) -> list[str]:
        return self.command("logs")

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.command("quit", timeout_s=10.0)
            except (BrowserError, OSError, ValueError):
                pass
            try:
                self.proc.wait(10.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self) -> HeadlessBrowser:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()
